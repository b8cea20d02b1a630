

paper-fig8*	š™™™™™©? 
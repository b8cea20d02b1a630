

paper-fig7*	š™™™™™©? 


paper-fig8Yš™™™™™©?brollingjrest"	{®Gáz„?ü©ñÒMb`?*	Ãõ(\ÂÅ?333333Ó?
"""One module per CLI command, each with ``run(args) -> exit status``; imported only when used."""

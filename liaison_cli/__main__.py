"""``python -m liaison_cli`` runs the command-line interface."""

# The guard matters: a `spawn` worker of `liaison sweep` imports this module as `__mp_main__`,
# and must neither run the CLI again nor pay for importing it (typer, rich, every command).
if __name__ == "__main__":
    from liaison_cli.cli import main

    main()

"""Command-line subcommands of main.py, one module per family; each has register(sub)."""

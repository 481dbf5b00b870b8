"""One module per ``topokit`` subcommand, each with ``register(subparsers)`` that sets ``run``."""

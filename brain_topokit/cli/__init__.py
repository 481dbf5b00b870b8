"""The ``topokit`` command.

Each subcommand is a module in :mod:`brain_topokit.cli.commands` with ``register(subparsers)``; it is
found automatically, so adding a command never touches :mod:`brain_topokit.cli.main`.
"""

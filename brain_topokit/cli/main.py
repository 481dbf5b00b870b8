"""Entry point of the ``topokit`` command; subcommands are discovered in brain_topokit.cli.commands.

Each command module is light to import and declares ``HELP`` (one line) and ``register(subparsers)``.
Only the command on the command line is registered in full (its choices may come from heavy
modules); the others appear in ``topokit --help`` by their ``HELP``. So ``topokit --help`` and
``topokit --version`` load none of numba, gymnasium, mujoco, viser, pandas or matplotlib.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import signal
import sys
import threading

from topokit import __version__
from topokit.errors import TopokitError

from brain_topokit.cli import commands


def command_names() -> list[str]:
    return sorted(m.name for m in pkgutil.iter_modules(commands.__path__))


class _Parser(argparse.ArgumentParser):
    """argparse whose usage errors are one line, ``topokit CMD: error: ...`` (``--help`` shows the usage)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser, with the command named in ``argv`` (or, for ``None``, every command) in full."""
    parser = _Parser(
        prog="topokit",
        description="Brain connectome -> link communities, motifs and layered topologies -> "
        "spiking networks scored by reinforcement learning (Wang et al. 2024).",
    )
    parser.add_argument("--version", action="version", version=f"topokit {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    names = command_names()
    chosen = set(names) if argv is None else {next((a for a in argv if not a.startswith("-")), None)}
    for name in names:
        module = importlib.import_module(f"{commands.__name__}.{name}")
        if name in chosen:
            module.register(sub)
        else:
            sub.add_parser(name, help=module.HELP)
    return parser


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    os.environ.setdefault("MPLBACKEND", "Agg")  # figures go to files; the one place that chooses a backend
    parser = build_parser(argv)
    args, extra = parser.parse_known_args(argv)
    if extra:  # reported by the command's own name, as its other usage errors are
        parser.exit(2, f"topokit{' ' + args.command if args.command else ''}: error: unrecognized arguments: "
                       f"{' '.join(extra)}\n")
    if not getattr(args, "run", None):
        parser.print_help()
        return 0
    # `kill PID` acts as Ctrl-C: worker pools are terminated and finished results are kept
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _interrupt) if in_main_thread else None
    try:
        return int(args.run(args) or 0)
    except TopokitError as exc:
        print(f"topokit {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `topokit info | head`
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print(f"topokit {args.command}: interrupted; finished results are kept", file=sys.stderr)
        return 130
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())

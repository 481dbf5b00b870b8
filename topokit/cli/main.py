"""Entry point of the ``topokit`` command; subcommands are discovered in topokit.cli.commands."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import signal
import sys
import threading

from topokit import __version__
from topokit.cli import commands
from topokit.errors import TopokitError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="topokit",
        description="Brain connectome -> link communities, motifs and layered topologies -> "
        "spiking networks scored by reinforcement learning (Wang et al. 2024).",
    )
    parser.add_argument("--version", action="version", version=f"topokit {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        importlib.import_module(f"{commands.__name__}.{info.name}").register(sub)
    return parser


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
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

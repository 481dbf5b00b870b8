"""Where things are: the repository root, and the maintainer data folder beside it (``../shared/data``)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared" / "data"

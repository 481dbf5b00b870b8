"""Checks of command-line values made before any work starts, answered in the words of the command
line (the flag's name): output folders and files, and numbers in a range."""

from __future__ import annotations

import math
import os
from pathlib import Path

from topokit.errors import ConstraintError


def output_folder(path, flag: str = "--out", *, create: bool = True) -> Path:
    """``path`` as a folder that exists and is writable (created if missing; ``create=False``, a dry run:
    only refused if it is a file)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConstraintError(f"{flag} {path} is a file; give a folder (new or existing)")
    if not create:
        return path
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConstraintError(f"{flag} {path}: cannot create that folder ({exc.strerror}); give a writable place") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ConstraintError(f"{flag} {path}: the folder is not writable; give a writable place")
    return path


def output_file(path, flag: str) -> Path:
    """``path`` as a file that can be written (its folder created if missing)."""
    path = Path(path)
    if path.is_dir():
        raise ConstraintError(f"{flag} {path} is a folder; give a file name")
    output_folder(path.parent if str(path.parent) else Path("."), f"{flag}'s folder")
    return path


def in_range(flag: str, values, low: float, high: float) -> None:
    """Every value of ``flag`` within [low, high]."""
    bad = [v for v in (values if isinstance(values, (list, tuple)) else [values]) if not low <= v <= high]
    if bad:
        raise ConstraintError(f"{flag} must be between {low:g} and {high:g}, got {bad[0]:g}")


def at_least(flag: str, value: int, low: int) -> None:
    if value < low:
        raise ConstraintError(f"{flag} must be {low} or more, got {value}")


def positive(flag: str, value: float) -> None:
    """``value`` a finite number > 0 (``--step-size nan`` or ``--noise inf`` trains nothing)."""
    if not math.isfinite(value) or value <= 0:
        raise ConstraintError(f"{flag} must be a finite number > 0, got {value:g}")

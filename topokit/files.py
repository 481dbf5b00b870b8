"""File safety for everything the toolkit writes: atomic writes, checksummed JSON records, and one way
to move a damaged or out-of-date file aside.

A leaf module: it imports only the standard library and :mod:`topokit.errors`, so every module of
every package may use it without an import circle.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from contextlib import contextmanager
from pathlib import Path

from topokit.errors import DamagedFileError

__all__ = ["atomic_path", "move_aside", "read_checked_json", "write_atomic", "write_checked_json", "write_text_atomic"]


@contextmanager
def atomic_path(path):
    """``with atomic_path(path) as tmp: write(tmp)``: the file appears at ``path`` only when complete
    (a temporary file next to it, moved into place; removed if writing fails). The temporary name
    keeps the suffix, so writers that pick the format from it (``savefig``) still work."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_atomic(path, write) -> Path:
    """``write(tmp)`` (any writer that takes a path: ``frame.to_csv``, ``fig.savefig``, ...) through
    :func:`atomic_path`; returns ``Path(path)``."""
    with atomic_path(path) as tmp:
        write(tmp)
    return Path(path)


def write_text_atomic(path, text: str) -> Path:
    """Write ``text`` to ``path`` (UTF-8) through :func:`atomic_path`; returns ``Path(path)``."""
    return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def _digest(data) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def write_checked_json(path, data: dict) -> Path:
    """``data`` as JSON with the SHA-256 of its content, atomically (read it with :func:`read_checked_json`)."""
    return write_text_atomic(path, json.dumps({"sha256": _digest(data), "record": data}))


def read_checked_json(path) -> dict:
    """The data :func:`write_checked_json` wrote at ``path``; :class:`~topokit.errors.DamagedFileError`
    if it cannot be read, has no checksum or fails it (damaged or edited by hand). FileNotFoundError if
    there is none."""
    text = Path(path).read_text(encoding="utf-8")
    try:
        stored = json.loads(text)
        data, digest = stored["record"], stored["sha256"]
    except (ValueError, KeyError, TypeError) as exc:
        raise DamagedFileError(f"{path} cannot be read as a record ({type(exc).__name__}: {exc})") from None
    if _digest(data) != digest:
        raise DamagedFileError(f"{path} fails its checksum (damaged or edited)")
    return data


def move_aside(path, why: str, *, suffix: str = ".corrupt", then: str = "that job runs again") -> Path:
    """Rename ``path`` to ``path + suffix`` (kept for inspection, never deleted) with a warning that
    says why and what happens next; returns the new path."""
    path = Path(path)
    aside = path.with_name(path.name + suffix)
    warnings.warn(f"{path.name} {why}: moved to {aside.name} and {then}", stacklevel=3)
    os.replace(path, aside)
    return aside

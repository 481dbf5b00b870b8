"""Atomic, checksummed checkpoints of a training run (one ``.npz`` file).

Written to a temporary file in the same folder, flushed and fsynced, then ``os.replace``d over the
old one, so a ``kill -9`` at any moment leaves either the previous or the new checkpoint. A
``sha256`` over every stored array guards against truncation or corruption; :func:`load` raises
:class:`~snn.errors.CheckpointError` for a damaged file or one written for another configuration.
Recovery: delete the file (``snn.score`` moves a damaged checkpoint aside as ``*.corrupt`` and
restarts that job from scratch).
"""

from __future__ import annotations

import hashlib
import io
import os
import zipfile
from pathlib import Path

import numpy as np

from topokit.files import atomic_path

from snn.errors import CheckpointError


def _digest(arrays: dict) -> str:
    h = hashlib.sha256()
    for key in sorted(arrays):
        arr = np.ascontiguousarray(arrays[key])
        h.update(key.encode())
        h.update(str(arr.dtype).encode())
        h.update(repr(arr.shape).encode())
        h.update(arr.tobytes())
    return h.hexdigest()


#: What reading a damaged or foreign ``.npz`` raises (numpy and zipfile between them).
READ_ERRORS = (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError)


def write_npz(path, arrays: dict, *, compressed: bool = False) -> Path:
    """Write ``arrays`` (name -> array) and their SHA-256 as one ``.npz``, atomically and synced to disk."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {k: np.asarray(v) for k, v in arrays.items()}
    buf = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buf, _sha256=np.array(_digest(arrays)), **arrays)
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(buf.getbuffer())
        fh.flush()
        os.fsync(fh.fileno())
    return path


def read_npz(path) -> tuple[dict, bool]:
    """The arrays of a :func:`write_npz` file and whether they pass its checksum; :data:`READ_ERRORS`
    when the file cannot be read at all."""
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    stored = str(arrays.pop("_sha256", ""))
    return arrays, stored == _digest(arrays)


def save(path, arrays: dict) -> Path:
    """Write ``arrays`` (name -> array) atomically with a checksum."""
    return write_npz(path, arrays)


def load(path, config_hash: str | None = None) -> dict:
    """Read a checkpoint; verify its checksum and (if given) that it was written for ``config_hash``."""
    path = Path(path)
    try:
        arrays, intact = read_npz(path)
    except READ_ERRORS as exc:
        raise CheckpointError(f"checkpoint {path} cannot be read ({exc})", "delete it to start that run afresh") from exc
    if not intact:
        raise CheckpointError(f"checkpoint {path} fails its checksum (damaged or edited)", "delete it to start afresh")
    if config_hash is not None and str(arrays.get("config_hash", "")) != config_hash:
        raise CheckpointError(f"checkpoint {path} belongs to another configuration", "delete it or pick another path")
    return arrays

"""How the package's parallel kernels (numba ``prange``) use the cores: one place, called by each
caller just before a parallel kernel runs, never at import.

numba's OpenMP layer (libgomp) spins for milliseconds at the end of every parallel region unless told
otherwise; on a machine shared with other work that spinning takes the core from the main thread and
from everyone else (measured: 2 threads burnt 2x the CPU of one on NET-46's G(n, m) nulls, the same
with passive waiting). Waiting passively costs a futex wake per region, microseconds against regions
of milliseconds.
"""

from __future__ import annotations

import os


def prepare_parallel() -> None:
    """Ask OpenMP to wait passively (``OMP_WAIT_POLICY=passive``) unless the user chose a policy.

    It takes effect only if numba's threads have not started yet (importing numba starts none), so
    every caller of a ``parallel=True`` kernel calls this first; later calls change nothing."""
    os.environ.setdefault("OMP_WAIT_POLICY", "passive")

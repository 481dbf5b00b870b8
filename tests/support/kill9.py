"""The resume tests' interruption: start a scoring script, ``kill -9`` it once it has checkpointed."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from tests.support.paths import ROOT


def kill_after_first_checkpoint(script: str, cache: Path, timeout: float = 90.0, settle: float = 0.3) -> None:
    """Run ``python -c script cache`` from the repository root (``tests.*`` importable, as under pytest)
    until a ``*.ckpt.npz`` appears in ``cache``, wait ``settle`` seconds, then SIGKILL it; assert it was
    killed in mid-job."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    proc = subprocess.Popen([sys.executable, "-c", script, str(cache)], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + timeout
    while time.time() < deadline and not list(cache.glob("*.ckpt.npz")):
        time.sleep(0.05)
    time.sleep(settle)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert list(cache.glob("*.ckpt.npz")), "the job never wrote a checkpoint"
    assert not list(cache.glob("*.json")), "the job finished before it was killed; make it longer"

"""Shared helpers of the benchmarks: machine description and atomic JSON results."""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

from topokit.files import write_text_atomic

RESULTS = Path(__file__).parent / "results"


def repeat_seconds(fn, repeats: int) -> list[float]:
    """Wall-clock seconds of ``repeats`` calls of ``fn()`` (take min or median as the figure)."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return times


def machine() -> dict:
    return {"cpu_count": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version(),
            "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}


def write_results(name: str, results: dict) -> Path:
    """Write ``bench/results/<name>.json`` atomically, with the machine description."""
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / f"{name}.json"
    write_text_atomic(path, json.dumps({"machine": machine(), **results}, indent=2, default=float))
    print(json.dumps(results, indent=2, default=float))
    return path

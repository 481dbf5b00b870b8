"""The reports' Markdown: one table writer and one figure writer for the pipeline and the study."""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np

from topokit.files import write_atomic


def markdown_table(frame, digits: int = 3) -> str:
    """A pipe table of ``frame``: floats with ``digits`` decimals (``digits`` significant ones below
    0.01), non-finite floats as ``n/a``, everything else as ``str``."""
    def cell(x):
        if isinstance(x, (float, np.floating)):
            return "n/a" if not np.isfinite(x) else f"{x:.{digits}g}" if abs(x) < 1e-2 and x != 0 else f"{x:.{digits}f}"
        return str(x)

    cols = list(frame.columns)
    lines = ["| " + " | ".join(map(str, cols)) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(cell(x) for x in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join(lines)


def save_figure(fig, path: Path, dpi: int = 110) -> Path:
    """Write a matplotlib figure to ``path`` atomically and release it from pyplot (if pyplot made it)."""
    import matplotlib.pyplot as plt

    write_atomic(path, partial(fig.savefig, dpi=dpi, bbox_inches="tight"))
    plt.close(fig)
    return Path(path)

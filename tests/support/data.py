"""The shipped data files read straight with numpy and csv, not through ``atlas``: the tests' own view
of atlas/data, against which the library's loaders, presets and viewer are checked."""

from __future__ import annotations

import csv
from functools import cache
from importlib.resources import files

import numpy as np

DATA = files("atlas") / "data"


@cache
def oh2014_ipsi() -> tuple[np.ndarray, tuple[str, ...]]:
    """The ipsilateral Oh et al. 2014 matrix (213 x 213, rows are sources, diagonal included) and its
    region acronyms in matrix order, from ``oh2014_connectome.npz``. Read once; the array is
    read-only, so a test that would change it for the others fails instead."""
    with (DATA / "oh2014_connectome.npz").open("rb") as fh, np.load(fh, allow_pickle=False) as npz:
        w, acronyms = npz["W_ipsi"], tuple(str(a) for a in npz["acronyms"])
    w.setflags(write=False)
    return w, acronyms


def bt_snn_rows(name: str) -> list[dict[str, str]]:
    """The rows of one of the authors' CSV files in ``atlas/data/bt_snn`` (e.g. ``Circuit-31_regions.csv``)."""
    with (DATA / "bt_snn" / name).open("r", newline="") as fh:
        return list(csv.DictReader(fh))

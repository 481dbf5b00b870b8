"""Fixtures several test files share. Helpers that are not fixtures (graph builders a subprocess
script imports too, fake study runners, the kill -9 harness, the Ahn et al. reference implementation,
the repository's paths) are in tests/support."""

from __future__ import annotations

import pytest

from tests.support import data, graphs
from tests.support.paths import SHARED


@pytest.fixture(scope="session")
def shared_data():
    """``../shared/data``, the maintainer downloads atlas/data is built from; the test is skipped where
    it is not here."""
    if not (SHARED / "oh2014").is_dir():
        pytest.skip("../shared/data is not here")
    return SHARED


@pytest.fixture(scope="session")
def oh2014_ipsi():
    """``(W_ipsi, acronyms)`` read from the shipped npz with numpy (read-only), not through atlas."""
    return data.oh2014_ipsi()


@pytest.fixture(scope="session")
def connectome():
    """``atlas.load_connectome()``: the shipped ipsilateral connectome with its default edge rule and roles."""
    import atlas

    return atlas.load_connectome()


@pytest.fixture
def small_layered():
    """The 4-node LayeredGraph ``small`` of :func:`tests.support.graphs.small_layered` (a fresh copy per test)."""
    return graphs.small_layered()


@pytest.fixture(autouse=True)
def _keep_mplbackend():
    """``topokit`` run in-process (``main([...])``) sets ``MPLBACKEND=Agg`` for its figures; give every
    test the environment it started with, so no test depends on which ran before it in its worker."""
    import os

    before = os.environ.get("MPLBACKEND")
    yield
    if before is None:
        os.environ.pop("MPLBACKEND", None)
    else:
        os.environ["MPLBACKEND"] = before

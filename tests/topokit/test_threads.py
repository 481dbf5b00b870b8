"""topokit._threads: OpenMP's wait policy set before the first parallel kernel, never at import."""

import os
import subprocess
import sys

import pytest

from topokit._threads import prepare_parallel

_PROBE = """
import os, sys
import numpy as np
import topokit.linkcomm.similarity, topokit.motifs.kernels, topokit.nulls, topokit.motifs.census
print(os.environ.get("OMP_WAIT_POLICY", "unset"))
from topokit.motifs.census import bit_census
bit_census(np.eye(3, k=1, dtype=bool))
print(os.environ.get("OMP_WAIT_POLICY", "unset"))
"""


def _probe(**env) -> list[str]:
    base = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    done = subprocess.run([sys.executable, "-c", _PROBE], env={**base, **env}, capture_output=True, text=True,
                          check=True)
    return done.stdout.split()


def test_importing_the_kernels_sets_nothing_and_the_first_parallel_call_waits_passively():
    assert _probe() == ["unset", "passive"]


def test_the_users_own_policy_wins():
    assert _probe(OMP_WAIT_POLICY="active") == ["active", "active"]


@pytest.mark.parametrize("given, expected", [(None, "passive"), ("ACTIVE", "ACTIVE")])
def test_prepare_parallel(monkeypatch, given, expected):
    if given is None:
        monkeypatch.delenv("OMP_WAIT_POLICY", raising=False)
    else:
        monkeypatch.setenv("OMP_WAIT_POLICY", given)
    prepare_parallel()
    prepare_parallel()
    assert os.environ["OMP_WAIT_POLICY"] == expected

"""The weights' scale: with the ``mean`` diagonal the Tanimoto similarity is scale-free, so link
communities of ``c * W`` are those of ``W`` for any c > 0, even c = 1e160 (every height was 0) or
1e-160 (another partition); with the ``one`` diagonal the scale is part of the model, and weights
whose squares overflow are refused with our error."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import topokit
from topokit.errors import ConstraintError


def _graph(seed: int, scale: float = 1.0) -> topokit.Graph:
    rng = np.random.default_rng(seed)
    W = rng.random((12, 12)) * (rng.random((12, 12)) < 0.35)
    np.fill_diagonal(W, 0)
    return topokit.from_numpy(W * scale, nodes=tuple(f"n{i}" for i in range(12)))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), exponent=st.sampled_from([-160, -40, 0, 40, 160]),
       mode=st.sampled_from(["directed", "linkcomm", "undirected"]))
def test_mean_diagonal_communities_do_not_depend_on_the_weights_scale(seed, exponent, mode):
    base = topokit.link_communities(_graph(seed), diagonal="mean", mode=mode)
    scaled = topokit.link_communities(_graph(seed, 2.0 ** (exponent * 3.3219)), diagonal="mean", mode=mode)
    for height in (0.3, 0.6, 0.8):
        assert np.array_equal(base.cut(height).labels, scaled.cut(height).labels)


def test_a_power_of_two_scale_gives_the_same_bits():
    base = topokit.link_communities(_graph(3), diagonal="mean")
    scaled = topokit.link_communities(_graph(3, 2.0**500), diagonal="mean")
    assert np.array_equal(base.heights, scaled.heights) and base.best_height == scaled.best_height


def test_unit_diagonal_with_overflowing_weights_is_refused():
    with pytest.raises(ConstraintError, match="overflow.*divide the weights by a common scale"):
        topokit.link_communities(_graph(1, 1e160), diagonal="one")
    assert topokit.link_communities(_graph(1, 1e-160), diagonal="one").n_links > 0

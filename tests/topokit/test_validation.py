"""The shared argument checks: one message format, the package's own errors, and every public
entry point that declares a choice through them answers an unknown name with close suggestions."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from topokit.errors import ConstraintError, UnknownNameError
from topokit.validation import check_choice, check_number


def test_choice_returns_the_value_or_names_the_closest():
    assert check_choice("mode", "linkcomm", ("directed", "linkcomm")) == "linkcomm"
    with pytest.raises(UnknownNameError, match=r"unknown mode 'linkcom'; did you mean 'linkcomm'\? \(2 modes are known\)"):
        check_choice("mode", "linkcom", ("directed", "linkcomm"))


@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6)),
       st.floats(-100, 100), st.floats(0, 100), st.booleans(), st.booleans())
def test_number_accepts_exactly_the_values_within_the_bounds(value, low, width, low_inclusive, high_inclusive):
    high = low + width
    inside = (math.isfinite(value) and (value >= low if low_inclusive else value > low)
              and (value <= high if high_inclusive else value < high))
    if inside:
        assert check_number("x", value, low=low, high=high, low_inclusive=low_inclusive,
                            high_inclusive=high_inclusive) == value
    else:
        with pytest.raises(ConstraintError, match=r"^x must be a number (>=|>) .* and (<=|<) .*, got "):
            check_number("x", value, low=low, high=high, low_inclusive=low_inclusive, high_inclusive=high_inclusive)


@pytest.mark.parametrize("value", [2.5, "3", True, None, np.float64(3.0)])
def test_integer_means_an_integer(value):
    with pytest.raises(ConstraintError, match=r"^n must be a whole number >= 1, got "):
        check_number("n", value, low=1, integer=True)


def test_numpy_integers_are_integers():
    assert check_number("n", np.int64(3), low=1, integer=True) == 3


@pytest.mark.parametrize("call, kind", [
    (lambda: __import__("topokit").link_communities(np.ones((3, 3)), mode="linkcom"), "mode"),
    (lambda: __import__("topokit").null_graphs(np.ones((4, 4)), 2, "degre"), "null model"),
    (lambda: __import__("atlas").load_connectome("ipsi", "nonzro"), "edge rule"),
    (lambda: __import__("snn").get_task("HalfCheeta-v5"), "task"),
])
def test_entry_points_answer_unknown_names_the_same_way(call, kind):
    with pytest.raises(UnknownNameError, match=rf"^unknown {kind} '.*'; did you mean "):
        call()


def test_one_way_to_seed():
    from topokit.validation import as_rng

    a, b = as_rng(7).random(3), as_rng(np.int64(7)).random(3)
    assert np.array_equal(a, b)
    g = np.random.default_rng(1)
    assert as_rng(g) is g
    for bad in (-1, 1.5, "0", None, True):
        with pytest.raises(ConstraintError, match=r"^seed must be a whole number >= 0 or a numpy.random.Generator"):
            as_rng(bad)


def test_random_entry_points_are_seeded_by_default():
    """Same graph, same answer: no entry point draws from an unseeded stream when no seed is given."""
    import topokit

    import atlas

    net = atlas.presets.net46()
    assert topokit.net_rand(net).edge_set() == topokit.net_rand(net).edge_set()
    g = net.to_graph()
    assert np.array_equal(topokit.motif_profile(g, nulls=5).null_mean, topokit.motif_profile(g, nulls=5).null_mean)
    with pytest.raises(ConstraintError, match="seed must be"):
        topokit.net_rand(net, seed=-1)

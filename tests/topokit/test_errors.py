"""Every bad input named in the issue raises one of our exceptions, with a message that says what
was wrong and how to fix it."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from topokit import Graph, from_numpy, read_graph
from topokit.errors import (
    EmptyGraphError,
    GraphFormatError,
    InvalidGraphError,
    LabelMismatchError,
    TopokitError,
    UnknownNameError,
    closest_names,
)


@pytest.mark.parametrize("matrix", [np.ones((2, 3)), sp.csr_array(np.ones((3, 2)))])
def test_non_square(matrix):
    with pytest.raises(InvalidGraphError, match=r"must be square .*got \d+x\d+"):
        Graph(matrix)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nan_or_inf(bad):
    m = np.ones((3, 3))
    m[1, 2] = bad
    with pytest.raises(InvalidGraphError, match=r"1 weight\(s\) are NaN or infinite, first at \(1, 2\); replace"):
        from_numpy(m)


def test_negative_weights():
    m = np.array([[0, -0.5], [2.0, 0]])
    with pytest.raises(InvalidGraphError, match=r"1 weight\(s\) are negative.*LayeredGraph"):
        Graph(m)
    with pytest.raises(InvalidGraphError, match="negative"):
        Graph(sp.csr_array(m))


def test_empty_graph():
    with pytest.raises(EmptyGraphError, match="no nodes"):
        Graph(np.zeros((0, 0)))
    with pytest.raises(EmptyGraphError, match="link clustering needs at least 2 edge"):
        Graph(np.eye(3)).without_self_loops().require_edges(2, "link clustering")


def test_label_count_mismatch():
    with pytest.raises(LabelMismatchError, match="2 node names given for a graph of 3 nodes"):
        Graph(np.eye(3), nodes=("a", "b"))
    with pytest.raises(LabelMismatchError, match="4 roles given for a graph of 3 nodes"):
        Graph(np.eye(3), roles=("motor",) * 4)


def test_unknown_region_acronym_suggests_close_names(connectome):
    with pytest.raises(UnknownNameError) as info:
        connectome.subgraph(["CP", "SNR"])
    message = str(info.value)
    assert message.startswith("unknown region acronym 'SNR'; did you mean 'SNr'")
    assert "213 region acronyms are known" in message
    assert isinstance(info.value, LookupError) and isinstance(info.value, TopokitError)


def test_closest_names_ranking():
    known = ["MOp", "MOs", "MOB", "SNr", "SNc", "CA1", "CA2", "CA3", "CLA"]
    assert closest_names("MOP", known)[0] == "MOp"  # case-insensitive equality first
    assert closest_names("CA4", known)[:3] == ["CA1", "CA2", "CA3"]  # ties: longer common prefix
    assert closest_names("qqqq", known) == []
    assert closest_names("cortex", ["Isocortex, all six layers", "Thalamus"]) == ["Isocortex, all six layers"]


def test_file_that_is_not_a_graph(tmp_path):
    path = tmp_path / "readme.txt"
    path.write_text("Dear reviewer,\nplease find attached\n")
    with pytest.raises(GraphFormatError, match="neither a matrix CSV .* nor an edge list"):
        read_graph(path)
    nan_file = tmp_path / "nan.csv"
    nan_file.write_text(",a,b\na,0,nan\nb,1,0\n")
    with pytest.raises(InvalidGraphError, match="NaN or infinite"):
        read_graph(nan_file)


def test_our_errors_are_value_errors_for_generic_callers():
    for exc in (InvalidGraphError, EmptyGraphError, LabelMismatchError, GraphFormatError):
        assert issubclass(exc, ValueError) and issubclass(exc, TopokitError)


@pytest.mark.parametrize("kind, plural", [("mode", "modes"), ("policy family", "policy families"),
                                          ("motif class", "motif classes"), ("key", "keys")])
def test_unknown_name_counts_the_known_names_in_plain_english(kind, plural):
    assert f"(2 {plural} are known)" in str(UnknownNameError(kind, "zzz", ["a", "b"]))

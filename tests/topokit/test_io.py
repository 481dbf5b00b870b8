"""Graph files: hand-written CSV/TSV/GraphML inputs, writer -> reader round trips, bad files."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from topokit import Graph, read_graph, to_numpy, write_edge_list_csv, write_graphml, write_matrix_csv
from topokit.errors import GraphFormatError, InvalidGraphError


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_hand_written_matrix_csv(tmp_path):
    path = write(tmp_path, "m.csv", ",CP,SNr,MOp\nCP,0,1.5,0\nSNr,0,0,\nMOp,2,0,0.25\n")
    g = read_graph(path)
    assert g.nodes == ("CP", "SNr", "MOp") and g.name == "m"
    np.testing.assert_array_equal(to_numpy(g), [[0, 1.5, 0], [0, 0, 0], [2, 0, 0.25]])  # blank = 0


def test_hand_written_edge_lists(tmp_path):
    g = read_graph(write(tmp_path, "e.csv", "source,target,weight\nCP,SNr,1.5\nSNr,VTA,2\n"))
    assert g.nodes == ("CP", "SNr", "VTA")
    assert g.weight("CP", "SNr") == 1.5 and g.weight("SNr", "VTA") == 2.0 and g.n_edges == 2
    unweighted = read_graph(write(tmp_path, "u.csv", "Source,Target\na,b\nb,a\n"))
    np.testing.assert_array_equal(to_numpy(unweighted), [[0, 1], [1, 0]])
    undirected = read_graph(write(tmp_path, "d.csv", "source,target\na,b\n"), directed=False)
    assert not undirected.directed and undirected.weight("b", "a") == 1.0
    tsv = read_graph(write(tmp_path, "t.tsv", "source\ttarget\tweight\nx\ty\t3\n"))
    assert tsv.weight("x", "y") == 3.0


def test_reads_the_published_oh2014_matrix(shared_data):
    g = read_graph(shared_data / "oh2014" / "W_ipsi.csv")
    assert g.n_nodes == 213 and g.n_edges == 16_954
    assert g.weight("CP", "SNr") > 0 == g.weight("SNr", "CP")


graphs = st.integers(1, 6).flatmap(lambda n: arrays(
    np.float64, (n, n), elements=st.one_of(st.just(0.0), st.floats(1e-9, 1e9, allow_subnormal=False))))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(graphs)
def test_writer_reader_round_trips(tmp_path, m):
    nodes = tuple(f"n{i}" for i in range(len(m)))
    roles = tuple(["sensory", "memory", "motor", "other"][i % 4] for i in range(len(m)))
    g = Graph(m, nodes=nodes, roles=roles)
    np.testing.assert_array_equal(to_numpy(read_graph(write_matrix_csv(g, tmp_path / "m.csv"))), m)
    h = read_graph(write_graphml(g, tmp_path / "g.graphml"))
    np.testing.assert_array_equal(to_numpy(h), m)
    assert h.nodes == nodes and h.roles == roles
    if g.n_edges:  # an edge list cannot hold isolated nodes; compare on the nodes it names
        e = read_graph(write_edge_list_csv(g, tmp_path / "e.csv"))
        sub = g.subgraph(e.nodes)
        np.testing.assert_array_equal(to_numpy(e), to_numpy(sub))
        assert e.n_edges == g.n_edges


@pytest.mark.parametrize("name, content, message", [
    ("notes.csv", "this is,just text\nwith,no structure\n", "neither a matrix CSV"),
    ("empty.csv", "\n\n", "is empty"),
    ("rect.csv", ",a,b\na,0,1\n", r"as many rows \(1\) as named columns \(2\)"),
    ("names.csv", ",a,b\nb,0,1\na,1,0\n", "first column must repeat"),
    ("cells.csv", ",a,b\na,0,x\nb,1,0\n", "must be numbers"),
    ("short.csv", ",a,b\na,0\nb,1,0\n", "every row must have 2 values"),
    ("edge.csv", "source,target,weight\na,b,heavy\n", "line 2: cannot read an edge"),
    ("noedges.csv", "source,target\n", "no edges"),
    ("bad.graphml", "<graphml><oops", "not valid GraphML"),
])
def test_bad_files_raise_format_errors(tmp_path, name, content, message):
    with pytest.raises(GraphFormatError, match=message):
        read_graph(write(tmp_path, name, content))


def test_other_bad_files(tmp_path):
    with pytest.raises(GraphFormatError, match="no such file"):
        read_graph(tmp_path / "missing.csv")
    binary = tmp_path / "blob.csv"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00")
    with pytest.raises(GraphFormatError, match="not UTF-8 text .byte 0x89 at offset 0.; save it as UTF-8"):
        read_graph(binary)
    with pytest.raises(InvalidGraphError, match="repeats an edge"):
        read_graph(write(tmp_path, "dup.csv", "source,target\na,b\na,b\n"))
    with pytest.raises(InvalidGraphError, match="negative"):
        read_graph(write(tmp_path, "neg.csv", ",a,b\na,0,-1\nb,0,0\n"))


def test_writers_leave_no_partial_file(tmp_path, monkeypatch):
    import csv

    import topokit.io

    g = Graph(np.array([[0, 1.0], [0, 0]]), nodes=("a", "b"))
    target = tmp_path / "g.csv"
    target.write_text("old contents\n")
    real_writer = csv.writer

    class FailingWriter:  # the disk fills up after the header row
        def __init__(self, fh):
            self.inner, self.rows = real_writer(fh), 0

        def writerow(self, row):
            self.rows += 1
            if self.rows > 1:
                raise OSError("disk full")
            self.inner.writerow(row)

    monkeypatch.setattr(topokit.io.csv, "writer", FailingWriter)
    with pytest.raises(OSError, match="disk full"):
        write_matrix_csv(g, target)
    assert target.read_text() == "old contents\n"
    assert [p.name for p in tmp_path.iterdir()] == ["g.csv"]
    monkeypatch.undo()
    write_edge_list_csv(g, target)
    assert target.read_text().splitlines() == ["source,target,weight", "a,b,1.0"]


def test_atomic_path_keeps_the_suffix_and_leaves_nothing_when_writing_fails(tmp_path):
    from topokit.files import atomic_path

    target = tmp_path / "plot.png"
    with atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".png" and tmp != target
        tmp.write_bytes(b"done")
    assert target.read_bytes() == b"done"
    with pytest.raises(RuntimeError, match="disk full"), atomic_path(target) as tmp:
        tmp.write_bytes(b"half")
        raise RuntimeError("disk full")
    assert target.read_bytes() == b"done" and sorted(p.name for p in tmp_path.iterdir()) == ["plot.png"]

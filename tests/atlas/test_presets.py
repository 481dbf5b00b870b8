"""NET-31/46/49 presets against the authors' tables and the raw Oh 2014 matrix, read independently."""

import numpy as np
import pytest

from topokit import Graph
from topokit.errors import ConstraintError, LabelMismatchError, UnknownNameError

from atlas import presets
from tests.support.data import bt_snn_rows


@pytest.mark.parametrize("n, counts", [(31, (6, 23, 2)), (46, (8, 36, 2)), (49, (10, 37, 2))])
def test_layers_match_the_paper_and_the_authors_table(n, counts):
    lg = presets.preset(f"NET-{n}")
    s = lg.summary()
    assert (s["n_input"], s["n_hidden"], s["n_motor"]) == counts == tuple(
        presets.PAPER_COUNTS[f"NET-{n}"][k] for k in ("n_input", "n_hidden", "n_motor"))
    rows = bt_snn_rows(f"Circuit-{n}_regions.csv")
    assert lg.nodes == tuple(r["acronym"] for r in rows)
    for r, layer in zip(rows, lg.layers):
        expected = "motor" if r["output"] == "1" else "input" if r["input"] == "1" else "hidden"
        assert layer == expected
    if n == 31:
        assert lg.layers[lg.nodes.index("MGd")] == "input"  # flagged input and hidden
    if n == 49:
        assert lg.layers[lg.nodes.index("MOB")] == lg.layers[lg.nodes.index("SSp-bfd")] == "hidden"


@pytest.mark.parametrize("n, n_off_diagonal", [(31, 448), (46, 872), (49, 1021)])
def test_connectome_edges_are_every_nonzero_cell_among_the_regions(n, n_off_diagonal, oh2014_ipsi):
    w, acronyms = oh2014_ipsi
    lg = presets.preset(f"NET-{n}", seed=3)
    idx = [acronyms.index(a) for a in lg.nodes]
    sub = w[np.ix_(idx, idx)].copy()
    np.fill_diagonal(sub, 0)
    expected = {(lg.nodes[i], lg.nodes[j]): sub[i, j] for i, j in zip(*np.nonzero(sub))}
    got = {(lg.nodes[s], lg.nodes[t]): x for s, t, x in zip(lg.sources, lg.targets, lg.weights)}
    assert got == expected and len(got) == n_off_diagonal
    assert lg.n_excitatory == round(0.7 * n_off_diagonal)


def test_authors_net46_is_the_published_720_edges(oh2014_ipsi):
    w, acronyms = oh2014_ipsi
    rows = bt_snn_rows("Halfcheetah_46_edges.csv")
    lg = presets.net46(edges="authors")
    assert lg.n_edges == 720 == len(rows) and (lg.n_excitatory, lg.n_inhibitory) == (515, 205)
    got = {(lg.nodes[s], lg.nodes[t]): (x, int(g)) for s, t, x, g in zip(lg.sources, lg.targets, lg.weights, lg.signs)}
    for r in rows:
        weight, sign = got[r["src_region"], r["dst_region"]]
        assert sign == (1 if r["type"] == "ex" else -1)
        assert weight == w[acronyms.index(r["src_region"]), acronyms.index(r["dst_region"])]
        assert weight == pytest.approx(float(r["weight"]), abs=5e-5)
    assert presets.net46(edges="authors", self_loops=False).n_edges == 720 - 16


def test_authors_trained_net46_is_the_optimized_file_topology(oh2014_ipsi):
    w, acronyms = oh2014_ipsi
    rows = bt_snn_rows("Halfcheetah_46-optimized_edges.csv")
    initial = {(r["src_region"], r["dst_region"]) for r in bt_snn_rows("Halfcheetah_46_edges.csv")}
    lg = presets.net46(edges="authors_trained")
    got = {(lg.nodes[s], lg.nodes[t]): (x, int(g)) for s, t, x, g in zip(lg.sources, lg.targets, lg.weights, lg.signs)}
    assert set(got) == {(r["src_region"], r["dst_region"]) for r in rows} and initial < set(got)
    for r in rows:
        weight, sign = got[r["src_region"], r["dst_region"]]
        assert sign == (1 if r["type"] == "ex" else -1)
        assert weight == w[acronyms.index(r["src_region"]), acronyms.index(r["dst_region"])] > 0


def test_signs_are_seeded_and_rules_selectable():
    a, b = presets.net31(seed=5), presets.net31(seed=5)
    np.testing.assert_array_equal(a.signs, b.signs)
    assert not np.array_equal(a.signs, presets.net31(seed=6).signs)
    dale = presets.net31(sign_rule="dale", seed=1)
    for node in range(dale.n_nodes):  # Dale's law: one sign per source neuron
        assert len(set(dale.signs[dale.sources == node].tolist())) <= 1
    assert presets.net46(edges="authors", sign_rule="edge", seed=0).n_excitatory == round(0.7 * 720)


@pytest.mark.parametrize("name", presets.PRESETS)
def test_layers_from_roles_follow_the_connectome_roles(name):
    import atlas

    role = dict(zip(atlas.regions().acronym, atlas.regions().role))
    lg = presets.preset(name, layers="roles")
    expected = {"sensory": "input", "motor": "motor", "memory": "hidden", "other": "hidden"}
    assert lg.layers == tuple(expected[role[a]] for a in lg.nodes)


def test_compare_to_paper_table():
    table = presets.compare_to_paper()
    assert list(table.preset) == ["NET-31", "NET-46", "NET-49", "NET-46", "NET-46"]
    assert (table.n_input == table.paper_n_input).all() and (table.n_motor == table.paper_n_motor).all()
    assert list(table.n_edges) == [448, 872, 1021, 720, 802]
    trained = table.iloc[4]  # the paper's NET-46 counts are those of the authors' trained file
    assert (trained.n_edges, trained.n_excitatory, trained.n_inhibitory) == (802, 575, 227) == (
        trained.paper_n_edges, trained.paper_n_excitatory, trained.paper_n_inhibitory)


def test_bad_input_names_the_problem(oh2014_ipsi):
    w, acronyms = oh2014_ipsi
    keep = [i for i, a in enumerate(acronyms) if a != "MGd"]
    user = Graph(w[np.ix_(keep, keep)], nodes=[acronyms[i] for i in keep], name="mine")
    with pytest.raises(UnknownNameError, match="NET-31 region.*'MGd'"):
        presets.net31(user)
    assert presets.net46(user).n_nodes == 46  # NET-46 does not use MGd
    with pytest.raises(UnknownNameError, match="preset 'NET-30'.*NET-31"):
        presets.preset("NET-30")
    with pytest.raises(ConstraintError, match="NET-46 only"):
        presets.preset("NET-31", edges="authors")
    with pytest.raises(UnknownNameError, match="edge source"):
        presets.net46(edges="author")
    sparse = Graph(np.where(w > 0.5, w, 0), nodes=acronyms)
    with pytest.raises(LabelMismatchError, match="has no edge"):
        presets.net46(sparse, edges="authors")

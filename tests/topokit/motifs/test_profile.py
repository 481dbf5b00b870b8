"""MotifProfile statistics against a naive recomputation with networkx, determinism, bad input, CLI."""

from __future__ import annotations

import json

import matplotlib

matplotlib.use("Agg")

import networkx as nx
import numpy as np
import pandas as pd
import pytest

import topokit
from topokit.errors import ConstraintError, InvalidGraphError, UnknownNameError
from topokit.motifs.classes import MOTIFS
from topokit.motifs.profile import p_values

from brain_topokit.cli.main import main as cli


def random_graph(n=14, p=0.3, seed=0, name="g"):
    rng = np.random.default_rng(seed)
    a = (rng.random((n, n)) < p).astype(float)
    return topokit.Graph(a, name=name)


def nx_counts(graph) -> np.ndarray:
    """The 13 connected counts in motif order, by networkx (self-loops dropped)."""
    g = topokit.to_networkx(graph)
    g.remove_edges_from(list(nx.selfloop_edges(g)))
    census = nx.triadic_census(g)
    return np.array([census[m.name] for m in MOTIFS])


@pytest.mark.parametrize("model", topokit.NULL_MODELS)
def test_profile_equals_a_naive_recomputation(model):
    g = random_graph(seed=1)
    prof = topokit.motif_profile(g, 40, model, seed=3)
    nulls = topokit.null_graphs(g, 40, model, seed=3)  # the same seed draws the same nulls
    observed = nx_counts(g)
    null_counts = np.stack([nx_counts(x) for x in nulls])
    assert np.array_equal(prof.counts, observed) and np.array_equal(prof.null_counts, null_counts)
    assert np.allclose(prof.frequency, observed / observed.sum())
    assert np.allclose(prof.null_mean, null_counts.mean(0)) and np.allclose(prof.null_std, null_counts.std(0))
    sd = null_counts.std(0)
    assert np.allclose(prof.z[sd > 0], ((observed - null_counts.mean(0)) / np.where(sd > 0, sd, 1))[sd > 0])
    assert np.isnan(prof.z[sd == 0]).all()
    share = np.array([(null_counts[:, k] >= observed[k]).mean() for k in range(13)])
    assert np.allclose(prof.p, share)
    assert np.allclose(prof.credible_frequency, observed / observed.sum() * (1 - share))


def test_p_conventions_and_ties_by_hand():
    observed = np.array([5, 0, 9])
    nulls = np.array([[3, 0, 1], [5, 0, 2], [7, 1, 3], [5, 0, 4]])
    assert p_values(observed, nulls, "fraction").tolist() == [3 / 4, 1.0, 0.0]  # ties count as >=
    assert p_values(observed, nulls, "plus_one").tolist() == [4 / 5, 1.0, 1 / 5]
    with pytest.raises(UnknownNameError):
        p_values(observed, nulls, "two_sided")


def test_same_seed_identical_profile_other_seed_not():
    g = random_graph(seed=2)
    one, two = (topokit.motif_profile(g, 30, "degree", seed=5) for _ in range(2))
    for field in ("counts", "null_counts", "null_mean", "null_std", "z", "p", "credible_frequency"):
        assert np.array_equal(getattr(one, field), getattr(two, field), equal_nan=True)
    other = topokit.motif_profile(g, 30, "degree", seed=6)
    assert not np.array_equal(one.null_counts, other.null_counts)


def test_a_feed_forward_rich_graph_scores_motif_5():
    """Planted feed-forward loops on a sparse random background: motif 5 over-represented."""
    rng = np.random.default_rng(0)
    a = (rng.random((60, 60)) < 0.01).astype(float)
    for i in range(0, 59, 3):
        a[i, i + 1] = a[i + 1, i + 2] = a[i, i + 2] = 1
    prof = topokit.motif_profile(topokit.Graph(a), 200, "erdos_renyi", seed=0)
    frame = prof.to_frame()
    assert frame.loc[5, "triad"] == "030T" and frame.loc[5, "z"] > 5 and frame.loc[5, "p"] == 0
    assert frame.loc[5, "credible_frequency"] == pytest.approx(frame.loc[5, "frequency"])
    assert prof.accepted_swaps_per_edge != prof.accepted_swaps_per_edge  # NaN for G(n, m)


def test_frame_compare_and_plots(tmp_path):
    a, b = random_graph(seed=3, name="A"), random_graph(seed=4, name="A")
    pa, pb = topokit.motif_profile(a, 20, seed=0), topokit.motif_profile(b, 20, seed=0)
    frame = pa.to_frame()
    assert frame.index.tolist() == list(range(1, 14)) and frame.attrs["nulls"] == 20
    assert {"triad", "milo_id", "count", "frequency", "z", "p", "credible_frequency"} <= set(frame.columns)
    data = json.loads(pa.to_json())
    assert data["nulls"] == 20 and data["mixing"]["accepted_per_edge_min"] is None and len(data["motifs"]) == 13
    assert data["motifs"][4]["triad"] == "030T" and data["motifs"][4]["count"] == int(pa.counts[4])
    comparison = pa.compare([pb], what="z")
    table = comparison.to_frame()
    assert table.columns.tolist() == ["A", "A (2)"] and np.allclose(table["A (2)"], pb.z, equal_nan=True)
    pa.plot().figure.savefig(tmp_path / "one.png")
    comparison.plot().figure.savefig(tmp_path / "two.png")
    with pytest.raises(UnknownNameError):
        pa.compare(pb, what="zz")


@pytest.mark.parametrize("kwargs, error, match", [
    ({"nulls": 0}, ConstraintError, "nulls must be"),
    ({"null_model": "uniform"}, UnknownNameError, "null model"),
    ({"p_convention": "exact"}, UnknownNameError, "p convention"),
])
def test_bad_parameters(kwargs, error, match):
    with pytest.raises(error, match=match):
        topokit.motif_profile(random_graph(), **kwargs)


def test_bad_graphs():
    with pytest.raises(InvalidGraphError, match="undirected"):
        topokit.motif_profile(random_graph().to_undirected(), 5)
    with pytest.raises(InvalidGraphError, match="at least 3 nodes"):
        topokit.motif_profile(topokit.Graph(np.ones((2, 2))), 5)
    matching = np.zeros((4, 4))
    matching[0, 1] = matching[2, 3] = 1  # no two edges share a node
    with pytest.raises(ConstraintError, match="no connected triad"):
        topokit.motif_profile(topokit.Graph(matching), 5)
    with pytest.raises(ConstraintError, match="complete"):
        topokit.motif_profile(topokit.Graph(np.ones((4, 4)), name="K4"), 5, "degree")


# -- command line ---------------------------------------------------------------------------------
def test_cli_writes_csv_and_png(tmp_path, capsys):
    g = random_graph(12, 0.3, 7, name="toy")
    path = tmp_path / "toy.csv"
    topokit.write_matrix_csv(g, path)
    out = tmp_path / "out"
    assert cli(["motifs", str(path), "--nulls", "30", "--null-model", "degree", "--seed", "1", "--out", str(out)]) == 0
    (csv,) = out.glob("motifs_*.csv")
    table = pd.read_csv(csv, index_col="motif")
    expected = topokit.motif_profile(topokit.read_graph(path), 30, "degree", seed=1).to_frame()
    assert np.allclose(table["credible_frequency"], expected["credible_frequency"])
    assert (out / "motifs.png").stat().st_size > 10_000


def test_cli_presets_side_by_side(tmp_path):
    out = tmp_path / "out"
    assert cli(["motifs", "--preset", "NET-31", "NET-46", "--nulls", "20", "--out", str(out)]) == 0
    table = pd.read_csv(out / "motifs_comparison.csv", index_col="motif")
    assert table.columns.tolist() == ["NET-31", "NET-46"] and len(table) == 13


def test_cli_reports_bad_input(tmp_path, capsys):
    assert cli(["motifs", "--regions", "MOs", "NOPE", "--out", str(tmp_path)]) == 2
    assert "unknown region acronym 'NOPE'" in capsys.readouterr().err
    assert cli(["motifs", "--regions", "MOs", "MOp", "SSp-bfd", "--nulls", "0", "--out", str(tmp_path)]) == 2
    assert "nulls must be" in capsys.readouterr().err

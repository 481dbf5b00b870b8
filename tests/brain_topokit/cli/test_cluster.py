"""``topokit cluster`` end to end on a small edge list whose answer is known by hand."""

import itertools
import json

import pandas as pd

from brain_topokit.cli.main import main


def _two_cliques(path):
    edges = list(itertools.combinations(range(4), 2)) + list(itertools.combinations(range(4, 8), 2)) + [(3, 4)]
    path.write_text("source,target\n" + "".join(f"n{a},n{b}\n" for a, b in edges))
    return path


def test_cluster_writes_tables_and_plots(tmp_path, capsys):
    graph = _two_cliques(tmp_path / "g.csv")
    out = tmp_path / "out"
    code = main(["cluster", str(graph), "--undirected", "--similarity", "jaccard", "--out", str(out), "--no-progress"])
    assert code == 0
    clusters = pd.read_csv(out / "clusters.csv")
    assert clusters.n_links.tolist() == [6, 6, 1] and clusters.n_nodes.tolist() == [4, 4, 2]  # max-D cut, by hand
    assert clusters.nodes[2] == "n3;n4"
    summary = json.loads((out / "summary.json").read_text())
    assert abs(summary["best_height"] - 0.2) < 1e-12 and abs(summary["partition_density"] - 12 / 13) < 1e-12
    links = pd.read_csv(out / "links.csv")
    assert len(links) == 13 and set(links.cluster) == {0, 1, 2}
    density = pd.read_csv(out / "density.csv")
    assert density.n_clusters.tolist() == [5, 3, 1]  # h=0: a triangle and a 3-star per clique + bridge
    for png in ("dendrogram.png", "participation.png", "connectedness.png", "figure2.png"):
        assert (out / png).read_bytes()[:4] == b"\x89PNG"
    assert not list(out.glob("*.tmp*"))


def test_cluster_at_height_and_bad_input(tmp_path, capsys):
    graph = _two_cliques(tmp_path / "g.csv")
    out = tmp_path / "cut"
    assert main(["cluster", str(graph), "--undirected", "--similarity", "jaccard", "--height", "0.9",
                 "--no-plots", "--out", str(out)]) == 0
    assert pd.read_csv(out / "clusters.csv").n_links.tolist() == [13]
    tiny = tmp_path / "tiny.csv"
    tiny.write_text("source,target\na,b\n")
    assert main(["cluster", str(tiny), "--out", str(tmp_path / "x")]) == 2
    assert "at least 2 links" in capsys.readouterr().err


def test_participation_csv_lists_clusters_of_min_links(tmp_path):
    graph = _two_cliques(tmp_path / "g.csv")
    out = tmp_path / "p"
    assert main(["cluster", str(graph), "--undirected", "--similarity", "jaccard", "--no-plots",
                 "--min-links", "2", "--out", str(out)]) == 0
    table = pd.read_csv(out / "participation.csv", index_col=0)
    assert list(table.columns) == ["0", "1"]  # the bridge (1 link) is left out
    assert table["0"].sum() == 4 and table.loc["n3"].tolist() == [1, 0] and table.loc["n4"].tolist() == [0, 1]

"""Bad input through the command line and the API: every case ends in exit 0 with a result or exit
2 with one line ``topokit CMD: error: ...`` and no traceback (CLI), or in one of our own errors (API).

A table of distinct bad inputs (flags x values, malformed files) is checked case by case; hypothesis
then writes random malformed CSV/GraphML/roles files and random argument vectors for cluster,
motifs, select and info on tiny graphs."""

from __future__ import annotations

import contextlib
import io
import json
import tempfile
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import topokit
from topokit.errors import TopokitError

from brain_topokit.cli.main import main

GOOD_CSV = "source,target,weight\na,b,1\nb,c,2\nc,a,1\na,c,3\nc,d,1\nd,a,2\n"
ROLES = "node,role\na,sensory\nb,memory\nc,motor\nd,other\n"


def run_cli(argv: list[str], folder: Path) -> tuple[int, str]:
    """Exit status and stderr of ``topokit ARGV`` run in-process; a traceback fails the test."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = main([a.replace("{dir}", str(folder)) for a in argv])
        except SystemExit as exc:  # argparse
            rc = exc.code
    return rc, err.getvalue()


def assert_clean(rc: int, stderr: str, argv: list[str]) -> None:
    assert "Traceback" not in stderr, stderr
    assert rc in (0, 2), (argv, rc, stderr)
    if rc == 2:
        errors = [line for line in stderr.splitlines() if ": error: " in line]
        assert len(errors) == 1 and errors[0].startswith(f"topokit {argv[0]}: error: "), stderr
        assert stderr.rstrip().splitlines()[-1] == errors[0]


def files(folder: Path) -> None:
    (folder / "g.csv").write_text(GOOD_CSV)
    (folder / "roles.csv").write_text(ROLES)
    (folder / "a_file").write_text("x")
    (folder / "sub").mkdir(exist_ok=True)


# -- the table of bad inputs -----------------------------------------------------------------------
BAD_VALUES = {
    "cluster": {"--height": ["-0.5", "1.5", "2", "x", "nan", "inf"], "--min-links": ["0", "-3", "x"],
                "--dirweight": ["2", "-1", "x", "nan"], "--linkage": ["singel", "average2"], "--mode": ["both", "Directed"],
                "--ties": ["fine", "coarse"], "--diagonal": ["two"], "--similarity": ["cosine"], "--combine": ["min"],
                "--hemisphere": ["left"], "--edge-rule": ["all"], "--alpha": ["x"], "--min-weight": ["x"],
                "--settings": ["wang"], "--out": ["{dir}/a_file", "{dir}/a_file/deeper"],
                "--roles": ["{dir}/missing.csv", "{dir}/g.csv"]},
    "motifs": {"--nulls": ["0", "-1", "x", "2.5"], "--swaps-per-edge": ["0", "-1", "1e9", "nan"],
               "--accepted-per-edge": ["-1", "nan", "x"], "--null-model": ["uniform"], "--seed": ["-1", "x"],
               "--out": ["{dir}/a_file", "{dir}/a_file/x"], "--p-convention": ["plus1"], "--plot": ["z_score"],
               "--roles": ["{dir}/missing.csv"]},
    "select": {"--top": ["0", "-1", "x"], "--heights": ["2", "-0.1", "x"], "--rank": ["best"],
               "--n-nodes": ["x"], "--out": ["{dir}/a_file", "{dir}/a_file/x"], "--sign-rule": ["half"],
               "--seed": ["-1", "x"], "--settings": ["paper"], "--linkage": ["complete"], "--min-sensory": ["x"],
               "--connectedness": ["x"], "--density": ["x"], "--ei-ratio": ["x"], "--roles": ["{dir}/missing.csv"]},
    "info": {"--top": ["x", "1.5"], "--alpha": ["x"], "--min-weight": ["x"], "--bogus": ["1"]},
}
GRAPH_FILES = {  # name -> content written as GRAPH (bytes: written raw)
    "latin1.csv": "source,target\nSchrödinger,b\n".encode("latin-1"),
    "empty.csv": "", "header_only.csv": "source,target,weight\n", "zero.csv": "source,target,weight\na,b,0\nb,c,1\n",
    "negative.csv": "source,target,weight\na,b,-1\nb,c,1\n", "nan.csv": "source,target,weight\na,b,nan\nb,c,1\n",
    "text_weight.csv": "source,target,weight\na,b,strong\n", "short_row.csv": "source,target,weight\na\n",
    "duplicate.csv": "source,target\na,b\na,b\nb,c\n", "neither.csv": "x,y\n1,2\n",
    "ragged_matrix.csv": ",a,b\na,0,1\nb,1\n", "matrix_names.csv": ",a,b\nb,0,1\na,1,0\n",
    "matrix_text.csv": ",a,b\na,0,x\nb,1,0\n", "binary.csv": b"\x89PNG\r\n\x1a\n\xff\xfe\x00",
    "bad.graphml": "<graphml><graph><node id='a'/>", "no_edges.csv": ",a,b\na,0,0\nb,0,0\n",
    "self_loops.csv": "source,target\na,a\nb,b\n", "folder": None,
}


def bad_cases():
    cases = []
    for command, flags in BAD_VALUES.items():
        for flag, values in flags.items():
            for value in values:
                graph = [] if command == "info" else ["{dir}/g.csv"]
                extra = {"select": ["--roles", "{dir}/roles.csv"],
                         "motifs": ["--nulls", "5", "--null-model", "degree"]}.get(command, [])
                extra = [] if flag in extra else extra
                out = [] if command == "info" or flag == "--out" else ["--out", "{dir}/out"]
                cases.append([command, *graph, *extra, *out, flag, value])
    for name in GRAPH_FILES:
        for command in ("cluster", "motifs", "select"):
            cases.append([command, f"{{dir}}/{name}", "--out", "{dir}/out",
                          *{"cluster": ["--no-plots"], "motifs": ["--nulls", "3"], "select": ["--roles", "{dir}/roles.csv"]}[command]])
    cases += [["select", "{dir}/g.csv", "--out", "{dir}/out"],  # no roles
              ["select", "{dir}/g.csv", "--roles", "{dir}/bad_roles.csv", "--out", "{dir}/out"],
              ["select", "{dir}/g.csv", "--roles", "{dir}/unknown_roles.csv", "--out", "{dir}/out"],
              ["cluster", "--roles", "{dir}/roles.csv", "--out", "{dir}/out"],  # roles without GRAPH
              ["motifs", "--regions", "NOPE", "--out", "{dir}/out"], ["motifs", "--preset", "NET-99", "--out", "{dir}/out"]]
    return cases


BAD_CASES = bad_cases()


def write_graph_files(folder: Path) -> None:
    files(folder)
    for name, content in GRAPH_FILES.items():
        if content is None:
            (folder / name).mkdir(exist_ok=True)
        elif isinstance(content, bytes):
            (folder / name).write_bytes(content)
        else:
            (folder / name).write_text(content)
    (folder / "bad_roles.csv").write_text("name,kind\na,sensory\n")
    (folder / "unknown_roles.csv").write_text(ROLES + "zz,motor\n")


@pytest.mark.parametrize("argv", BAD_CASES, ids=lambda a: " ".join(a).replace("{dir}/", ""))
def test_bad_cli_input_is_one_line_exit_2(argv, tmp_path):
    write_graph_files(tmp_path)
    rc, stderr = run_cli(argv, tmp_path)
    assert_clean(rc, stderr, argv)
    assert rc == 2, (argv, stderr)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())  # checked before any work


def test_enough_distinct_bad_inputs():
    assert len({tuple(c) for c in BAD_CASES}) == len(BAD_CASES)
    assert len(BAD_CASES) + len(API_CASES) >= 150


# -- the API -----------------------------------------------------------------------------------
def _g():
    return topokit.Graph(np.array([[0, 1.0, 1], [1, 0, 1], [0, 1, 0]]))


def _string_weights():
    g = nx.DiGraph()
    g.add_edge("a", "b", weight="heavy")
    return topokit.from_networkx(g)


API_CASES = {
    "complex": lambda: topokit.Graph(np.array([[0, 1 + 2j], [1, 0]])),
    "complex sparse": lambda: topokit.Graph(__import__("scipy.sparse").sparse.csr_array(np.array([[0, 1j], [1, 0]]))),
    "string weights": _string_weights,
    "net_rand of a Graph": lambda: topokit.net_rand(_g()),
    "net_rand seed -1": lambda: topokit.net_rand(topokit.LayeredGraph.from_graph(
        _g().with_roles(["sensory", "memory", "motor"])), seed=-1),
    "cut 1.5": lambda: topokit.link_communities(_g()).cut(1.5),
    "cut -0.1": lambda: topokit.link_communities(_g()).cut(-0.1),
    "ties": lambda: topokit.link_communities(_g(), ties="first"),
    "select top 0": lambda: topokit.select(_g().with_roles(["sensory", "memory", "motor"]), top=0),
    "select top -1": lambda: topokit.select(_g().with_roles(["sensory", "memory", "motor"]), top=-1),
    "select no roles": lambda: topokit.select(_g()),
    "accepted_per_edge": lambda: topokit.motif_profile(_g(), 3, "degree", accepted_per_edge=-1),
    "record edited": lambda: _edited_record(),
    "read a folder": lambda: topokit.read_graph(tempfile.gettempdir()),
    "read a missing file": lambda: topokit.read_graph("/nonexistent/graph.csv"),
    "non-square": lambda: topokit.Graph(np.ones((2, 3))),
    "NaN weight": lambda: topokit.Graph(np.array([[0, np.nan], [1, 0]])),
    "multigraph": lambda: topokit.from_networkx(nx.MultiDiGraph([("a", "b"), ("a", "b")])),
    "nulls 0": lambda: topokit.motif_profile(_g(), 0),
    "unknown null model": lambda: topokit.null_graphs(_g(), 2, "uniform"),
    "not a graph": lambda: topokit.link_communities("graph.csv"),
}


def _edited_record():
    from topokit.files import read_checked_json, write_checked_json

    with tempfile.TemporaryDirectory() as d:
        path = write_checked_json(Path(d) / "r.json", {"final": 34.53})
        path.write_text(path.read_text().replace("34.53", "534.53"))
        read_checked_json(path)


@pytest.mark.parametrize("name", API_CASES)
def test_bad_api_input_raises_our_error(name):
    with pytest.raises(TopokitError) as info:
        API_CASES[name]()
    assert len(str(info.value)) > 20


# -- hypothesis: random files and argument vectors ------------------------------------------------------
TOKENS = ["source", "target", "weight", "a", "b", "c", "1", "0", "-1", "2.5", "nan", "inf", "x", "", "é", '"', " "]
csv_text = st.lists(st.lists(st.sampled_from(TOKENS), min_size=1, max_size=4).map(",".join),
                    min_size=0, max_size=6).map("\n".join)
graphml_text = st.builds(
    lambda w, cut, role: (f"<?xml version='1.0'?><graphml xmlns='http://graphml.graphdrawing.org/xmlns'>"
                          f"<key id='w' for='edge' attr.name='weight' attr.type='string'/>"
                          f"<key id='r' for='node' attr.name='role' attr.type='string'/><graph edgedefault='directed'>"
                          f"<node id='a'><data key='r'>{role}</data></node><node id='b'/><node id='c'/>"
                          f"<edge source='a' target='b'><data key='w'>{w}</data></edge><edge source='b' target='c'/>"
                          f"<edge source='c' target='a'/></graph></graphml>")[:cut],
    st.sampled_from(["1", "0", "-2", "x", "nan", ""]), st.integers(0, 600), st.sampled_from(["sensory", "boss"]))
VALUES = ["0", "1", "-1", "0.5", "2", "x", "nan", "1e9", "3"]
FLAGS = {"cluster": ["--height", "--min-links", "--dirweight", "--linkage", "--mode", "--ties", "--settings"],
         "motifs": ["--nulls", "--swaps-per-edge", "--accepted-per-edge", "--seed", "--null-model"],
         "select": ["--top", "--heights", "--min-sensory", "--seed", "--n-nodes"], "info": ["--top", "--alpha"]}
FIXED = {"cluster": ["--no-plots"], "motifs": ["--nulls", "5"], "select": ["--roles", "{dir}/roles.csv"], "info": []}


@st.composite
def argument_vectors(draw):
    command = draw(st.sampled_from(sorted(FLAGS)))
    argv = [command]
    if command != "info":
        argv += ["{dir}/graph" + draw(st.sampled_from([".csv", ".graphml"])), "--out", "{dir}/out"]
    argv += FIXED[command]
    for flag in draw(st.lists(st.sampled_from(FLAGS[command]), max_size=3, unique=True)):
        argv += [flag, *draw(st.lists(st.sampled_from(VALUES + ["single", "linkcomm", "degree"]), min_size=1,
                                      max_size=2))]
    return argv


@settings(deadline=None, max_examples=40, suppress_health_check=[HealthCheck.too_slow])
@given(argument_vectors(), csv_text, graphml_text)
def test_random_files_and_arguments_end_cleanly(argv, csv_content, graphml_content):
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        files(folder)
        (folder / "graph.csv").write_text(csv_content if len(csv_content) % 3 else GOOD_CSV)
        (folder / "graph.graphml").write_text(graphml_content)
        rc, stderr = run_cli(argv, folder)
        assert_clean(rc, stderr, argv)
        if rc == 0 and argv[0] == "cluster":
            summary = json.loads((folder / "out" / "summary.json").read_text())
            assert summary["n_links"] >= 2 and 0 <= summary["cut_height"] <= 1

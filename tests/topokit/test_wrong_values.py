"""Wrong values that once passed silently or reached numpy: ``directed='False'`` made a directed graph,
``from_scipy('...')`` gave scipy's message, a GraphML edge of weight 0 vanished (a CSV refuses it), and
messages pluralised plurals ("settingses", "tieses")."""

import networkx as nx
import numpy as np
import pytest

import topokit
from topokit.errors import ConstraintError, GraphFormatError, InvalidGraphError, UnknownNameError, _plural


@pytest.mark.parametrize("directed", ["False", "True", 0, 1, None])
def test_directed_must_be_a_boolean(directed):
    with pytest.raises(ConstraintError, match="directed must be True or False"):
        topokit.from_numpy([[0, 1], [1, 0]], directed=directed)


def test_a_numpy_boolean_is_a_boolean():
    assert not topokit.from_numpy([[0, 1], [1, 0]], directed=np.bool_(False)).directed


@pytest.mark.parametrize("value", ["graph.npz", [[0, 1], [1, 0]], 3])
def test_from_scipy_wants_a_sparse_matrix(value):
    with pytest.raises(InvalidGraphError, match="from_scipy needs a scipy.sparse matrix"):
        topokit.from_scipy(value)


def test_a_graphml_edge_of_weight_zero_is_refused_naming_the_file_and_edge(tmp_path):
    g = nx.DiGraph()
    g.add_edge("a", "b", weight=0.0)
    g.add_edge("b", "c", weight=1.5)
    path = tmp_path / "g.graphml"
    nx.write_graphml(g, path)
    with pytest.raises(GraphFormatError, match=r"g\.graphml: the edge a -> b has weight 0"):
        topokit.read_graph(path)
    g.remove_edge("a", "b")
    nx.write_graphml(g, path)
    assert topokit.read_graph(path).n_edges == 1


@pytest.mark.parametrize("noun, plural", [("settings", "settings"), ("ties", "ties"), ("rules", "rules"),
                                          ("mode", "modes"), ("class", "classes"), ("family", "families"),
                                          ("link-community settings", "link-community settings"), ("bias", "biases"),
                                          ("box", "boxes"), ("day", "days")])
def test_plurals(noun, plural):
    assert _plural(noun) == plural


def test_the_unknown_settings_message_reads_as_english():
    with pytest.raises(UnknownNameError, match=r"\(3 link-community settings are known\)$"):
        topokit.link_communities([[0, 1], [1, 0]], settings="wang")


def test_roles_on_some_nodes_only_are_refused_naming_one_without():
    from topokit.errors import LabelMismatchError

    g = nx.DiGraph()
    g.add_edge("a", "b", weight=1.0)
    g.add_edge("b", "c", weight=1.0)
    nx.set_node_attributes(g, {"a": "sensory", "b": "motor"}, "role")
    with pytest.raises(LabelMismatchError, match="node 'c' has no 'role' \\(1 of 3 nodes lack one\\)"):
        topokit.from_networkx(g)
    g.nodes["c"]["role"] = "other"
    assert topokit.from_networkx(g).roles == ("sensory", "motor", "other")
    h = nx.DiGraph([("a", "b")])
    assert topokit.from_networkx(h).roles is None

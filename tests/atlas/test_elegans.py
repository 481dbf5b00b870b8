"""The shipped C. elegans connectome (atlas.elegans) and roles from a node table (topokit.roles).

Ground truth: the figures Varshney et al. 2011 publish (2,194 directed chemical connections among
279 connected neurons, 1,410 neuromuscular junctions), rows of their NeuronConnect.xls read by hand
(ASHL -> AVAL: Sp 2; AVAL -> VA08: S 9; AVAL -> AVDL: S 1 besides R 1 and Rp 12, which are AVDL's
synapses onto AVAL seen from the receiving side), and Cook et al. 2019's classes (ASH is an amphid
sensory neuron, AVA a command interneuron, VA8 a ventral-cord motor neuron, RIM an interneuron there
though a motor neuron in White et al. 1986)."""

import doctest

import numpy as np
import pandas as pd
import pytest

import topokit
import topokit.roles
from topokit.errors import ConstraintError, LabelMismatchError, UnknownNameError

import atlas
import atlas.elegans


@pytest.fixture(scope="module")
def worm():
    return atlas.load_elegans()


@pytest.fixture(scope="module")
def neurons():
    return atlas.elegans_neurons()


def test_neuron_table(neurons):
    assert len(neurons) == 280 and neurons.neuron.is_unique
    assert neurons["class"].value_counts().to_dict() == {"motor": 116, "sensory": 83, "interneuron": 81}
    by_name = neurons.set_index("neuron")
    for neuron, cls, group in [("ASHL", "sensory", "SN5"), ("AVAL", "interneuron", "IN1"),
                               ("VA8", "motor", "ventral cord"), ("RIML", "interneuron", "IN1"),
                               ("HSNL", "motor", "HSN"), ("RIPR", "interneuron", "pharynx linker")]:
        assert (by_name.loc[neuron, "class"], by_name.loc[neuron, "group"]) == (cls, group), neuron
    assert "CANL" not in by_name.index and "M1" not in by_name.index  # not in the dataset / pharyngeal
    assert neurons.nmj_synapses.sum() == 1410
    assert by_name.loc["AVAL", "nmj_synapses"] == 0 < by_name.loc["VA8", "nmj_synapses"]


def test_connectome_matches_the_published_figures(worm):
    assert worm.n_nodes == 280 and worm.n_edges == 2194 and worm.n_self_loops == 0
    src, dst, w = worm.edges()
    connected = np.union1d(src, dst)
    assert len(connected) == 279
    assert [worm.nodes[i] for i in np.setdiff1d(np.arange(280), connected)] == ["VC6"]
    assert w.sum() == 6394 and np.all(w == np.round(w)) and w.min() >= 1


def test_known_synapses(worm):
    assert worm.weight("ASHL", "AVAL") == 2  # polyadic Sp row
    assert worm.weight("AVAL", "VA8") == 9  # VA08 in the spreadsheet
    assert worm.weight("AVAL", "AVDL") == 1  # the R / Rp rows of this pair are not added
    assert worm.weight("VA8", "AVAL") == 0


def test_roles_follow_the_classes(worm, neurons):
    naive = {row.neuron: atlas.CLASS_ROLES[row._2] for row in neurons.itertuples()}
    assert dict(zip(worm.nodes, worm.roles)) == naive
    assert worm.role_of("ASHL") == "sensory" and worm.role_of("AVAL") == "other" and worm.role_of("VA8") == "motor"
    memory = atlas.load_elegans({"interneuron": "memory"})
    assert memory.roles.count("memory") == 81 and memory.roles.count("sensory") == 83
    assert memory.adjacency.nnz == worm.adjacency.nnz


@pytest.mark.parametrize("class_roles, match", [({"interneurons": "memory"}, "did you mean 'interneuron'"),
                                                 ({"motor": "output"}, "class_roles=")])
def test_load_elegans_rejects_unknown_names(class_roles, match):
    with pytest.raises(UnknownNameError, match=match):
        atlas.load_elegans(class_roles)


def test_select_on_the_worm(worm):
    lc = topokit.link_communities(worm, settings="wang2024")
    with pytest.raises(ConstraintError, match="min_memory"):  # no memory role: the rule says how to drop it
        topokit.select(worm, link_communities=lc)
    selection = topokit.select(worm, link_communities=lc, rules={"min_memory": 0})
    best = selection.best
    assert best.n_sensory >= 1 and best.n_motor >= 1 and 30 <= best.n_nodes <= 60
    layers = dict(zip(best.layered.nodes, best.layered.layers))
    assert all(layers[n] == {"sensory": "input", "motor": "motor", "other": "hidden"}[worm.role_of(n)] for n in layers)


def test_feed_forward_loops_are_enriched(worm):
    """Milo et al. 2002 (Science 298:824): the feed-forward loop (030T) is a motif of the worm's
    neuronal network against degree-preserving nulls. Its P is about 0.01-0.03 (z about 2.2), so 20
    nulls (where P = 0 held only for some seeds) are too few to ask for P = 0: 200 nulls, P < 0.05."""
    profile = topokit.motif_profile(worm, nulls=200, null_model="degree", seed=0)
    ffl = profile.to_frame().set_index("triad").loc["030T"]
    assert ffl.p < 0.05 and ffl.z > 2


# -- roles_from_table ----------------------------------------------------------------------------
TABLE = pd.DataFrame({"cell": ["a", "b", "c", "d"], "type": ["sensory", "inter", "motor", "inter"]})
MAPPING = {"sensory": "sensory", "inter": "memory", "motor": "motor"}


def test_roles_from_table_hand_case():
    roles = topokit.roles_from_table(TABLE, MAPPING, node="cell", column="type")
    assert roles == {"a": "sensory", "b": "memory", "c": "motor", "d": "memory"}
    as_dict = topokit.roles_from_table({"cell": list(TABLE.cell), "type": list(TABLE.type)}, MAPPING,
                                       node="cell", column="type")
    assert as_dict == roles
    partial = topokit.roles_from_table(TABLE, {"motor": "motor"}, node="cell", column="type", default="other")
    assert partial == {"a": "other", "b": "other", "c": "motor", "d": "other"}
    graph = topokit.from_numpy(np.ones((4, 4)) - np.eye(4), nodes=["d", "c", "b", "a"]).with_roles(roles)
    assert graph.roles == ("memory", "motor", "memory", "sensory")


@pytest.mark.parametrize("kwargs, error, match", [
    ({"node": "cells"}, ConstraintError, r"no column 'cells' \(the node= argument\); did you mean node='cell'\?"),
    ({"column": "class"}, ConstraintError, r"no column 'class' \(the column= argument\); its columns are \['cell', 'type'\]"),
    ({"mapping": {**MAPPING, "inter": "hidden"}}, UnknownNameError, "role.*'hidden'"),
    ({"mapping": {**MAPPING, "interneuron": "other"}}, UnknownNameError, "'interneuron'.*did you mean 'inter'"),
    ({"mapping": {"sensory": "sensory"}}, ConstraintError, r"\['inter', 'motor'\].*default='other'"),
    ({"default": "unknown"}, UnknownNameError, "role.*'unknown'"),
])
def test_roles_from_table_bad_input(kwargs, error, match):
    arguments = {"mapping": MAPPING, "node": "cell", "column": "type", **kwargs}
    with pytest.raises(error, match=match):
        topokit.roles_from_table(TABLE, arguments.pop("mapping"), **arguments)


def test_roles_from_table_rejects_repeated_nodes_and_blank_classes():
    with pytest.raises(LabelMismatchError, match=r"repeated: \['a'\]"):
        topokit.roles_from_table({"node": ["a", "a"], "class": ["x", "x"]}, {"x": "other"})
    for blank in (None, float("nan"), " "):
        with pytest.raises(ConstraintError, match=r"1 node\(s\) have no class.*\['b'\]"):
            topokit.roles_from_table({"node": ["a", "b"], "class": ["x", blank]}, {"x": "other"})


@pytest.mark.parametrize("module", [atlas.elegans, topokit.roles], ids=lambda m: m.__name__)
def test_docstring_examples_run(module):
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0

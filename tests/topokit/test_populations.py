"""topokit.motor_populations: every motor region becomes k neurons; region-level wiring, signs and
total weights are unchanged (checked by folding the populations back, on random layered graphs)."""

from collections import defaultdict

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from topokit.errors import ConstraintError
from topokit.layered import LayeredGraph
from topokit.populations import motor_populations


@st.composite
def layered_graphs(draw):
    n = draw(st.integers(3, 9))
    layers = ["input", "motor"] + draw(st.lists(st.sampled_from(["input", "hidden", "motor"]), min_size=n - 2,
                                                max_size=n - 2))
    pairs = draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), min_size=1, max_size=25,
                          unique=True))
    weights = draw(st.lists(st.floats(0.01, 10), min_size=len(pairs), max_size=len(pairs)))
    signs = draw(st.lists(st.sampled_from([1, -1]), min_size=len(pairs), max_size=len(pairs)))
    return LayeredGraph(tuple(f"r{i}" for i in range(n)), tuple(layers), [s for s, _ in pairs],
                        [t for _, t in pairs], weights, signs, name="g")


def _regions(graph: LayeredGraph) -> dict:
    """``{(source region, target region): (total weight, signs, number of synapses)}`` with ``m#i`` -> ``m``."""
    out = defaultdict(lambda: [0.0, set(), 0])
    for s, t, w, g in zip(graph.sources, graph.targets, graph.weights, graph.signs, strict=True):
        key = (graph.nodes[s].split("#")[0], graph.nodes[t].split("#")[0])
        out[key][0] += w
        out[key][1].add(int(g))
        out[key][2] += 1
    return out


@settings(max_examples=60, deadline=None)
@given(layered_graphs(), st.integers(1, 5))
def test_populations_fold_back_to_the_same_regions(graph, k):
    big = motor_populations(graph, k)
    n_motor = sum(layer == "motor" for layer in graph.layers)
    assert big.n_nodes == graph.n_nodes + (k - 1) * n_motor
    assert sum(layer == "motor" for layer in big.layers) == k * n_motor
    before, after = _regions(graph), _regions(big)
    assert set(before) == set(after)
    is_motor = {node: layer == "motor" for node, layer in zip(graph.nodes, graph.layers, strict=True)}
    for (s, t), (w, signs, count) in before.items():
        assert after[s, t][0] == pytest.approx(w) and after[s, t][1] == signs
        assert after[s, t][2] == count * k ** (is_motor[s] + is_motor[t])     # one synapse per neuron pair
    # a population's neurons are interchangeable: each gets the same in-weight from each region
    for i, layer in enumerate(big.layers):
        if layer == "motor" and k > 1:
            j = big.nodes.index(big.nodes[i].split("#")[0] + "#1")
            assert np.isclose(big.weights[big.targets == i].sum(), big.weights[big.targets == j].sum())


def test_k_one_is_the_paper_model_and_bad_k_is_refused():
    from topokit.examples import small_layered

    g = small_layered()
    assert motor_populations(g, 1) is g
    for k in (0, -2, 1.5, True, "4"):
        with pytest.raises(ConstraintError, match="k"):
            motor_populations(g, k)


def test_net46_with_four_neurons_per_motor_region_trains_a_wider_readout():
    from atlas.presets import net46
    from snn.policies import SNNPolicy

    base, big = (SNNPolicy.from_graph(g, 17, 6) for g in (net46(), motor_populations(net46(), 4)))
    assert len(big.network.motor_neurons) == 4 * len(base.network.motor_neurons) == 8
    # the readout (6 actions x motor neurons) is the only block that grows beyond the new synapses
    assert big.n_params - base.n_params == (big.network.n_synapses - base.network.n_synapses) + 6 * 6

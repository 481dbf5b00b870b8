"""topokit.from_ncps (issue 33, part 4): ncps wirings (AutoNCP, NCP, FullyConnected) become LayeredGraphs
whose layers and signed edges are checked against the wiring's own matrices; wirings that are not built
or have no motor neurons are refused with our error."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from topokit import LayeredGraph, from_ncps
from topokit.errors import ConstraintError, InvalidGraphError

wirings = pytest.importorskip("ncps.wirings", reason="needs ncps (the export extra: pip install 'brain-topokit[export]')")


def _check_against_matrices(graph: LayeredGraph, wiring):
    n_in, units = wiring.input_dim, wiring.units
    assert graph.n_nodes == n_in + units
    assert graph.layers[:n_in] == ("input",) * n_in
    expected = {"motor": "motor", "command": "hidden", "inter": "hidden"}
    assert graph.layers[n_in:] == tuple(expected[wiring.get_type_of_neuron(i)] for i in range(units))
    sensory = np.zeros((n_in, units), int)
    adjacency = np.zeros((units, units), int)
    for s, t, sign in zip(graph.sources, graph.targets, graph.signs):
        if s < n_in:
            assert t >= n_in                                   # a sensory input feeds units only
            sensory[s, t - n_in] = sign
        else:
            adjacency[s - n_in, t - n_in] = sign
    assert np.array_equal(sensory, wiring.sensory_adjacency_matrix)
    assert np.array_equal(adjacency, wiring.adjacency_matrix)
    assert np.all(graph.weights == 1.0)
    assert graph.n_edges == int(np.abs(wiring.adjacency_matrix).sum() + np.abs(wiring.sensory_adjacency_matrix).sum())


def test_auto_ncp_maps_layer_sizes_and_signs():
    wiring = wirings.AutoNCP(19, 2, seed=1)
    wiring.build(17)
    graph = from_ncps(wiring)
    _check_against_matrices(graph, wiring)
    # AutoNCP(19, 2): 17 inter + command neurons (int(0.4 * 17) = 6 command, 11 inter), 2 motor
    assert [len(graph.layer_indices(layer)) for layer in ("input", "hidden", "motor")] == [17, 17, 2]
    assert graph.name == "AutoNCP"
    assert {graph.nodes[i] for i in graph.layer_indices("motor")} == {"neuron_0", "neuron_1"}
    assert graph.n_excitatory > 0 and graph.n_inhibitory > 0


def test_ncp_maps_inter_and_command_to_hidden():
    wiring = wirings.NCP(inter_neurons=6, command_neurons=4, motor_neurons=3, sensory_fanout=3, inter_fanout=2,
                         recurrent_command_synapses=3, motor_fanin=2, seed=5)
    wiring.build(5)
    graph = from_ncps(wiring, name="ncp-5")
    _check_against_matrices(graph, wiring)
    assert [len(graph.layer_indices(layer)) for layer in ("input", "hidden", "motor")] == [5, 10, 3]
    assert graph.name == "ncp-5"


def test_a_fully_connected_wiring_keeps_its_self_loops():
    wiring = wirings.FullyConnected(4, output_dim=1)
    wiring.build(2)
    graph = from_ncps(wiring)
    _check_against_matrices(graph, wiring)
    assert graph.n_edges == 4 * 4 + 2 * 4


def test_the_graph_wires_a_spiking_policy():
    snn = pytest.importorskip("snn")
    wiring = wirings.AutoNCP(12, 1, seed=3)
    wiring.build(2)
    policy = snn.SNNPolicy.from_graph(from_ncps(wiring), 2, 1, calibrate=False)
    assert policy.controller(policy.init_params(0)[None]).act(np.zeros((1, 2))).shape == (1, 1)


def test_refusals():
    with pytest.raises(ConstraintError, match="not built.*build"):
        from_ncps(wirings.AutoNCP(19, 2))
    no_motor = wirings.Wiring(3)
    no_motor.build(2)
    with pytest.raises(ConstraintError, match="no motor neurons"):
        from_ncps(no_motor)
    with pytest.raises(ConstraintError, match="not an ncps wiring"):
        from_ncps(object())
    bad = SimpleNamespace(units=2, input_dim=1, output_dim=1, adjacency_matrix=np.array([[0, 2], [0, 0]]),
                          sensory_adjacency_matrix=np.array([[1, 0]]))
    with pytest.raises(InvalidGraphError, match="polarities"):
        from_ncps(bad)
    bad.adjacency_matrix = np.zeros((3, 3))
    with pytest.raises(InvalidGraphError, match="shape"):
        from_ncps(bad)

"""snn neurons and network: hand-computed 1- and 2-neuron cases, a naive reference implementation,
batched == single copies, reversal-potential bounds (hypothesis)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from topokit.errors import ConstraintError, UnknownNameError
from topokit.layered import LayeredGraph

from snn.network import Network
from snn.neurons import NeuronConstants, fire_and_reset, semi_implicit_step, synaptic_activation
from snn.policies import SNNPolicy

LI = {"input": "li", "hidden": "li", "motor": "li"}


def two_neurons(sign=1, weight=2.0):
    """input neuron 0 -> motor neuron 1, one synapse."""
    return LayeredGraph(("a", "b"), ("input", "motor"), [0], [1], [weight], [sign])


def test_leak_decay_matches_semi_implicit_closed_form():
    # no synapse into neuron 0: V <- (cm/dt V) / (cm/dt + gleak) per unfold, cm/dt = 0.5 * 6 = 3
    net = Network.from_layered(two_neurons(), models=LI, weight_norm="none")
    v, spikes, v_mean, _ = net.simulate(np.array([[1.0], [0.0]]), np.zeros((2, 1)))
    assert v[0, 0] == pytest.approx(0.75 ** 6, rel=1e-6)
    assert v_mean[0, 0] == pytest.approx(sum(0.75 ** k for k in range(1, 7)) / 6, rel=1e-6)
    assert spikes.sum() == 0


def test_two_neuron_synapse_hand_computed():
    c = NeuronConstants()
    net = Network.from_layered(two_neurons(sign=1, weight=2.0), models=LI, unfolds=1, weight_norm="none")
    v0, v1 = 0.8, -0.2
    v = net.simulate(np.array([[v0], [v1]]), np.zeros((2, 1))).v
    g = 1.0 / (1.0 + math.exp(-c.sigma * (v0 - c.mu)))
    cm_dt = c.cm / 1.0
    expected1 = (cm_dt * v1 + c.gleak * c.vleak + 2.0 * g * c.e_excitatory) / (cm_dt + c.gleak + 2.0 * g)
    expected0 = (cm_dt * v0 + c.gleak * c.vleak) / (cm_dt + c.gleak)
    assert v[1, 0] == pytest.approx(expected1, rel=1e-6)
    assert v[0, 0] == pytest.approx(expected0, rel=1e-6)


def test_inhibitory_synapse_pulls_towards_negative_reversal():
    net = Network.from_layered(two_neurons(sign=-1, weight=50.0), models=LI, weight_norm="none")
    state = np.array([[1.0], [0.0]])
    for _ in range(20):
        state = net.simulate(state, np.array([[5.0], [0.0]])).v  # keep the source depolarised
    assert -1.0 <= state[1, 0] < -0.5  # close to E_inh = -1, never beyond it


def test_sigmoid_gate_is_the_logistic_function():
    x = np.linspace(-3, 3, 13)
    assert np.allclose(synaptic_activation(x, 5.0, 0.3), 1 / (1 + np.exp(-5.0 * (x - 0.3))))


def test_lif_spikes_and_resets_hand_computed():
    # one unfold, cm/dt = 0.5, gleak = 1: V' = (0.5 V + I) / 1.5
    net = Network.from_layered(two_neurons(), unfolds=1, weight_norm="none")  # input and motor are LIF
    v, spikes, _, _ = net.simulate(np.zeros((2, 1)), np.array([[3.0], [0.0]]))   # V' = 2 >= 0.5: spike
    assert spikes[0, 0] == 1 and v[0, 0] == 0.0
    v = np.zeros((2, 1))
    expected = 0.0
    for _ in range(30):  # I = 0.3: V -> 0.3 < threshold 0.5, never spikes
        v, spikes, _, _ = net.simulate(v, np.array([[0.3], [0.0]]))
        expected = (0.5 * expected + 0.3) / 1.5
        assert spikes[0, 0] == 0
    assert v[0, 0] == pytest.approx(expected, rel=1e-5) and expected == pytest.approx(0.3, abs=1e-4)


def test_lif_spike_count_over_unfolds():
    # I = 1.5, 6 unfolds, cm/dt = 3: V' = (3 V + 1.5) / 4 -> 0.375, 0.656 (spike, reset), 0.375, 0.656, ...
    net = Network.from_layered(two_neurons(), weight_norm="none")
    v, spikes, _, _ = net.simulate(np.zeros((2, 1)), np.array([[1.5], [0.0]]))
    assert spikes[0, 0] == 3 and v[0, 0] == 0.0


def naive_step(net: Network, v, current, w, fired):
    """Reference: per-neuron, per-synapse loops in float64, straight from Eq. 5-6 (snn.neurons)."""
    v = np.array(v, np.float64)
    g_graph = net.graph
    spikes, v_sum, fired = np.zeros_like(v), np.zeros_like(v), np.asarray(fired, bool)
    for _ in range(net.unfolds):
        num = np.zeros_like(v)
        den = np.zeros_like(v)
        for k in range(g_graph.n_edges):
            i, j = g_graph.sources[k], g_graph.targets[k]
            if net.models[i] == "lif":   # a spiking source conducts in the unfold after its spike
                g = float(fired[i])
            else:
                g = synaptic_activation(v[i], float(net.sigma[k]), float(net.mu[k]))
            num[j] += w[k] * g * net.reversal[k]
            den[j] += w[k] * g
        v = semi_implicit_step(v, net.cm * net.unfolds, net.gleak, net.vleak, den, num, current)
        v, fired = fire_and_reset(v, net.threshold, net.reset)
        spikes += fired
        v_sum += v
    return v, spikes, v_sum / net.unfolds, fired


def random_graph(n=7, m=18, seed=0):
    rng = np.random.default_rng(seed)
    layers = ("input", "input", "hidden", "hidden", "hidden", "motor", "motor")[:n]
    pairs = [(i, j) for i in range(n) for j in range(n) if i != j]
    pick = rng.choice(len(pairs), m, replace=False)
    src, dst = zip(*[pairs[p] for p in pick])
    return LayeredGraph(tuple("abcdefg"[:n]), layers, src, dst, rng.uniform(0.1, 2.0, m),
                        rng.choice([-1, 1], m, p=[0.3, 0.7]))


def test_batched_network_equals_naive_reference_per_copy():
    graph = random_graph()
    net = Network.from_layered(graph)
    rng = np.random.default_rng(1)
    batch = 5
    w = net.weights[:, None] * rng.uniform(0.5, 2.0, (graph.n_edges, batch))
    v = rng.uniform(-0.5, 0.5, (graph.n_nodes, batch)).astype(np.float32)
    current = np.zeros((graph.n_nodes, batch))
    current[:2] = rng.normal(0.8, 1.5, (2, batch))
    ref_v, fired = v.astype(np.float64), np.zeros(v.shape, bool)
    ref_fired = fired.copy()
    for _ in range(5):
        v, spikes, v_mean, fired = net.simulate(v, current, w, fired=fired)
        cols = [naive_step(net, ref_v[:, b], current[:, b], w[:, b], ref_fired[:, b]) for b in range(batch)]
        ref_v = np.stack([c[0] for c in cols], axis=1)
        ref_fired = np.stack([c[3] for c in cols], axis=1)
        assert np.allclose(v, ref_v, atol=2e-5)
        assert np.array_equal(spikes, np.stack([c[1] for c in cols], axis=1))
        assert np.allclose(v_mean, np.stack([c[2] for c in cols], axis=1), atol=2e-5)
        assert np.array_equal(fired, ref_fired)
    assert spikes.sum() > 0  # the spiking path was exercised


def test_batched_policy_equals_single_copies():
    graph = random_graph(seed=3)
    policy = SNNPolicy.from_graph(graph, 3, 2, train=("leak", "sigma", "mu"))
    rng = np.random.default_rng(0)
    params = policy.init_params(0) + 0.1 * rng.standard_normal((6, policy.n_params))
    obs = rng.standard_normal((10, 6, 3))
    batched = policy.controller(params)
    singles = [policy.controller(params[b]) for b in range(6)]
    for t in range(10):
        a = batched.act(obs[t])
        for b, ctrl in enumerate(singles):
            assert np.allclose(a[b], ctrl.act(obs[t, b:b + 1])[0], rtol=1e-6, atol=1e-7)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), scale=st.floats(0.1, 30.0))
def test_hidden_potentials_stay_within_reversal_bounds(seed, scale):
    """No external current reaches hidden neurons: each stays between min and max of its start,
    vleak and E_inh/E_exc (unconditional stability of the semi-implicit step)."""
    graph = random_graph(seed=seed % 50)
    net = Network.from_layered(graph, models=LI)
    rng = np.random.default_rng(seed)
    v = rng.uniform(-1, 1, (graph.n_nodes, 4)).astype(np.float32)
    current = np.zeros((graph.n_nodes, 4))
    current[:2] = rng.normal(0, scale, (2, 4))
    hidden = graph.layer_indices("hidden")
    for _ in range(5):
        v = net.simulate(v, current, net.weights[:, None] * scale).v
        assert np.all(v[hidden] >= -1.0 - 1e-6) and np.all(v[hidden] <= 1.0 + 1e-6)


def test_bad_graphs_and_options():
    no_motor = LayeredGraph(("a", "b"), ("input", "hidden"), [0], [1], [1.0], [1])
    with pytest.raises(ConstraintError, match="^the graph has no motor nodes"):  # unnamed: no '' in the message
        Network.from_layered(no_motor)
    with pytest.raises(ConstraintError, match="^the graph 'mine' has no motor nodes"):
        Network.from_layered(LayeredGraph(("a", "b"), ("input", "hidden"), [0], [1], [1.0], [1], name="mine"))
    no_input = LayeredGraph(("a", "b"), ("hidden", "motor"), [0], [1], [1.0], [1])
    with pytest.raises(ConstraintError, match="no input nodes"):
        SNNPolicy.from_graph(no_input, 2, 1)
    with pytest.raises(UnknownNameError, match="neuron model"):
        Network.from_layered(two_neurons(), models={"hidden": "izhikevich"})
    with pytest.raises(UnknownNameError, match="trainable"):
        SNNPolicy.from_graph(two_neurons(), 2, 1, train=("capacitance",))


def test_weights_live_only_on_graph_edges():
    graph = random_graph(seed=5)
    policy = SNNPolicy.from_graph(graph, 3, 2)
    theta = policy.init_params(0) + np.random.default_rng(0).standard_normal(policy.n_params)
    dense = policy.network.dense_weights(policy.synapse_weights(theta))
    edges = np.zeros_like(dense, bool)
    edges[graph.sources, graph.targets] = True
    assert np.all(dense[edges] > 0) and np.all(dense[~edges] == 0)


def test_per_neuron_gates_equal_per_synapse_gates():
    """The shared-gate fast path (sigma, mu per source neuron) gives the bits of the per-synapse path."""
    graph = random_graph(seed=11)
    net = Network.from_layered(graph)
    assert net._neuron_gate is not None
    rng = np.random.default_rng(2)
    v = rng.uniform(-0.5, 0.8, (graph.n_nodes, 3)).astype(np.float32)
    current = rng.normal(0.8, 1.0, (graph.n_nodes, 3))
    fast = net.simulate(v, current)
    slow = net.simulate(v, current, sigma=np.repeat(net.sigma[:, None], 3, 1), mu=np.repeat(net.mu[:, None], 3, 1))
    assert np.array_equal(fast.v, slow.v) and np.array_equal(fast.spikes, slow.spikes)


def test_kernel_tanh_is_accurate_and_odd():
    from snn.kernel import tanh

    x = np.linspace(-20, 20, 400_001).astype(np.float32)
    approx = np.array([tanh(np.float32(t)) for t in x[::97]], np.float32)
    exact = np.tanh(x[::97].astype(np.float64))
    assert np.max(np.abs(approx - exact)) < 4e-7
    assert np.array_equal(approx, -np.array([tanh(np.float32(-t)) for t in x[::97]], np.float32))
    assert tanh(np.float32(0.0)) == 0.0 and abs(tanh(np.float32(30.0))) <= 1.0


@pytest.mark.parametrize("batch", [11, 20])   # both sides of snn.kernel._SHORT_BLOCKS
@pytest.mark.parametrize("per_synapse", [False, True])
def test_a_copy_gives_the_same_bits_in_any_batch(per_synapse, batch):
    """Each copy's arithmetic is independent of the batch it runs in (vectorised or not)."""
    graph = random_graph(seed=7)
    net = Network.from_layered(graph)
    rng = np.random.default_rng(3)
    w = (net.weights[:, None] * rng.uniform(0.5, 2.0, (graph.n_edges, batch))).astype(np.float32)
    v = rng.uniform(-0.5, 0.8, (graph.n_nodes, batch)).astype(np.float32)
    current = rng.normal(0.8, 1.0, (graph.n_nodes, batch)).astype(np.float32)
    sigma = np.repeat(net.sigma[:, None], batch, 1) * rng.uniform(0.5, 2, (graph.n_edges, batch)).astype(np.float32)
    kw = lambda cols: {"sigma": sigma[:, cols]} if per_synapse else {}
    together = net.simulate(v, current, w, **kw(slice(None)))
    for b in range(batch):
        alone = net.simulate(v[:, b:b + 1], current[:, b:b + 1], w[:, b:b + 1], **kw(slice(b, b + 1)))
        assert np.array_equal(alone.v[:, 0], together.v[:, b]) and np.array_equal(alone.v_mean[:, 0], together.v_mean[:, b])


def test_kernel_slots_keep_each_neurons_edge_order():
    """The kernel's jagged diagonals: slot k holds the k-th in-edge (in edge order) of every neuron with
    more than k, the neurons by in-degree, descending: each neuron's sum keeps its order."""
    from snn.network import _slots

    graph = random_graph(m=30, seed=5)
    rows, edges, ptr = _slots(graph.targets, graph.n_nodes)
    degree = np.bincount(graph.targets, minlength=graph.n_nodes)
    assert np.all(np.diff(degree[rows]) <= 0) and sorted(edges) == list(range(graph.n_edges))
    for k in range(len(ptr) - 1):
        slot = edges[ptr[k]:ptr[k + 1]]
        assert list(graph.targets[slot]) == list(rows[:len(slot)])
        assert all(np.flatnonzero(graph.targets == t)[k] == e for t, e in zip(graph.targets[slot], slot))

"""snn.recurrent_policy: whole-sequence LSTM passes against sb3-contrib's step-by-step loop."""

from __future__ import annotations

import numpy as np
import pytest

th = pytest.importorskip("torch")
pytest.importorskip("sb3_contrib")

from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy  # noqa: E402

from snn.recurrent_policy import SequenceLstmPolicy  # noqa: E402

N_SEQ, LENGTH, IN, HIDDEN = 5, 40, 17, 32


def _inputs(starts_at, seed=0):
    """Features (sequence-major rows), initial states and episode starts with ones at ``starts_at``
    ((sequence, step) pairs)."""
    gen = th.Generator().manual_seed(seed)
    lstm = th.nn.LSTM(IN, HIDDEN)
    features = th.randn(N_SEQ * LENGTH, IN, generator=gen, requires_grad=True)
    states = (th.randn(1, N_SEQ, HIDDEN, generator=gen), th.randn(1, N_SEQ, HIDDEN, generator=gen))
    starts = th.zeros(N_SEQ, LENGTH)
    for seq, step in starts_at:
        starts[seq, step] = 1.0
    return features, states, starts.flatten(), lstm


def _both(features, states, starts, lstm):
    ours = SequenceLstmPolicy._process_sequence(features, states, starts, lstm)
    library = RecurrentActorCriticPolicy._process_sequence(features, states, starts, lstm)
    return ours, library


def test_episode_starts_at_sequence_starts_give_the_librarys_outputs_and_gradients():
    features, states, starts, lstm = _inputs([(0, 0), (2, 0), (3, 0)])  # as RecurrentPPO's buffer pads them
    (out, (h, c)), (out_lib, (h_lib, c_lib)) = _both(features, states, starts, lstm)
    np.testing.assert_allclose(out.detach(), out_lib.detach(), rtol=0, atol=1e-6)
    np.testing.assert_allclose(h.detach(), h_lib.detach(), rtol=0, atol=1e-6)
    np.testing.assert_allclose(c.detach(), c_lib.detach(), rtol=0, atol=1e-6)
    # a reset sequence does not see its initial state: its outputs equal a run from zeros
    zero = (th.zeros(1, 1, HIDDEN), th.zeros(1, 1, HIDDEN))
    first = lstm(features.reshape(N_SEQ, LENGTH, IN)[2:3].swapaxes(0, 1), zero)[0][:, 0]
    np.testing.assert_allclose(out.reshape(N_SEQ, LENGTH, HIDDEN)[2].detach(), first.detach(), rtol=0, atol=1e-6)
    params = [features, *lstm.parameters()]
    grads = th.autograd.grad(out.pow(2).sum(), params)
    grads_lib = th.autograd.grad(out_lib.pow(2).sum(), params)
    for g, g_lib in zip(grads, grads_lib):  # the same sums in another order
        np.testing.assert_allclose(g, g_lib, rtol=1e-5, atol=1e-5)


def test_a_start_inside_a_sequence_takes_the_librarys_loop():
    features, states, starts, lstm = _inputs([(1, 0), (1, 17), (4, 39)])
    (out, (h, _)), (out_lib, (h_lib, _)) = _both(features, states, starts, lstm)
    assert th.equal(out, out_lib) and th.equal(h, h_lib)


def test_collection_steps_one_time_step_per_environment():
    gen = th.Generator().manual_seed(1)
    lstm = th.nn.LSTM(IN, HIDDEN)
    features, starts = th.randn(4, IN, generator=gen), th.tensor([1.0, 0.0, 0.0, 1.0])
    states = (th.randn(1, 4, HIDDEN, generator=gen), th.randn(1, 4, HIDDEN, generator=gen))
    (out, _), (out_lib, _) = _both(features, states, starts, lstm)
    np.testing.assert_allclose(out.detach(), out_lib.detach(), rtol=0, atol=1e-6)


def test_recurrent_ppo_runs_are_built_with_it():
    from snn.sb3 import sb3_config
    from snn.tasks import Protocol, get_task

    config = sb3_config("recurrent-ppo", get_task("MountainCarContinuous-v0"), 0, Protocol())
    assert config["policy"]["policy_class"] == "snn.recurrent_policy.SequenceLstmPolicy"
    assert "policy_class" not in sb3_config("ppo", get_task("MountainCarContinuous-v0"), 0, Protocol())["policy"]

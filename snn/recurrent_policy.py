"""sb3-contrib's LSTM actor-critic with the gradient pass run as whole sequences (the ``LSTM-PPO`` rows).

RecurrentPPO splits a rollout into sequences that start at episode starts and pads them to one
length, so in a training minibatch an episode can only start at a sequence's first step. sb3-contrib's
``RecurrentActorCriticPolicy._process_sequence`` then steps the LSTM one time step at a time in Python
whenever any sequence of the minibatch starts an episode (with 1000-step episodes: most minibatches
of HalfCheetah and HumanoidStandup). :class:`SequenceLstmPolicy` applies those resets to the initial
states, ``(h0, c0) <- (1 - start_0) (h0, c0)``, and runs the whole sequences in one ``nn.LSTM`` call:
the same equations, with the same outputs and input gradients, and weight gradients that differ only
in summation order (relative 1e-7, ``tests/snn/test_recurrent_policy.py``); a start later in a sequence
(never made by the buffer) falls back to the library's loop. Measured: ``python -m bench.sb3``.
"""

from __future__ import annotations

import torch as th
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy


class SequenceLstmPolicy(RecurrentActorCriticPolicy):
    """``MlpLstmPolicy`` whose LSTM passes run whole sequences when episodes start only at their first step."""

    @staticmethod
    def _process_sequence(features: th.Tensor, lstm_states: tuple[th.Tensor, th.Tensor], episode_starts: th.Tensor,
                          lstm: th.nn.LSTM) -> tuple[th.Tensor, tuple[th.Tensor, th.Tensor]]:
        """The LSTM's outputs ``(n_seq * length, hidden)`` and last states of the ``n_seq`` sequences in
        ``features`` (sequence-major rows), resetting a sequence's state where ``episode_starts`` is 1."""
        n_seq = lstm_states[0].shape[1]
        starts = episode_starts.reshape((n_seq, -1)).swapaxes(0, 1)
        if th.any(starts[1:] != 0.0):
            return RecurrentActorCriticPolicy._process_sequence(features, lstm_states, episode_starts, lstm)
        keep = (1.0 - starts[0]).view(1, n_seq, 1)
        return RecurrentActorCriticPolicy._process_sequence(
            features, (keep * lstm_states[0], keep * lstm_states[1]), th.zeros_like(episode_starts), lstm)

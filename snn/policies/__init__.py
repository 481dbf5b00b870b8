"""Policies searched by ARS, behind one small interface.

A :class:`Policy` knows its sizes and the layout of its flat float64 parameter vector
(``n_params``, :meth:`~Policy.init_params`, :meth:`~Policy.unpack`, :meth:`~Policy.pack`), and
builds a batched :class:`Controller` for B parameter vectors at once: ``controller.act(x)`` maps B
normalised observations to B actions in [-1, 1] and keeps any recurrent state per copy;
``controller.keep(rows)`` drops the copies whose episodes ended.

- :class:`SNNPolicy` -- the spiking network of a LayeredGraph (:mod:`snn.network`, :mod:`snn.encoding`).
  Parameters: log weight ratios on the graph's edges (``w = w_graph * exp(theta)``, so weights stay
  positive and no edge is ever added or removed), the input and output projections, the output bias
  and optionally log leak conductances, log gate slopes sigma and gate offsets mu. With
  ``calibrate=True`` (default) two fixed, seeded initialisations are made once, from 256 initial
  policies driven by random observations: every Eq. 5 gate is centred on its presynaptic neuron's
  mean potential (:func:`centre_gates`), and motor activity is decoded as ``(z - mean) / std``
  (:func:`calibrate_readout`). Without them, signals fade within two synapses and ARS sees no
  gradient (measured: motor activity explained by the observation, R^2 ~0.01 on a toy graph).
  :data:`LIF_CURRENT` is the family whose neurons are all LIF with current synapses (NIR-exact).
- :class:`LinearPolicy` -- ARS's own ``u = M x``.
- :class:`MLPPolicy` / :class:`LSTMPolicy` -- tanh MLP / LSTM baselines; :func:`hidden_size_for`
  picks the hidden size that matches a parameter count.
"""


from snn.policies.base import Controller, Layout, Policy
from snn.policies.baselines import BASELINES, LinearPolicy, LSTMPolicy, MLPPolicy, hidden_size_for, make_baseline
from snn.policies.spiking import LIF_CURRENT, READOUTS, SNN_OPTIONAL, SNNController, SNNPolicy, calibrate_readout, centre_gates

__all__ = ["BASELINES", "LIF_CURRENT", "READOUTS", "SNN_OPTIONAL", "Controller", "Layout", "LSTMPolicy", "LinearPolicy", "MLPPolicy",
           "Policy", "SNNController", "SNNPolicy", "calibrate_readout", "centre_gates", "hidden_size_for",
           "make_baseline"]

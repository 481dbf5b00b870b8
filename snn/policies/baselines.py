"""ARS's baselines: the linear policy (Mania et al. 2018) and tanh MLP / LSTM policies sized to a
parameter count (:func:`make_baseline`)."""

from __future__ import annotations

import math

import numpy as np

from topokit.validation import check_choice

from snn.policies.base import F32, Controller, Layout, Policy, check_sizes

BASELINES = ("linear", "mlp", "lstm")


class _BatchFirst(Controller):
    """Controller whose parameter blocks and state have the batch first."""

    state_names: tuple[str, ...] = ()

    def keep(self, rows):
        for name in self.p:
            self.p[name] = self.p[name][rows]
        for name in self.state_names:
            setattr(self, name, getattr(self, name)[rows])


def _matvec(mat, x):
    """Per-copy ``mat[b] @ x[b]`` for ``mat`` (B, r, c) and ``x`` (B, c)."""
    return np.matmul(mat, x[:, :, None])[:, :, 0]


class _LinearController(_BatchFirst):
    def __init__(self, p):
        self.p = p

    def act(self, x):
        return _matvec(self.p["M"], x)


class _MLPController(_BatchFirst):
    def __init__(self, p):
        self.p = p

    def act(self, x):
        p = self.p
        return np.tanh(_matvec(p["W2"], np.tanh(_matvec(p["W1"], x.astype(F32)) + p["b1"])) + p["b2"])


class LinearPolicy(Policy):
    """ARS's linear policy ``u = M x`` (Mania et al. 2018), zero initialised.

    Parameters
    ----------
    obs_dim : int
        Observation size (>= 1).
    act_dim : int
        Action size (>= 1).

    References
    ----------
    .. [1] Mania, H., Guy, A. & Recht, B. (2018). Simple random search provides a competitive
       approach to reinforcement learning. arXiv:1803.07055 (NeurIPS 2018).

    Examples
    --------
    >>> import numpy as np
    >>> from snn import LinearPolicy
    >>> policy = LinearPolicy(2, 1)
    >>> policy.n_params, policy.init_params()
    (2, array([0., 0.]))
    >>> policy.controller([1.0, -2.0]).act(np.array([[3.0, 1.0]]))
    array([[1.]])
    """

    def __init__(self, obs_dim: int, act_dim: int):
        check_sizes(obs_dim, act_dim)
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.layout = Layout((("M", (act_dim, obs_dim)),))

    def init_params(self, seed=None) -> np.ndarray:
        """Return the initial parameters: ``M = 0``, as in ARS.

        Parameters
        ----------
        seed : int or numpy.random.Generator, optional
            Unused (the initialisation is not random).

        Returns
        -------
        numpy.ndarray
            ``(act_dim * obs_dim,)`` zeros.
        """
        return np.zeros(self.n_params)

    def controller(self, params):
        """Build B copies of ``u = M x``, one per parameter vector.

        Parameters
        ----------
        params : array_like
            ``(B, P)`` parameter vectors, or one ``(P,)`` vector (B = 1).

        Returns
        -------
        Controller
            B copies acting in lockstep: ``act(x)`` maps ``(B, obs_dim)`` normalised observations
            to ``(B, act_dim)`` actions ``M x``, unbounded (the rollout clips them to [-1, 1]);
            ``keep(rows)`` keeps only those copies.

        Raises
        ------
        topokit.errors.ConstraintError
            Parameters whose last axis is not :attr:`n_params` long.
        """
        return _LinearController(self.unpack(self._batch(params)))

    def config(self) -> dict:
        """Return the JSON-able description of this policy (it enters a training job's cache hash).

        Returns
        -------
        dict
            ``kind`` (``"linear"``), ``obs_dim`` and ``act_dim``.
        """
        return {"kind": "linear", "obs_dim": self.obs_dim, "act_dim": self.act_dim}


class MLPPolicy(Policy):
    """A one-hidden-layer tanh MLP, ``u = tanh(W2 tanh(W1 x + b1) + b2)``, as an ARS baseline.

    Initialised with ``W1 ~ N(0, 1 / obs_dim)`` and the rest zero (so the first actions are 0).

    Parameters
    ----------
    obs_dim : int
        Observation size (>= 1).
    act_dim : int
        Action size (>= 1).
    hidden : int, default 32
        Hidden units; :func:`make_baseline` can match it to a parameter count.

    Examples
    --------
    >>> import numpy as np
    >>> from snn import MLPPolicy
    >>> policy = MLPPolicy(2, 1, hidden=32)
    >>> policy.n_params   # 32 * (2 + 1) + 1 * (32 + 1)
    129
    >>> policy.controller(policy.init_params(seed=0)).act(np.zeros((1, 2)))
    array([[0.]], dtype=float32)
    """

    def __init__(self, obs_dim: int, act_dim: int, hidden: int = 32):
        check_sizes(obs_dim, act_dim)
        self.obs_dim, self.act_dim, self.hidden = obs_dim, act_dim, int(hidden)
        h = self.hidden
        self.layout = Layout((("W1", (h, obs_dim)), ("b1", (h,)), ("W2", (act_dim, h)), ("b2", (act_dim,))))

    def init_params(self, seed=None) -> np.ndarray:
        """Return the initial parameters: ``W1 ~ N(0, 1 / obs_dim)``, the rest zero.

        Parameters
        ----------
        seed : int or numpy.random.Generator, optional
            Seed of ``W1``.

        Returns
        -------
        numpy.ndarray
            ``(P,)`` float64.
        """
        rng = np.random.default_rng(seed)
        p = {name: np.zeros(shape) for name, shape in self.layout.blocks}
        p["W1"] = rng.standard_normal(p["W1"].shape) / math.sqrt(self.obs_dim)
        return self.layout.pack(p)

    def controller(self, params):
        """Build B copies of the MLP (float32), one per parameter vector.

        Parameters
        ----------
        params : array_like
            ``(B, P)`` parameter vectors, or one ``(P,)`` vector (B = 1).

        Returns
        -------
        Controller
            B copies acting in lockstep: ``act(x)`` maps ``(B, obs_dim)`` normalised observations
            to ``(B, act_dim)`` actions in [-1, 1];
            ``keep(rows)`` keeps only those copies.

        Raises
        ------
        topokit.errors.ConstraintError
            Parameters whose last axis is not :attr:`n_params` long.
        """
        return _MLPController({k: v.astype(F32) for k, v in self.unpack(self._batch(params)).items()})

    def config(self) -> dict:
        """Return the JSON-able description of this policy (it enters a training job's cache hash).

        Returns
        -------
        dict
            ``kind`` (``"mlp"``), ``hidden``, ``obs_dim`` and ``act_dim``.
        """
        return {"kind": "mlp", "hidden": self.hidden, "obs_dim": self.obs_dim, "act_dim": self.act_dim}


class LSTMPolicy(Policy):
    """One LSTM layer and a tanh readout, as an ARS baseline (Hochreiter & Schmidhuber 1997).

    Gates ``i, f, o = sigmoid(.)``, ``g = tanh(.)`` of ``Wx x + Wh h + b``; ``c <- f c + i g``,
    ``h <- o tanh(c)``, ``u = tanh(Wo h + bo)``. The forget-gate bias starts at 1, ``Wx`` and ``Wh``
    at ``N(0, 1 / fan-in)``, the readout at zero. The state ``(h, c)`` is kept per copy.

    Parameters
    ----------
    obs_dim : int
        Observation size (>= 1).
    act_dim : int
        Action size (>= 1).
    hidden : int, default 16
        LSTM units; :func:`make_baseline` can match it to a parameter count.

    References
    ----------
    .. [1] Hochreiter, S. & Schmidhuber, J. (1997). Long short-term memory. Neural Comput. 9(8),
       1735-1780.

    Examples
    --------
    >>> import numpy as np
    >>> from snn import LSTMPolicy
    >>> policy = LSTMPolicy(2, 1, hidden=16)
    >>> policy.n_params   # 4 * 16 * (2 + 16 + 1) + 1 * (16 + 1)
    1233
    >>> controller = policy.controller(np.stack([policy.init_params(seed=0)] * 5))
    >>> controller.act(np.ones((5, 2))).shape
    (5, 1)
    """

    def __init__(self, obs_dim: int, act_dim: int, hidden: int = 16):
        check_sizes(obs_dim, act_dim)
        self.obs_dim, self.act_dim, self.hidden = obs_dim, act_dim, int(hidden)
        h = self.hidden
        self.layout = Layout((("Wx", (4 * h, obs_dim)), ("Wh", (4 * h, h)), ("b", (4 * h,)),
                              ("Wo", (act_dim, h)), ("bo", (act_dim,))))

    def init_params(self, seed=None) -> np.ndarray:
        """Return the initial parameters: ``N(0, 1 / fan-in)`` input and recurrent weights, forget bias 1.

        Parameters
        ----------
        seed : int or numpy.random.Generator, optional
            Seed of ``Wx`` and ``Wh``.

        Returns
        -------
        numpy.ndarray
            ``(P,)`` float64.
        """
        rng = np.random.default_rng(seed)
        h = self.hidden
        p = {name: np.zeros(shape) for name, shape in self.layout.blocks}
        p["Wx"] = rng.standard_normal(p["Wx"].shape) / math.sqrt(self.obs_dim)
        p["Wh"] = rng.standard_normal(p["Wh"].shape) / math.sqrt(h)
        p["b"][h:2 * h] = 1.0
        return self.layout.pack(p)

    def controller(self, params):
        """Build B copies of the LSTM (float32, zero initial state), one per parameter vector.

        Parameters
        ----------
        params : array_like
            ``(B, P)`` parameter vectors, or one ``(P,)`` vector (B = 1).

        Returns
        -------
        Controller
            B copies acting in lockstep: ``act(x)`` maps ``(B, obs_dim)`` normalised observations
            to ``(B, act_dim)`` actions in [-1, 1] (the state ``(h, c)`` is kept per copy);
            ``keep(rows)`` keeps only those copies.

        Raises
        ------
        topokit.errors.ConstraintError
            Parameters whose last axis is not :attr:`n_params` long.
        """
        return _LSTMController(self, self._batch(params))

    def config(self) -> dict:
        """Return the JSON-able description of this policy (it enters a training job's cache hash).

        Returns
        -------
        dict
            ``kind`` (``"lstm"``), ``hidden``, ``obs_dim`` and ``act_dim``.
        """
        return {"kind": "lstm", "hidden": self.hidden, "obs_dim": self.obs_dim, "act_dim": self.act_dim}


class _LSTMController(_BatchFirst):
    state_names = ("h", "c")

    def __init__(self, policy: LSTMPolicy, params):
        self.p = {k: v.astype(F32) for k, v in policy.unpack(params).items()}
        self.h = np.zeros((params.shape[0], policy.hidden), F32)
        self.c = np.zeros_like(self.h)

    def act(self, x):
        p, k = self.p, self.h.shape[1]
        z = _matvec(p["Wx"], x.astype(F32)) + _matvec(p["Wh"], self.h) + p["b"]
        sig = 0.5 * (1.0 + np.tanh(0.5 * z[:, :2 * k]))
        i, f = sig[:, :k], sig[:, k:]
        g, o = np.tanh(z[:, 2 * k:3 * k]), 0.5 * (1.0 + np.tanh(0.5 * z[:, 3 * k:]))
        self.c = f * self.c + i * g
        self.h = o * np.tanh(self.c)
        return np.tanh(_matvec(p["Wo"], self.h) + p["bo"])


def hidden_size_for(kind: str, n_params: int, obs_dim: int, act_dim: int) -> int:
    """Hidden size whose MLP/LSTM parameter count is closest to ``n_params`` (at least 1)."""
    counts = {"mlp": lambda h: h * (obs_dim + 1) + act_dim * (h + 1),
              "lstm": lambda h: 4 * h * (obs_dim + h + 1) + act_dim * (h + 1)}
    check_choice("baseline with a hidden size", kind, counts)
    return min(range(1, 2048), key=lambda h: (abs(counts[kind](h) - n_params), h))


def make_baseline(kind: str, obs_dim: int, act_dim: int, *, n_params: int | None = None, hidden: int | None = None) -> Policy:
    """Make an ARS baseline policy: linear, MLP or LSTM, optionally sized to a parameter count.

    To compare with an SNN at the same size, pass its ``n_params``: the MLP / LSTM gets the hidden
    size whose parameter count is closest (:func:`hidden_size_for`).

    Parameters
    ----------
    kind : {'linear', 'mlp', 'lstm'}
        The family.
    obs_dim : int
        Observation size.
    act_dim : int
        Action size.
    n_params : int, optional
        Parameter count to match (MLP / LSTM only; ignored when ``hidden`` is given).
    hidden : int, optional
        Hidden size (MLP / LSTM). Default: matched to ``n_params``, else 32 (MLP) or 16 (LSTM).

    Returns
    -------
    Policy
        A :class:`LinearPolicy`, :class:`MLPPolicy` or :class:`LSTMPolicy`.

    Raises
    ------
    topokit.errors.UnknownNameError
        An unknown ``kind``.

    References
    ----------
    .. [1] Mania, H., Guy, A. & Recht, B. (2018). Simple random search provides a competitive
       approach to reinforcement learning. arXiv:1803.07055 (NeurIPS 2018).

    Examples
    --------
    >>> from snn import make_baseline
    >>> make_baseline("linear", 17, 6).n_params
    102
    >>> mlp = make_baseline("mlp", 2, 1, n_params=463)   # sized like the NET-31 SNN on MountainCar
    >>> mlp.hidden, mlp.n_params
    (115, 461)
    >>> make_baseline("cnn", 2, 1)
    Traceback (most recent call last):
    ...
    topokit.errors.UnknownNameError: unknown baseline policy 'cnn' ...
    """
    if kind == "linear":
        return LinearPolicy(obs_dim, act_dim)
    check_choice("baseline policy", kind, BASELINES)
    if hidden is None:
        hidden = hidden_size_for(kind, n_params, obs_dim, act_dim) if n_params else {"mlp": 32, "lstm": 16}[kind]
    return (MLPPolicy if kind == "mlp" else LSTMPolicy)(obs_dim, act_dim, hidden)

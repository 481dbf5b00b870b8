"""Augmented Random Search V2-t (Mania, Guy & Recht 2018, Algorithm 2).

Per iteration: N directions delta_k ~ N(0, I); the 2N policies theta +- nu delta_k play one
episode each (antithetic pairs share an environment seed); the b directions with the largest
max(r+, r-) are kept and

    theta <- theta + alpha / (b sigma_R) * sum_k (r+_k - r-_k) delta_k

with sigma_R the std of the 2b returns used. Observation normalisation (the "V2") lives in
:mod:`snn.normalize`; the training loop in :mod:`snn.training`. Directions and episode seeds of
iteration i derive from ``SeedSequence([seed, i])`` alone, so a resumed run replays the same bits.
"""

from __future__ import annotations

import numpy as np

from snn.tasks import ARSConfig


def directions(seed: int, iteration: int, n: int, n_params: int) -> np.ndarray:
    """The N search directions of one iteration, ``(N, P)`` standard normal."""
    return np.random.default_rng(np.random.SeedSequence([seed, 0, iteration])).standard_normal((n, n_params))


def episode_seeds(seed: int, stream: int, index: int, count: int) -> np.ndarray:
    """``count`` environment seeds of one (stream, index), e.g. (1, iteration) for training."""
    return np.random.SeedSequence([seed, stream, index]).generate_state(count).astype(np.int64)


def perturb(theta, deltas, noise: float) -> np.ndarray:
    """``[theta + nu delta_1..N ; theta - nu delta_1..N]``, shape ``(2N, P)``."""
    return np.concatenate([theta + noise * deltas, theta - noise * deltas])


def update(theta, deltas, r_plus, r_minus, config: ARSConfig) -> tuple[np.ndarray, float]:
    """ARS V2-t step; returns ``(new theta, sigma_R)``. With all used returns equal (sigma_R = 0)
    the step is skipped (no information)."""
    r_plus, r_minus = np.asarray(r_plus, np.float64), np.asarray(r_minus, np.float64)
    b = config.top_directions
    top = np.argsort(-np.maximum(r_plus, r_minus), kind="stable")[:b]
    sigma_r = float(np.concatenate([r_plus[top], r_minus[top]]).std())
    if sigma_r == 0.0 or not np.isfinite(sigma_r):
        return theta, sigma_r
    step = (r_plus[top] - r_minus[top]) @ deltas[top]
    return theta + config.step_size / (b * sigma_r) * step, sigma_r


def maximize(objective, theta0, config: ARSConfig, iterations: int, seed: int = 0) -> np.ndarray:
    """ARS on a plain function: ``objective(params (2N, P)) -> returns (2N,)`` (no normalisation)."""
    theta = np.array(theta0, np.float64)
    for it in range(iterations):
        deltas = directions(seed, it, config.n_directions, theta.size)
        returns = np.asarray(objective(perturb(theta, deltas, config.noise)), np.float64)
        theta, _ = update(theta, deltas, returns[:config.n_directions], returns[config.n_directions:], config)
    return theta


class ARS:
    """Augmented Random Search V2-t as the optimiser of the training loop (Mania et al. 2018).

    Each iteration :meth:`propose` gives the 2N perturbed parameter vectors ``theta +- nu delta_k``
    with their episode seeds (an antithetic pair shares its seed), and :meth:`update` takes their
    returns and steps

    .. math:: \\theta \\leftarrow \\theta + \\frac{\\alpha}{b\\,\\sigma_R}
              \\sum_{k \\in \\text{top } b} (r^+_k - r^-_k)\\,\\delta_k

    with sigma_R the std of the 2b returns used (the step is skipped when it is 0). The directions
    and seeds of iteration ``i`` derive from ``SeedSequence([seed, 0, i])`` and
    ``SeedSequence([seed, 1, i])`` alone, so a resumed run replays the same bits. The observation
    normalisation of V2 is done by :func:`snn.train`.

    Parameters
    ----------
    config : ARSConfig
        N, b, step size alpha and noise nu.
    seed : int
        Seed of the directions and episode seeds.

    See Also
    --------
    HillClimb : The seed authors' greedy optimiser, with the same interface.

    References
    ----------
    .. [1] Mania, H., Guy, A. & Recht, B. (2018). Simple random search provides a competitive
       approach to reinforcement learning. arXiv:1803.07055 (NeurIPS 2018), Algorithm 2.

    Examples
    --------
    Maximise ``-|theta|^2`` from ``theta = (1, 1, 1)``:

    >>> import numpy as np
    >>> from snn import ARS, ARSConfig
    >>> opt = ARS(ARSConfig(n_directions=4, top_directions=2, step_size=0.02, noise=0.1), seed=0)
    >>> theta = np.ones(3)
    >>> params, seeds = opt.propose(theta, iteration=0)
    >>> params.shape, bool((seeds[:4] == seeds[4:]).all())
    ((8, 3), True)
    >>> for iteration in range(50):
    ...     params, seeds = opt.propose(theta, iteration)
    ...     theta = opt.update(theta, -(params ** 2).sum(axis=1))
    >>> bool(np.linalg.norm(theta) < 0.01)
    True
    """

    name = "ars"

    def __init__(self, config: ARSConfig, seed: int):
            self.config, self.seed = config, int(seed)

    def propose(self, theta, iteration: int):
        """Draw the 2N perturbed parameter vectors of one iteration and their episode seeds.

        Parameters
        ----------
        theta : numpy.ndarray
            The current parameters, shape ``(P,)``.
        iteration : int
            The iteration number (with ``seed``, it fixes the directions and seeds).

        Returns
        -------
        params : numpy.ndarray
            ``(2N, P)``: ``theta + nu delta_1..N`` then ``theta - nu delta_1..N``.
        seeds : numpy.ndarray
            ``(2N,)`` int64 environment reset seeds; rows ``k`` and ``N + k`` share theirs.
        """
        n = self.config.n_directions
        self._deltas = directions(self.seed, iteration, n, theta.size)
        seeds = np.tile(episode_seeds(self.seed, 1, iteration, n), 2)  # antithetic pairs share a seed
        return perturb(theta, self._deltas, self.config.noise), seeds

    def update(self, theta, returns):
        """Take one ARS V2-t step from the returns of the proposed policies.

        Parameters
        ----------
        theta : numpy.ndarray
            The parameters the last :meth:`propose` perturbed, shape ``(P,)``.
        returns : numpy.ndarray
            ``(2N,)`` episode returns, in the rows' order of :meth:`propose`.

        Returns
        -------
        numpy.ndarray
            The new parameters (``theta`` itself when all used returns are equal).
        """
        n = self.config.n_directions
        theta, _ = update(theta, self._deltas, returns[:n], returns[n:], self.config)
        return theta

    def state(self) -> dict:
        """Return what a checkpoint must store to resume the optimiser.

        Returns
        -------
        dict
            Empty: ARS keeps no state between iterations.
        """
        return {}

    def load_state(self, state: dict) -> None:
        """Restore the optimiser from a checkpoint (nothing to restore for ARS).

        Parameters
        ----------
        state : dict
            What :meth:`state` returned.
        """

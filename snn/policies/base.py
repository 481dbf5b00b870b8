"""The interface ARS searches: a flat parameter :class:`Layout`, a batched :class:`Controller` and
the :class:`Policy` that builds it (the families are in :mod:`snn.policies`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from topokit.errors import ConstraintError

F32 = np.float32


@dataclass(frozen=True)
class Layout:
    """Named blocks of a flat parameter vector."""

    blocks: tuple[tuple[str, tuple[int, ...]], ...]

    @property
    def size(self) -> int:
        return sum(math.prod(shape) for _, shape in self.blocks)

    def unpack(self, flat) -> dict[str, np.ndarray]:
        """Views of ``flat`` (..., P) as ``{name: (..., *shape)}``."""
        flat = np.asarray(flat)
        if flat.shape[-1] != self.size:
            raise ConstraintError(f"parameter vector has {flat.shape[-1]} entries, the policy needs {self.size}")
        out, start = {}, 0
        for name, shape in self.blocks:
            k = math.prod(shape)
            out[name] = flat[..., start:start + k].reshape(flat.shape[:-1] + shape)
            start += k
        return out

    def pack(self, arrays: dict) -> np.ndarray:
        missing = [name for name, _ in self.blocks if name not in arrays]
        if missing:
            raise ConstraintError(f"missing parameter blocks {missing}")
        return np.concatenate([np.asarray(arrays[name], np.float64).reshape(-1) for name, _ in self.blocks])


class Controller:
    """B copies of a policy acting in lockstep."""

    def act(self, x: np.ndarray) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def keep(self, rows: np.ndarray) -> None:  # pragma: no cover - interface
        raise NotImplementedError


class Policy:
    """The interface ARS searches: sizes, a flat parameter layout and a batched controller.

    A policy maps normalised observations ``x = (o - mean) / std`` to actions in [-1, 1] through a
    flat float64 parameter vector of length :attr:`n_params`, whose named blocks
    :meth:`unpack` / :meth:`pack` convert. :meth:`controller` builds B copies that act in lockstep,
    one parameter vector each (the 2N perturbations of an ARS iteration). Subclasses set
    ``obs_dim``, ``act_dim`` and ``layout`` and implement :meth:`init_params`, :meth:`controller`
    and :meth:`config`.

    See Also
    --------
    SNNPolicy, LinearPolicy, MLPPolicy, LSTMPolicy : The policy families.

    Examples
    --------
    >>> import numpy as np
    >>> from snn import LinearPolicy, Policy
    >>> policy = LinearPolicy(obs_dim=2, act_dim=1)
    >>> isinstance(policy, Policy), policy.n_params
    (True, 2)
    >>> policy.unpack(np.array([0.5, -1.0]))["M"]
    array([[ 0.5, -1. ]])
    >>> policy.controller([0.5, -1.0]).act(np.array([[2.0, 1.0]]))
    array([[0.]])
    """

    obs_dim: int
    act_dim: int
    layout: Layout

    @property
    def n_params(self) -> int:
        """Length P of the flat parameter vector."""
        return self.layout.size

    def unpack(self, flat) -> dict[str, np.ndarray]:
        """Split flat parameter vectors into their named blocks.

        Parameters
        ----------
        flat : array_like
            ``(..., P)`` parameter vectors.

        Returns
        -------
        dict of {str: numpy.ndarray}
            ``{block name: (..., *block shape)}``, views of ``flat``.

        Raises
        ------
        topokit.errors.ConstraintError
            A last axis that is not P long.
        """
        return self.layout.unpack(flat)

    def pack(self, **arrays) -> np.ndarray:
        """Join named blocks into one flat parameter vector (the inverse of :meth:`unpack`).

        Parameters
        ----------
        **arrays : array_like
            One array per block of the layout, each of the block's shape.

        Returns
        -------
        numpy.ndarray
            ``(P,)`` float64.

        Raises
        ------
        topokit.errors.ConstraintError
            A block of the layout that is missing.
        """
        return self.layout.pack(arrays)

    def init_params(self, seed=None) -> np.ndarray:  # pragma: no cover - interface
        """Return the initial parameter vector ARS starts from.

        Parameters
        ----------
        seed : int or numpy.random.Generator, optional
            Seed of any random initialisation.

        Returns
        -------
        numpy.ndarray
            ``(P,)`` float64.
        """
        raise NotImplementedError

    def controller(self, params) -> Controller:  # pragma: no cover - interface
        """Build B copies of the policy, one per parameter vector, acting in lockstep.

        Parameters
        ----------
        params : array_like
            ``(B, P)`` parameter vectors, or one ``(P,)`` vector (B = 1).

        Returns
        -------
        Controller
            B copies acting in lockstep: ``act(x)`` maps ``(B, obs_dim)`` normalised observations
            to ``(B, act_dim)`` actions in [-1, 1] (any recurrent state is kept per copy);
            ``keep(rows)`` keeps only those copies.

        Raises
        ------
        topokit.errors.ConstraintError
            Parameters whose last axis is not :attr:`n_params` long.
        """
        raise NotImplementedError

    def config(self) -> dict:  # pragma: no cover - interface
        """Return the JSON-able description of the policy (it enters a training job's cache hash).

        Returns
        -------
        dict
            At least ``kind`` (the policy family), ``obs_dim`` and ``act_dim``.
        """
        raise NotImplementedError

    def _batch(self, params) -> np.ndarray:
        params = np.atleast_2d(np.asarray(params, np.float64))
        if params.ndim != 2 or params.shape[1] != self.n_params:
            raise ConstraintError(f"expected parameters of shape (B, {self.n_params}), got {params.shape}")
        return params


def check_sizes(obs_dim: int, act_dim: int) -> None:
    if obs_dim < 1 or act_dim < 1:
        raise ConstraintError(f"observation and action sizes must be >= 1, got {obs_dim} and {act_dim}")

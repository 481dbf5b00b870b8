"""Argument checks declared once, with one message format (in the spirit of scikit-learn's
``validate_params``): a bad choice raises :class:`~topokit.errors.UnknownNameError` naming the
closest known names, a number out of range :class:`~topokit.errors.ConstraintError` saying
``"<name> must be <condition>, got <value>"``."""

from __future__ import annotations

import math
from collections.abc import Iterable
from numbers import Integral, Real

from topokit.errors import ConstraintError, UnknownNameError


def check_choice(kind: str, value, choices: Iterable):
    """``value`` if it is one of ``choices``, else :class:`UnknownNameError` ("unknown <kind> ...")."""
    choices = list(choices)
    if value not in choices:
        raise UnknownNameError(kind, value, [str(c) for c in choices])
    return value


def check_number(name: str, value, *, low=None, high=None, low_inclusive: bool = True,
                 high_inclusive: bool = True, integer: bool = False):
    """``value`` if it is a finite real (an integer when ``integer``) within the bounds, else
    :class:`ConstraintError` ("<name> must be ..., got <value>"); booleans are not numbers here."""
    kind = "a whole number" if integer else "a number"
    ok = isinstance(value, Integral if integer else Real) and not isinstance(value, bool) and math.isfinite(value)
    bounds = []
    if low is not None:
        bounds.append(f"{'>=' if low_inclusive else '>'} {low}")
        ok = ok and (value >= low if low_inclusive else value > low)
    if high is not None:
        bounds.append(f"{'<=' if high_inclusive else '<'} {high}")
        ok = ok and (value <= high if high_inclusive else value < high)
    if not ok:
        raise ConstraintError(f"{name} must be {kind}{' ' + ' and '.join(bounds) if bounds else ''}, got {value!r}")
    return value


def as_rng(seed, name: str = "seed"):
    """The one way topokit takes randomness: ``seed`` a whole number >= 0 (the same number, the same
    bits) or a ``numpy.random.Generator`` (used as it is, advancing its state). Every function that
    draws at random takes ``seed=0`` by default, so a result never depends on an unseeded stream."""
    import numpy as np

    if isinstance(seed, np.random.Generator):
        return seed
    if not isinstance(seed, Integral) or isinstance(seed, bool) or seed < 0:
        raise ConstraintError(f"{name} must be a whole number >= 0 or a numpy.random.Generator, got {seed!r}")
    return np.random.default_rng(int(seed))

"""Argument checks declared once, before the body runs, with one message format (after scikit-learn's
``validate_params``).

A constraint checks one value: a bad choice raises :class:`~topokit.errors.UnknownNameError` naming
the closest known names, anything else :class:`~topokit.errors.ConstraintError` saying
``"<name> must be <condition>, got <value>"``. :func:`validate_params` binds a function's arguments
and checks each declared parameter before the body; the constraints stay on the function
(``func.parameter_constraints``), so a test can generate a bad value from each of them
(:meth:`Constraint.invalid`). :func:`seeded` is the one seed convention
(:func:`topokit.layered.requires_layered`, beside the class, the one LayeredGraph precondition).

Examples
--------
>>> @validate_params(n=Interval(Integral, 1), how=Options(("fast", "exact"), "method"))
... def f(n, how="fast"):
...     return n
>>> f(3)
3
>>> f(0)
Traceback (most recent call last):
...
topokit.errors.ConstraintError: n must be a whole number >= 1, got 0
>>> sorted(f.parameter_constraints)
['how', 'n']
"""

from __future__ import annotations

import functools
import inspect
import math
from collections.abc import Iterable, Sequence
from numbers import Integral, Real

from topokit.errors import ConstraintError, UnknownNameError

__all__ = ["Boolean", "Constraint", "GraphLike", "InstanceOf", "Interval", "Options", "Seed", "Seeds", "as_rng", "check_choice",
           "check_number", "seeded", "validate_params"]


def check_choice(kind: str, value, choices: Iterable):
    """``value`` if it is one of ``choices``, else :class:`UnknownNameError` ("unknown <kind> ...")."""
    choices = list(choices)
    if isinstance(value, bool) or value not in choices:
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


class Constraint:
    """A condition on one parameter's value.

    :meth:`check` returns the value (possibly normalised) or raises our error naming the parameter;
    :meth:`valid` gives one value that passes, :meth:`invalid` values that must fail (for the
    generated tests); ``none_ok`` also accepts None.
    """

    none_ok: bool = False

    def check(self, name: str, value):
        raise NotImplementedError

    def valid(self):
        raise NotImplementedError

    def invalid(self) -> list:
        raise NotImplementedError

    def __call__(self, name: str, value):
        return value if value is None and self.none_ok else self.check(name, value)


class Interval(Constraint):
    """A finite real (``Real``) or whole number (``Integral``) in ``[low, high]`` (``closed`` says
    which ends belong: ``both``, ``left``, ``right``, ``neither``); booleans and NaN are refused."""

    def __init__(self, kind, low=None, high=None, *, closed: str = "both", none_ok: bool = False):
        self.kind, self.low, self.high, self.closed, self.none_ok = kind, low, high, closed, none_ok

    def check(self, name, value):
        return check_number(name, value, low=self.low, high=self.high, integer=self.kind is Integral,
                            low_inclusive=self.closed in ("both", "left"), high_inclusive=self.closed in ("both", "right"))

    def valid(self):
        if self.low is None:
            value = 0 if self.high is None or self.high >= 0 else self.high
        elif self.closed in ("both", "left"):
            value = self.low
        else:
            value = self.low + 1 if self.high is None or self.high - self.low > 1 else (self.low + self.high) / 2
        return int(value) if self.kind is Integral else float(value)

    def invalid(self):
        bad = ["1", True, math.inf]
        if self.kind is Integral:
            bad.append(self.valid() + 0.5)
        else:
            bad.append(math.nan)
        if self.low is not None:
            bad.append(self.low if self.closed in ("right", "neither") else self.low - 1)
        if self.high is not None:
            bad.append(self.high if self.closed in ("left", "neither") else self.high + 1)
        return bad


class Options(Constraint):
    """One of ``choices`` (compared with ``==``; booleans are never a string option); ``kind`` names
    them in the message ("unknown <kind> 'x'; did you mean ...")."""

    def __init__(self, choices: Iterable, kind: str, *, none_ok: bool = False):
        self.choices, self.kind, self.none_ok = tuple(choices), kind, none_ok

    def check(self, name, value):
        try:
            return check_choice(self.kind, value, self.choices)
        except TypeError:  # an unhashable value compared with the choices
            raise UnknownNameError(self.kind, value, [str(c) for c in self.choices]) from None

    def valid(self):
        return self.choices[0]

    def invalid(self):
        return ["no-such-option", 3.5, True]


class Boolean(Constraint):
    """``True`` or ``False`` (a numpy bool too); the string ``"False"`` or the number 1 is refused."""

    def __init__(self, *, none_ok: bool = False):
        self.none_ok = none_ok

    def check(self, name, value):
        import numpy as np

        if not isinstance(value, (bool, np.bool_)):
            raise ConstraintError(f"{name} must be True or False, got {value!r}")
        return bool(value)

    def valid(self):
        return True

    def invalid(self):
        return ["False", 1, 0.0]


class InstanceOf(Constraint):
    """An instance of ``types`` (a class, or a tuple; a string ``"module:Class"`` is imported on first
    use, so a light module can name a heavy class); ``what`` names it in the message."""

    def __init__(self, types, what: str, *, example=None, error=ConstraintError, none_ok: bool = False):
        self._types, self.what, self.example, self.error, self.none_ok = types, what, example, error, none_ok

    @property
    def types(self) -> tuple:
        import importlib

        types = self._types if isinstance(self._types, tuple) else (self._types,)
        return tuple(getattr(importlib.import_module(t.split(":")[0]), t.split(":")[1]) if isinstance(t, str) else t
                     for t in types)

    def check(self, name, value):
        if not isinstance(value, self.types):
            raise self.error(f"{name} must be {self.what}, got {type(value).__name__}")
        return value

    def valid(self):
        return self.example() if callable(self.example) else self.example

    def invalid(self):
        return [object(), "text"]


class GraphLike(Constraint):
    """Anything :func:`topokit.as_graph` accepts, handed to the body as a :class:`~topokit.Graph`
    (:class:`~topokit.errors.InvalidGraphError` otherwise)."""

    def check(self, name, value):
        from topokit.convert import as_graph

        return as_graph(value)

    def valid(self):
        from topokit.graph import Graph

        return Graph([[0, 1, 1], [0, 0, 1], [1, 0, 0]], nodes=("a", "b", "c"))

    def invalid(self):
        return ["graph.csv", 3, [[0, 1], [1]]]


class Seed(Constraint):
    """A whole number >= 0 or a ``numpy.random.Generator`` (:func:`as_rng`)."""

    def check(self, name, value):
        as_rng(value, name)
        return value

    def valid(self):
        return 0

    def invalid(self):
        return [-1, 2.5, True, "0"]


class Seeds(Constraint):
    """A count ``n >= 1`` (seeds ``0 .. n-1``; not when ``count_ok`` is False) or a non-empty sequence of
    distinct whole numbers >= 0; normalised to a tuple of ints."""

    def __init__(self, *, count_ok: bool = True):
        self.count_ok = count_ok

    def check(self, name, value):
        if self.count_ok and isinstance(value, Integral) and not isinstance(value, bool):
            check_number(name, value, low=1, integer=True)
            return tuple(range(int(value)))
        if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, range)) and not hasattr(value, "tolist"):
            raise ConstraintError(f"{name} must be a count >= 1 or a list of distinct whole numbers >= 0, got {value!r}")
        seeds = list(value.tolist() if hasattr(value, "tolist") else value)
        for s in seeds:
            if not isinstance(s, Integral) or isinstance(s, bool) or s < 0:
                raise ConstraintError(f"{name} must be whole numbers >= 0, got {s!r} in {value!r}")
        if not seeds or len(set(seeds)) != len(seeds):
            raise ConstraintError(f"{name} must be a non-empty list of distinct seeds, got {value!r}")
        return tuple(int(s) for s in seeds)

    def valid(self):
        return 1 if self.count_ok else (1000,)

    def invalid(self):
        return [2.5, True, [], [0, 0], [-1], ["a"], "01", *([0] if self.count_ok else [3])]


def validate_params(**constraints: Constraint):
    """Check the declared parameters of the decorated function before its body runs.

    Each keyword names a parameter and its :class:`Constraint`; a constraint's normalised value is
    what the body receives. The constraints are kept as ``func.parameter_constraints``.
    """
    def decorator(func):
        signature = inspect.signature(func)
        unknown = set(constraints) - set(signature.parameters)
        if unknown:
            raise TypeError(f"{func.__qualname__} has no parameter {sorted(unknown)}")

        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            bound = signature.bind(*args, **kwargs)
            for name, constraint in constraints.items():
                if name in bound.arguments:
                    bound.arguments[name] = constraint(name, bound.arguments[name])
            return func(*bound.args, **bound.kwargs)

        wrapper.parameter_constraints = {**getattr(func, "parameter_constraints", {}), **constraints}
        return wrapper

    return decorator


def seeded(func):
    """``seed`` checked by the one seed convention and handed to the body as a ``numpy.random.Generator``
    (:func:`as_rng`: a whole number >= 0 gives the same bits every time; a Generator is used as it is)."""
    checked = validate_params(seed=Seed())(func)

    @functools.wraps(checked)
    def wrapper(*args, **kwargs):
        bound = inspect.signature(func).bind(*args, **kwargs)
        bound.apply_defaults()
        bound.arguments["seed"] = as_rng(bound.arguments["seed"])
        return func(*bound.args, **bound.kwargs)

    wrapper.parameter_constraints = checked.parameter_constraints
    return wrapper

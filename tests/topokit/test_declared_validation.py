"""Validation declared before the body (``topokit.validation.validate_params``): every constraint of
every decorated public function is turned into bad values, and each one is answered by our own error
before any work starts; the constraints themselves accept their example and refuse their bad values."""

import inspect
from numbers import Integral

import pytest

import topokit
from topokit.errors import ConstraintError, TopokitError
from topokit.validation import Constraint, Interval, Options, Seeds, validate_params

import atlas
import snn


def _decorated():
    """``{public path: callable}`` of every lazily exported function or class (its ``__init__``) that
    declares constraints."""
    found = {}
    for package in (topokit, snn, atlas):
        for name in package.__all__:
            obj = getattr(package, name)
            target = obj.__init__ if inspect.isclass(obj) else obj
            if getattr(target, "parameter_constraints", None):
                found[f"{package.__name__}.{name}"] = obj
    return found


DECORATED = _decorated()


def _call_with(obj, bad_name, bad_value):
    """Call ``obj`` with every declared parameter at its constraint's example value, ``bad_name`` at
    ``bad_value`` and every other required parameter at None (the body never runs)."""
    target = obj.__init__ if inspect.isclass(obj) else obj
    constraints = target.parameter_constraints
    kwargs = {}
    for name, param in inspect.signature(target).parameters.items():
        if name == "self" or param.kind in (param.VAR_POSITIONAL, param.VAR_KEYWORD):
            continue
        if name in constraints:
            kwargs[name] = constraints[name].valid()
        elif param.default is param.empty:
            kwargs[name] = None
    kwargs[bad_name] = bad_value
    return obj(**kwargs)


def _label(value) -> str:
    """A test id that is the same in every process (no ``object()`` address in it)."""
    return repr(value)[:30] if isinstance(value, (int, float, str, list, dict, tuple)) else type(value).__name__


CASES = [pytest.param(path, name, bad, id=f"{path}-{name}-{k}-{_label(bad)}")
         for path, obj in DECORATED.items()
         for name, constraint in (obj.__init__ if inspect.isclass(obj) else obj).parameter_constraints.items()
         for k, bad in enumerate(constraint.invalid())]


def test_the_public_entry_points_declare_their_constraints():
    assert {"topokit.link_communities", "topokit.motif_profile", "topokit.null_graphs", "topokit.net_rand",
            "topokit.select", "topokit.shuffle_weights", "topokit.dense_like", "snn.score", "snn.train", "snn.tune",
            "snn.race", "snn.race_scores", "snn.run_jobs", "snn.Evaluator", "atlas.load_connectome"} <= set(DECORATED)
    assert len(CASES) > 150


@pytest.mark.parametrize("path, name, bad", CASES)
def test_every_declared_constraint_refuses_its_bad_values_with_our_error(path, name, bad):
    with pytest.raises(TopokitError) as info:
        _call_with(DECORATED[path], name, bad)
    assert "\n" not in str(info.value).strip()


@pytest.mark.parametrize("path", sorted(DECORATED))
def test_every_constraint_accepts_its_own_example(path):
    obj = DECORATED[path]
    for name, constraint in (obj.__init__ if inspect.isclass(obj) else obj).parameter_constraints.items():
        assert isinstance(constraint, Constraint)
        constraint(name, constraint.valid())
        if constraint.none_ok:
            assert constraint(name, None) is None


def test_validation_runs_before_the_body():
    """The generated cases hold only because the declared check runs first: the body is never reached."""
    reached = []

    @validate_params(n=Interval(Integral, 1))
    def f(n):
        reached.append(n)
        return 1 / (n - n)  # a body that would end in ZeroDivisionError

    with pytest.raises(ConstraintError, match="n must be a whole number >= 1, got 0"):
        f(0)
    assert reached == []
    assert f.parameter_constraints["n"].valid() == 1


def test_constraints_normalise_what_the_body_receives():
    @validate_params(seeds=Seeds(), mode=Options(("a", "b"), "mode"))
    def f(seeds, mode="a"):
        return seeds, mode

    assert f(3) == ((0, 1, 2), "a") and f([5, 1]) == ((5, 1), "a")
    with pytest.raises(ConstraintError, match="distinct"):
        f([1, 1])


@pytest.mark.parametrize("call", [
    lambda: snn.score([], steps=1000),
    lambda: snn.score("linear", seeds=2.5),
    lambda: snn.score("linear", seeds=True),
    lambda: snn.score("linear", ars={"no_such_key": 1}),
    lambda: snn.score("linear", ars={"n_directions": 0}),
    lambda: snn.train(topokit.LayeredGraph(("a", "b", "c"), ("input", "hidden", "motor"), [0, 1], [1, 2], [1.0, 1.0],
                                           [1, 1]), "MountainCarContinuous-v0"),
    lambda: topokit.link_communities([[0, 1], [1, 0]], self_loops="False"),
    lambda: topokit.select(topokit.Graph([[0, 1], [1, 0]]), rules={"n_nodes": 5}),
    lambda: snn.ARSConfig(step_size=float("nan")),
    lambda: snn.Protocol(steps=2.5),
], ids=["no graphs", "fractional seeds", "boolean seeds", "unknown ars key", "zero directions",
        "a LayeredGraph for a policy", "string boolean", "scalar rule range", "nan step size", "fractional steps"])
def test_wrong_types_get_our_error_not_numpy_s(call):
    with pytest.raises(TopokitError):
        call()

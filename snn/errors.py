"""Errors of the snn package (all subclass :class:`topokit.TopokitError`, so the CLI reports them)."""

from __future__ import annotations

from topokit.errors import TopokitError


class SpecMismatchError(TopokitError, ValueError):
    """A policy whose observation/action sizes do not fit an environment (or no mapping exists)."""


class CheckpointError(TopokitError, ValueError):
    """A checkpoint that cannot be read, fails its checksum or belongs to another configuration.

    The message is ``"<problem>; <fix>"``; both parts are kept as attributes.

    Parameters
    ----------
    problem : str
        What is wrong with the checkpoint.
    fix : str
        What to do about it (e.g. delete the file to start that run afresh).
    """

    def __init__(self, problem: str, fix: str):
        super().__init__(f"{problem}; {fix}")
        self.problem, self.fix = problem, fix


class PolicyFileError(TopokitError, ValueError):
    """A policy file (:func:`snn.load_policy`) that is damaged, not a policy file, from another algorithm
    version, or cannot hold what was given (e.g. an SB3 baseline).

    The message is ``"<problem>; <fix>"``; both parts are kept as attributes.

    Parameters
    ----------
    problem : str
        What is wrong with the file (or what was given).
    fix : str
        What to do about it.
    """

    def __init__(self, problem: str, fix: str):
        super().__init__(f"{problem}; {fix}")
        self.problem, self.fix = problem, fix


class RendererError(TopokitError, RuntimeError):
    """No offscreen renderer (MuJoCo's EGL or OSMesa) or no video writer to film a policy with."""


class ScoreError(TopokitError, RuntimeError):
    """Training jobs of a scoring run that failed (the finished ones are cached)."""


class FewUpdatesWarning(UserWarning):
    """A training budget that allows only a few ARS updates (2N episodes each): it will barely learn."""


class UntunedDefaultWarning(UserWarning):
    """Training with a task's ARS default for a policy family that no tuning study produced (:meth:`snn.Task.provenance_of`)."""

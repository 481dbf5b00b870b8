"""An optuna sampler that seeds each trial by its number (:class:`TrialSeededSampler`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import optuna
from optuna.distributions import BaseDistribution
from optuna.study import Study
from optuna.trial import FrozenTrial, TrialState


class TrialSeededSampler(optuna.samplers.BaseSampler):
    """Sample each trial with a sampler of its own, ``make(seed=seed + trial.number)``.

    Trial numbers are unique in a study, so no two trials share a seed, whichever process asks for them
    and however often it was restarted, and a trial's proposal depends only on the study's history and
    its number. One sampler per process, seeded once, repeats another process's proposals whenever the
    two share a seed and a history (two processes opening a study at the same trial count, say).

    Parameters
    ----------
    make : callable
        ``make(seed=...)`` returns an optuna sampler, e.g.
        ``functools.partial(optuna.samplers.TPESampler, n_startup_trials=5)``.
    seed : int, default 0
        Trial ``k`` samples with ``make(seed=seed + k)``.

    Examples
    --------
    Two processes tuning one stored study, each with its own sampler of the same seed:

    >>> from functools import partial
    >>> import optuna
    >>> optuna.logging.set_verbosity(optuna.logging.WARNING)
    >>> make = partial(optuna.samplers.TPESampler, n_startup_trials=2)
    >>> storage = optuna.storages.InMemoryStorage()
    >>> a = optuna.create_study(storage=storage, study_name="s", sampler=TrialSeededSampler(make, seed=7))
    >>> b = optuna.load_study(storage=storage, study_name="s", sampler=TrialSeededSampler(make, seed=7))
    >>> ta, tb = a.ask(), b.ask()
    >>> (ta.number, tb.number), ta.suggest_float("x", 0, 1) != tb.suggest_float("x", 0, 1)
    ((0, 1), True)
    """

    def __init__(self, make: Callable[..., optuna.samplers.BaseSampler], seed: int = 0):
        self._make, self._seed = make, int(seed)
        self._by_trial: dict[tuple[str, int], optuna.samplers.BaseSampler] = {}

    def _sampler(self, study: Study, trial: FrozenTrial) -> optuna.samplers.BaseSampler:
        key = (study.study_name, trial.number)
        if key not in self._by_trial:
            self._by_trial[key] = self._make(seed=self._seed + trial.number)
        return self._by_trial[key]

    def before_trial(self, study: Study, trial: FrozenTrial) -> None:
        self._sampler(study, trial).before_trial(study, trial)

    def infer_relative_search_space(self, study: Study, trial: FrozenTrial) -> dict[str, BaseDistribution]:
        return self._sampler(study, trial).infer_relative_search_space(study, trial)

    def sample_relative(self, study: Study, trial: FrozenTrial, search_space: dict[str, BaseDistribution]) -> dict:
        return self._sampler(study, trial).sample_relative(study, trial, search_space)

    def sample_independent(self, study: Study, trial: FrozenTrial, param_name: str,
                           param_distribution: BaseDistribution):
        return self._sampler(study, trial).sample_independent(study, trial, param_name, param_distribution)

    def after_trial(self, study: Study, trial: FrozenTrial, state: TrialState, values: Sequence[float] | None) -> None:
        self._sampler(study, trial).after_trial(study, trial, state, values)
        del self._by_trial[study.study_name, trial.number]

    def reseed_rng(self) -> None:
        """Nothing to reseed: every trial's sampler is seeded by the trial's number."""

"""How much does topology matter? Variance components of a rewards table (issue 32).

A rewards table has one row per training job, columns ``task, topology, family, seed, reward``
(``OUT/rewards.csv`` of the structure run's successor, or any table of that shape). Per task the
model is the linear mixed model

    reward = mu_family + u_topology + e_job,  u ~ N(0, sd_topology^2),  e ~ N(0, sd_seed^2)

(``reward ~ family + (1 | topology)``), fitted by REML with statsmodels' ``MixedLM``.

:func:`variance_components` returns, per task:

- ``between_topology_sd`` (``sd_topology``: how much topologies of one family differ) and its 95%
  confidence interval ``between_topology_sd_ci``, by **parametric bootstrap**: ``draws`` rewards
  tables simulated from the fitted model (same topologies, families and seeds per topology), each
  refitted by REML, the interval = the bias-corrected percentile (BC) interval of the refitted SDs
  (:func:`bias_corrected_levels`; the plain 2.5%-97.5% percentile interval at a boundary fit). The
  refits maximise the same REML criterion as MixedLM, profiled exactly to one
  parameter (the variance ratio ``sd_topology^2 / sd_seed^2``; with family-constant fixed effects
  the criterion has a closed form through topology means and within-topology sums of squares) and
  solved on a grid plus golden-section search, vectorised over the draws.
- ``icc`` = sd_topology^2 / (sd_topology^2 + sd_seed^2), the share of the (within-family) reward
  variance that topology explains, with its interval ``icc_ci`` from the same draws (the same BC levels:
  the ICC is a monotone function of the variance ratio).
- ``contrasts``: ``brain-<family>`` for every other family in the table (reference ``brain`` when
  present, else the first family in sorted order): ``estimate`` (difference of the family means),
  Wald interval and two-sided p from a t distribution with ``n_topologies - n_families`` degrees
  of freedom (the containment degrees of freedom: exact for balanced designs).
- ``seeds_for_80pct_power``: see :func:`seeds_for_sd_power`.
- ``boundary``: True when the REML estimate of ``sd_topology`` is 0 (a boundary fit: the estimate
  is reported as 0 and the bootstrap interval still says how large it may be); ``method`` says so.

statsmodels' warnings (``ConvergenceWarning``, "on the boundary") never reach the caller: a fit that
warns is retried with another optimiser, and when no optimiser reaches the REML optimum the exact
profile solution is used and ``method`` says so.

Power (:func:`power`) and the aggregate metrics of rliable (:func:`aggregate`) are below.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

COLUMNS = ("task", "topology", "family", "seed", "reward")
REFERENCE = "brain"
CONFIDENCE = 0.95


class VarianceWarning(UserWarning):
    """An estimate that is defined but rests on less than it should (e.g. a family of one topology)."""


@dataclass(frozen=True)
class Design:
    """One task's table reduced to what the model needs: per topology its family code, seed count,
    mean reward; and the pooled within-topology sum of squares."""

    topologies: tuple
    families: tuple  # family names, sorted with the reference first
    family_of: np.ndarray  # (K,) family code of each topology
    n: np.ndarray  # (K,) seeds per topology
    means: np.ndarray  # (K,) mean reward per topology
    within_ss: float

    @property
    def n_jobs(self) -> int:
        return int(self.n.sum())


def _error(message: str):
    from topokit.errors import ConstraintError

    return ConstraintError(message)


def check_table(frame):
    """The table with the columns of :data:`COLUMNS` checked (present, rewards finite and numeric,
    each topology in one family); raises ``ConstraintError`` naming the problem."""
    import pandas as pd

    if not isinstance(frame, pd.DataFrame):
        raise _error(f"a rewards table must be a pandas DataFrame with columns {', '.join(COLUMNS)}, not {type(frame).__name__}")
    missing = [c for c in COLUMNS if c not in frame.columns]
    if missing:
        raise _error(f"the rewards table has no column {', '.join(repr(c) for c in missing)} (it needs {', '.join(COLUMNS)}; "
                     f"it has {', '.join(map(str, frame.columns))})")
    if frame.empty:
        raise _error("the rewards table has no rows")
    reward = pd.to_numeric(frame["reward"], errors="coerce")
    bad = ~np.isfinite(reward.to_numpy(float))
    if bad.any():
        rows = frame.loc[bad, ["task", "topology", "seed"]].head(3).to_dict("records")
        raise _error(f"{int(bad.sum())} of {len(frame)} rewards are NaN, infinite or not numbers (e.g. {rows}); "
                     "drop those jobs (frame.dropna(subset=['reward'])) or rerun them")
    for column in ("task", "topology", "family"):
        if frame[column].isna().any():
            raise _error(f"{int(frame[column].isna().sum())} rows have no {column}")
    families = frame.groupby(["task", "topology"])["family"].nunique()
    if (families > 1).any():
        task, topology = families[families > 1].index[0]
        raise _error(f"topology {topology!r} on {task} belongs to several families "
                     f"({', '.join(sorted(map(str, frame[frame.topology == topology].family.unique())))}); "
                     "a topology must be in one family")
    return frame.assign(reward=reward.astype(float))


def design(frame, task) -> Design:
    """The :class:`Design` of one task; raises ``ConstraintError`` where the model is not identified
    (one topology, no family with two topologies, one seed per topology) and warns
    (:class:`VarianceWarning`) for a family of one topology."""
    part = frame[frame.task == task]
    by_topology = part.groupby("topology", sort=True)
    n = by_topology.reward.size().to_numpy()
    means = by_topology.reward.mean().to_numpy(float)
    within = float(((part.reward - by_topology.reward.transform("mean")) ** 2).sum())
    family = by_topology.family.first()
    names = sorted(map(str, family.unique()))
    reference = REFERENCE if REFERENCE in names else names[0]
    families = (reference, *[f for f in names if f != reference])
    k = len(n)
    if k < 2:
        raise _error(f"{task}: the rewards table has one topology only ({family.index[0]!r}); a between-topology "
                     "variance needs at least 2 topologies (3 or more per family to say much)")
    sizes = family.astype(str).value_counts()
    if (sizes < 2).all():
        raise _error(f"{task}: every family has one topology ({', '.join(f'{f}: {family.index[family.astype(str) == f][0]!r}' for f in families)}); "
                     "the between-topology variance within families is not identified: add topologies")
    if (n < 2).all():
        raise _error(f"{task}: every topology has one seed; between-topology and seed variance cannot be told apart "
                     "(they are confounded): train at least 2 seeds per topology")
    if within <= 0:
        raise _error(f"{task}: every topology's seeds have the same reward (no seed variance), so the model's "
                     "variance ratio is not defined: check that the jobs of different seeds really differ")
    for f in families:
        if sizes[f] == 1:
            warnings.warn(f"{task}: family {f!r} has one topology ({family.index[family.astype(str) == f][0]!r}): its "
                          "contrast rests on that one topology, and the between-topology SD is estimated from the "
                          "other families only", VarianceWarning, stacklevel=3)
    code = {f: i for i, f in enumerate(families)}
    return Design(tuple(family.index), families, family.astype(str).map(code).to_numpy(), n, means, within)


# --- the exact one-parameter REML profile ------------------------------------------------------------

def neg2_reml(gamma, d: Design, means, within):
    """-2 * profiled REML log-likelihood (constants dropped) and the profiled scale, at one variance
    ratio per table: ``gamma`` (B,), ``means`` (B, K), ``within`` (B,) -> two arrays (B,).

    With y_ij = mu_f(i) + u_i + e_ij and V_i = s2 (I + gamma J), the GLS weights of the topology means
    are w_i = n_i / (1 + n_i gamma), the profiled scale is s2 = Q / (N - F) with
    Q = within + sum_i w_i (ybar_i - mu_f(i))^2, mu_f the w-weighted family means, and
    -2 l_R = (N - F) log s2 + sum_i log(1 + n_i gamma) + sum_f log(sum_{i in f} w_i)."""
    onehot = np.eye(len(d.families))[d.family_of]
    w = d.n[None, :] / (1.0 + d.n[None, :] * gamma[:, None])
    sw = w @ onehot
    mu = (w * means) @ onehot / sw
    q = within + (w * (means - mu[:, d.family_of]) ** 2).sum(1)
    dof = d.n_jobs - len(d.families)
    s2 = q / dof
    return dof * np.log(np.maximum(s2, 1e-300)) + np.log1p(d.n[None, :] * gamma[:, None]).sum(1) + np.log(sw).sum(1), s2


GRID = np.concatenate([[0.0], np.logspace(-6, 5, 56)])


def profile_fit(d: Design, means=None, within=None, iterations: int = 36):
    """REML fit of one table (``means``/``within`` default to ``d``'s) or of a batch ((B, K), (B,)):
    the variance ratio is found on :data:`GRID` (0 and 1e-6 .. 1e5) and refined by golden-section
    search between the grid neighbours of the best point; returns ``gamma``, ``sd_topology``,
    ``sd_seed``, each (B,). ``gamma`` is exactly 0 where the optimum is the boundary."""
    means = np.atleast_2d(d.means if means is None else means).astype(float)
    within = np.atleast_1d(d.within_ss if within is None else within).astype(float)
    b = len(means)
    obj = np.stack([neg2_reml(np.full(b, g), d, means, within)[0] for g in GRID], axis=1)  # (B, G)
    best = obj.argmin(1)
    lo, hi = GRID[np.maximum(best - 1, 0)], GRID[np.minimum(best + 1, len(GRID) - 1)]
    ratio = (np.sqrt(5) - 1) / 2
    c, e = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    fc, fe = neg2_reml(c, d, means, within)[0], neg2_reml(e, d, means, within)[0]
    for _ in range(iterations):
        left = fc < fe
        hi, lo = np.where(left, e, hi), np.where(left, lo, c)
        c, e, fc, fe = (np.where(left, hi - ratio * (hi - lo), e), np.where(left, c, lo + ratio * (hi - lo)),
                        None, None)
        fc, fe = neg2_reml(c, d, means, within)[0], neg2_reml(e, d, means, within)[0]
    refined = (lo + hi) / 2
    candidates = np.stack([refined, GRID[best], np.zeros(b)], axis=1)
    values = np.stack([neg2_reml(candidates[:, j], d, means, within)[0] for j in range(3)], axis=1)
    gamma = candidates[np.arange(b), values.argmin(1)]
    _, s2 = neg2_reml(gamma, d, means, within)
    return gamma, np.sqrt(gamma * s2), np.sqrt(s2)


# --- statsmodels' fit ---------------------------------------------------------------------------------

def _mixedlm(part, d: Design, gamma_exact: float):
    """MixedLM REML fit of ``reward ~ family + (1 | topology)`` with its warnings caught; the first
    optimiser that converges to the REML optimum (within 1e-4 of the exact profile's ratio, or a
    likelihood no worse) is kept. Returns (sd_topology, sd_seed, optimiser) or None."""
    import statsmodels.formula.api as smf

    data = part.assign(family=part.family.astype(str), topology=part.topology.astype(str))
    formula = f"reward ~ C(family, Treatment({d.families[0]!r}))"
    for method in ("lbfgs", "bfgs", "powell", "nm"):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                result = smf.mixedlm(formula, data, groups="topology").fit(reml=True, method=method)
            except (np.linalg.LinAlgError, ValueError):
                continue
        converged = bool(getattr(result, "converged", False))
        non_boundary = [w for w in caught if "boundary" not in str(w.message).lower()]
        s2 = float(result.scale)
        su2 = float(np.asarray(result.cov_re)[0, 0]) if np.size(result.cov_re) else 0.0
        if not (np.isfinite(s2) and np.isfinite(su2)) or s2 <= 0:
            continue
        gamma = max(su2, 0.0) / s2
        close = abs(np.sqrt(gamma) - np.sqrt(gamma_exact)) <= 1e-3 * max(1.0, np.sqrt(gamma_exact))
        if converged and (not non_boundary or close) and close:
            return float(np.sqrt(max(su2, 0.0))), float(np.sqrt(s2)), method
    return None


# --- the per-task answer ------------------------------------------------------------------------------

def _contrasts(d: Design, gamma: float, s2: float) -> dict:
    from scipy import stats

    w = d.n / (1.0 + d.n * gamma)
    sw = np.bincount(d.family_of, weights=w, minlength=len(d.families))
    mu = np.bincount(d.family_of, weights=w * d.means, minlength=len(d.families)) / sw
    dof = max(len(d.n) - len(d.families), 1)
    t_crit = stats.t.ppf(0.5 + CONFIDENCE / 2, dof)
    out = {}
    for j, f in enumerate(d.families[1:], start=1):
        est = float(mu[0] - mu[j])
        se = float(np.sqrt(s2 * (1 / sw[0] + 1 / sw[j])))
        p = float(2 * stats.t.sf(abs(est) / se, dof)) if se > 0 else float(est == 0)
        out[f"{d.families[0]}-{f}"] = {"estimate": est, "ci_low": float(est - t_crit * se), "ci_high": float(est + t_crit * se),
                                       "p": p, "se": se, "df": dof}
    return out, mu


def simulate(d: Design, mu_family, sd_topology: float, sd_seed: float, draws: int, rng):
    """``draws`` tables from the fitted model as (topology means (B, K), within sums of squares (B,))."""
    k = len(d.n)
    means = mu_family[d.family_of][None, :] + rng.normal(0, sd_topology, (draws, k)) \
        + rng.normal(0, 1, (draws, k)) * sd_seed / np.sqrt(d.n)[None, :]
    within = sd_seed**2 * rng.chisquare(max(d.n_jobs - k, 1), draws) if d.n_jobs > k else np.zeros(draws)
    return means, within


def bias_corrected_levels(draws, estimate: float) -> list[float]:
    """The percentiles (0-100) of the bias-corrected percentile (BC) interval at :data:`CONFIDENCE`:
    z0 = Phi^-1(share of draws below the estimate, ties counted half), levels Phi(2 z0 -+ z). REML's SD
    is biased low, so the plain percentile interval sits low; BC corrects that median bias. At a boundary
    estimate (0) the plain percentile levels are used: the draws' share at 0 is no bias to correct."""
    from scipy import stats

    z = stats.norm.ppf(0.5 + CONFIDENCE / 2)
    plain = [50 * (1 - CONFIDENCE), 50 * (1 + CONFIDENCE)]
    if estimate <= 0:
        return plain
    share = (np.sum(draws < estimate) + 0.5 * np.sum(draws == estimate)) / len(draws)
    z0 = stats.norm.ppf(np.clip(share, 0.5 / len(draws), 1 - 0.5 / len(draws)))
    return [float(100 * stats.norm.cdf(2 * z0 - z)), float(100 * stats.norm.cdf(2 * z0 + z))]


def seeds_for_sd_power(sd_topology: float, sd_seed: float, n_topologies: int, n_families: int, *,
                       alpha: float = 0.05, target: float = 0.8, max_seeds: int = 10_000):
    """Seeds per topology for ``target`` power to detect a between-topology SD ``sd_topology``.

    The test: the F test of topology within family (one-way ANOVA of the topology means, balanced
    design, K topologies, F families, n seeds each). Under the model MS_topology / MS_seed is
    distributed (1 + n lambda) F(K - F, K(n - 1)) with lambda = sd_topology^2 / sd_seed^2, so

        power(n) = P[ F(K - F, K(n - 1)) > F_{1 - alpha}(K - F, K(n - 1)) / (1 + n lambda) ]

    and the answer is the smallest n >= 2 with power(n) >= target (None beyond ``max_seeds``)."""
    from scipy import stats

    df1 = n_topologies - n_families
    if df1 < 1 or sd_seed <= 0:
        return None if df1 < 1 else 2
    lam = (sd_topology / sd_seed) ** 2

    def pw(n):
        df2 = n_topologies * (n - 1)
        return stats.f.sf(stats.f.isf(alpha, df1, df2) / (1 + n * lam), df1, df2)

    if pw(max_seeds) < target:
        return None
    lo, hi = 2, 2
    while pw(hi) < target:
        lo, hi = hi, hi * 2
    while lo < hi:
        mid = (lo + hi) // 2
        lo, hi = (mid + 1, hi) if pw(mid) < target else (lo, mid)
    return int(lo)


def _task_components(part, d: Design, *, draws: int, rng, effect_fraction: float, engine: str) -> dict:
    gamma_exact, su_exact, se_exact = (float(v[0]) for v in profile_fit(d))
    fitted = _mixedlm(part, d, gamma_exact) if engine == "statsmodels" else None
    if engine == "profile":
        sd_topology, sd_seed = su_exact, se_exact
        fit_note = "REML by the exact one-parameter profile (engine='profile')"
    elif fitted is None:
        sd_topology, sd_seed = su_exact, se_exact
        fit_note = ("statsmodels MixedLM did not reach the REML optimum with lbfgs, bfgs, powell or nm; the exact "
                    "one-parameter REML profile (the same criterion) gives the estimates")
    else:
        sd_topology, sd_seed, optimiser = fitted
        fit_note = f"statsmodels MixedLM REML ({optimiser})"
    boundary = gamma_exact == 0.0 or sd_topology < 1e-8 * max(sd_seed, 1e-300)
    if boundary:
        sd_topology = 0.0
    gamma = (sd_topology / sd_seed) ** 2
    contrasts, mu = _contrasts(d, gamma, sd_seed**2)
    means, within = simulate(d, mu, sd_topology, sd_seed, draws, rng)
    _, boot_su, boot_se = profile_fit(d, means, within)
    boot_icc = boot_su**2 / (boot_su**2 + boot_se**2)
    q = bias_corrected_levels(boot_su, sd_topology)
    mean_reward = float(np.average(d.means, weights=d.n))
    seeds = seeds_for_sd_power(effect_fraction * abs(mean_reward), sd_seed, len(d.n), len(d.families))
    method = (f"reward ~ family + (1 | topology), {fit_note}; between-topology SD and ICC intervals: parametric "
              f"bootstrap, {draws} draws from the fitted model refitted by exact profile REML, bias-corrected "
              f"percentile (BC) {CONFIDENCE:.0%} intervals (plain percentile at a boundary fit); contrasts: Wald, t with {len(d.n) - len(d.families)} df; power: F test of "
              f"topology within family for an SD of {effect_fraction:g} x |mean reward|")
    if boundary:
        method += "; boundary fit: the REML estimate of the between-topology SD is 0"
    return {"between_topology_sd": float(sd_topology),
            "between_topology_sd_ci": [float(v) for v in np.percentile(boot_su, q)],
            "icc": float(gamma / (1 + gamma)), "icc_ci": [float(v) for v in np.percentile(boot_icc, q)],
            "contrasts": {k: {f: v[f] for f in ("estimate", "ci_low", "ci_high", "p")} for k, v in contrasts.items()},
            "seeds_for_80pct_power": seeds, "n_topologies": len(d.n), "n_seeds": int(np.median(d.n)),
            "method": method, "boundary": bool(boundary), "seed_sd": float(sd_seed), "mean_reward": mean_reward,
            "families": {f: int((d.family_of == i).sum()) for i, f in enumerate(d.families)}, "draws": draws}


def variance_components(frame, *, draws: int = 300, seed: int = 0, effect_fraction: float = 0.1,
                        engine: str = "statsmodels") -> dict:
    """Per task, the variance components of a rewards table (columns ``task, topology, family, seed,
    reward``): ``{task: {between_topology_sd, between_topology_sd_ci, icc, icc_ci, contrasts,
    seeds_for_80pct_power, n_topologies, n_seeds, method, boundary, ...}}``.

    ``draws`` parametric bootstrap draws per task (seeded by ``seed`` and the task's name: the same
    table gives the same answer, and a task's answer does not depend on the other tasks in it); ``effect_fraction``: the between-topology SD, as a fraction of the task's mean reward,
    that ``seeds_for_80pct_power`` is sized for (:func:`seeds_for_sd_power`). ``n_seeds`` is the median
    number of seeds per topology. The extra keys: ``boundary`` (REML estimate at 0), ``seed_sd``,
    ``mean_reward``, ``families`` (topologies per family), ``draws``. ``engine="profile"`` takes the
    point estimates from the exact profile REML instead of MixedLM (the same criterion and optimum,
    no optimiser to fail, ~100x faster: for simulation studies). See the module docstring."""
    if engine not in ("statsmodels", "profile"):
        raise _error(f"engine={engine!r}: 'statsmodels' (MixedLM, the default) or 'profile'")
    if draws < 20:
        raise _error(f"draws={draws}: a bootstrap interval needs at least 20 draws (default 300)")
    frame = check_table(frame)
    out = {}
    for task in sorted(frame.task.unique(), key=str):
        d = design(frame, task)
        out[task] = _task_components(frame[frame.task == task], d, draws=draws, rng=task_rng(seed, task),
                                     effect_fraction=effect_fraction, engine=engine)
    return out


def task_rng(seed: int, task) -> np.random.Generator:
    """The random stream of one task's resampling: from ``seed`` and the task's name alone, so a task's
    answer does not change when another task joins the table."""
    import zlib

    return np.random.default_rng([seed, zlib.crc32(str(task).encode())])


# --- power from a pilot table -------------------------------------------------------------------------

def contrast_power(difference: float, sd_topology: float, sd_seed: float, topologies_per_family: int, seeds: int, *,
                   alpha: float = 0.05) -> float:
    """Power of the two-sided t test of a difference ``difference`` between two family means, each
    family ``topologies_per_family`` topologies of ``seeds`` seeds: the difference of the families'
    mean rewards has variance 2 (sd_topology^2 + sd_seed^2 / seeds) / topologies_per_family; the test
    statistic is noncentral t with 2 (topologies_per_family - 1) df."""
    from scipy import stats

    k = topologies_per_family
    dof = max(2 * (k - 1), 1)
    se = np.sqrt(2 * (sd_topology**2 + sd_seed**2 / seeds) / k)
    if se == 0:
        return 1.0 if difference else alpha
    crit, nc = stats.t.isf(alpha / 2, dof), abs(difference) / se
    lower = stats.nct.cdf(-crit, dof, nc)  # scipy 1.17 answers NaN for this tail at large nc (~20), where it is ~0
    return float(stats.nct.sf(crit, dof, nc) + (lower if np.isfinite(lower) else 0.0))


def _smallest(power_of, target: float, start: int, cap: int):
    """The smallest integer m >= start with power_of(m) >= target (None if not by ``cap``)."""
    if power_of(cap) < target:
        return None
    lo, hi = start, start
    while power_of(hi) < target:
        lo, hi = hi, min(hi * 2, cap)
    while lo < hi:
        mid = (lo + hi) // 2
        lo, hi = (mid + 1, hi) if power_of(mid) < target else (lo, mid)
    return int(lo)


def power(frame, *, contrast: float | None = None, sd: float | None = None, sd_fraction: float | None = None,
          alpha: float = 0.05, target: float = 0.8, draws: int = 300, seed: int = 0, max_design: int = 10_000,
          engine: str = "statsmodels", components: dict | None = None) -> dict:
    """What a pilot rewards table says about the design of the real run, per task.

    Give one effect: ``contrast`` (a difference between the reference family and another, in reward
    units), ``sd`` (a between-topology SD, reward units) or ``sd_fraction`` (a between-topology SD as a
    fraction of the task's mean reward; the default 0.1 when none is given). From the pilot's REML
    components (:func:`variance_components`) it returns, per task:

    - ``seeds_per_topology``: seeds per topology for ``target`` power at level ``alpha`` with the
      pilot's topologies per family (None: not reachable by seeds alone, add topologies);
    - ``topologies_per_family``: topologies per family at the pilot's seeds per topology;
    - ``power_of_pilot``: the power of the pilot's own design;
    - ``ruled_out``: the smallest effects the pilot itself rules out at 95%: a between-topology SD above
      the upper bound of its interval, and per contrast any difference outside ``[ci_low, ci_high]``;
    - ``effect``, ``sd_topology``, ``sd_seed`` (the components used), ``test`` (which test and formula).

    Tests: an SD effect by the F test of :func:`seeds_for_sd_power`; a contrast by the t test of
    :func:`contrast_power` (two families of equal size). ``components``: :func:`variance_components`
    of ``frame`` when already computed (then ``frame``, ``draws``, ``seed`` and ``engine`` are not used)."""
    given = [x is not None for x in (contrast, sd, sd_fraction)]
    if sum(given) > 1:
        raise _error("give one effect: contrast=, sd= or sd_fraction=")
    if not any(given):
        sd_fraction = 0.1
    for name, value in (("contrast", contrast), ("sd", sd), ("sd_fraction", sd_fraction)):
        if value is not None and (not np.isfinite(value) or value == 0 or (name != "contrast" and value < 0)):
            raise _error(f"{name}={value}: the effect must be a finite, non-zero number (an SD: positive)")
    if not 0 < alpha < 1 or not 0 < target < 1:
        raise _error(f"alpha={alpha}, target={target}: both must lie strictly between 0 and 1")
    if components is None:
        components = variance_components(frame, draws=draws, seed=seed, engine=engine)
    return {task: _task_power(c, contrast=contrast, sd=sd, sd_fraction=sd_fraction, alpha=alpha, target=target,
                              max_design=max_design) for task, c in components.items()}


def _task_power(c: dict, *, contrast, sd, sd_fraction, alpha: float, target: float, max_design: int) -> dict:
    """:func:`power` for one task's components ``c`` (an entry of :func:`variance_components`)."""
    from scipy import stats

    su, se, fams = c["between_topology_sd"], c["seed_sd"], c["families"]
    n_fam, k_total, n_seeds = len(fams), c["n_topologies"], max(c["n_seeds"], 2)
    k_family = int(round(k_total / n_fam))
    ruled = {"between_topology_sd": c["between_topology_sd_ci"][1],
             "contrasts": {name: [v["ci_low"], v["ci_high"]] for name, v in c["contrasts"].items()}}
    if contrast is not None:
        effect = {"contrast": float(contrast)}
        pw = lambda k, n: contrast_power(contrast, su, se, k, n, alpha=alpha)
        test = ("two-sided t test of a family difference: noncentral t, 2(k - 1) df, variance of the difference "
                "2 (sd_topology^2 + sd_seed^2 / n) / k")
        start_k = 2
    else:
        effect_sd = float(sd) if sd is not None else float(sd_fraction) * abs(c["mean_reward"])
        effect = {"between_topology_sd": effect_sd}

        def pw(k, n):
            df1, df2 = n_fam * k - n_fam, n_fam * k * (n - 1)
            lam = (effect_sd / se) ** 2
            return float(stats.f.sf(stats.f.isf(alpha, df1, df2) / (1 + n * lam), df1, df2))
        test = ("F test of topology within family: power = P[F(K - F, K(n - 1)) > F_crit / (1 + n sd^2 / "
                "sd_seed^2)], K = topologies in all, F = families")
        start_k = 2
    return {"effect": effect, "alpha": alpha, "target": target, "sd_topology": su, "sd_seed": se,
            "pilot": {"topologies_per_family": k_family, "seeds_per_topology": c["n_seeds"]},
            "power_of_pilot": pw(k_family, n_seeds),
            "seeds_per_topology": _smallest(lambda n: pw(k_family, n), target, 2, max_design),
            "topologies_per_family": _smallest(lambda k: pw(k, n_seeds), target, start_k, max_design),
            "ruled_out": ruled, "test": test}

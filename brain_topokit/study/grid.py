"""The paper's experimental grid (Wang et al. 2024, Section 4.1 and Table 1) as data.

Architectures: NET-31, NET-46, NET-49 (:mod:`atlas.presets`, connectome edges), NET-Rand (a
uniform random rewiring of NET-46 with its layers and edge count, :func:`topokit.net_rand`), the
paper's baselines as the paper trained them (``MLP-PPO``: stable-baselines3 PPO; ``LSTM-PPO``:
sb3-contrib RecurrentPPO, truncated BPTT through the LSTM inside PPO, the closest maintained learner
for control to the paper's BPTT), the same networks trained by our ARS (``MLP-ARS``, ``LSTM-ARS``,
``Linear-ARS``: sized to NET-46's parameter count on each task), and ``SELECT-k``: the k-th
candidate :func:`topokit.select` finds on the shipped connectome with its default (paper) rules.
Beyond the paper, ``<topology>-M<k>`` (e.g. ``NET-46-M4``) gives each motor region of a topology
k >= 2 LIF neurons (:func:`topokit.motor_populations`: region-level wiring kept, weights split).
Every architecture has the rule that trains it (:func:`rule`) and the paper's Table 1 row it is
compared with (:func:`paper_row`).
Tasks: MountainCarContinuous, HalfCheetah, Humanoid, HumanoidStandup, run as gymnasium's ``-v4``
versions by default (the paper's ``-v2`` ones need mujoco-py, which current MuJoCo no longer
supports; ``-v4`` keeps their model files, rewards and 376-wide Humanoid observations, ``-v5``
drops 28 constant entries, so Humanoid is 348 wide there). Protocol: 10 seeds, 300k training steps,
an evaluation of 10 noise-free episodes every 10k steps.

A :class:`Grid` is plain data; :func:`resolve` turns an architecture name into what
:func:`snn.score` trains (a LayeredGraph or a baseline name).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from functools import cache, lru_cache
from numbers import Integral

from topokit.errors import ConstraintError, UnknownNameError
from topokit.validation import InstanceOf, Interval, check_choice, validate_params

from brain_topokit.study.paper import PAPER_EVAL_EPISODES, PAPER_EVAL_EVERY, PAPER_N_SEEDS, PAPER_STEPS, REFERENCE
from snn.tasks import TASKS, ARSConfig, Protocol, get_task
from snn.training import config_hash

PAPER_ARCHITECTURES = ("NET-31", "NET-46", "NET-49", "NET-Rand", "MLP-PPO", "LSTM-PPO", "MLP-ARS", "LSTM-ARS")
# the authors' own 720-edge NET-46 (atlas.presets.net46(edges="authors")); NET-46 with every neuron LIF and
# current synapses (snn.policies.LIF_CURRENT), the family snn.export.to_nir exports exactly
EXTRA_ARCHITECTURES = ("NET-46-authors", "NET-46-LIF")
VARIANT_OF = {"NET-46-authors": "NET-46", "NET-46-LIF": "NET-46"}  # extra architecture -> the row it varies
SELECT_PREFIX = "SELECT-"
POPULATION_MARK = "-M"   # NET-46-M4: NET-46 with 4 neurons per motor region
# study name -> (what snn.score trains, the rule that trains it, the paper's Table 1 row it stands beside)
BASELINES = {
    "MLP-PPO": ("ppo", "PPO", "MLP"),
    "LSTM-PPO": ("recurrent-ppo", "BPTT", "LSTM"),  # RecurrentPPO: PPO's gradient by truncated BPTT
    "MLP-ARS": ("mlp", "ARS", "MLP"),
    "LSTM-ARS": ("lstm", "ARS", "LSTM"),
    "Linear-ARS": ("linear", "ARS", None),
}
PAPER_TASKS = ("MountainCarContinuous", "HalfCheetah", "Humanoid", "HumanoidStandup")
GYM_VERSIONS = ("v4", "v5")
DEFAULT_SELECT_TOP = 2
#: where a row's own tuned setting (:attr:`Grid.tuned`) comes from: the best trial of its plan
#: (:func:`brain_topokit.study.tuning.tuned_settings`) or its pick in its family's race
#: (:func:`brain_topokit.study.confirm.race_picks`)
TUNED_SOURCES = ("plan", "race")


@dataclass(frozen=True)
class Job:
    """One training run of the grid: an architecture on a task with a seed."""

    task: str  # gymnasium id, e.g. "HalfCheetah-v4"
    architecture: str
    seed: int

    @property
    def label(self) -> str:
        return f"{self.architecture} on {self.task}, seed {self.seed}"


@dataclass(frozen=True)
class Grid:
    """Architectures x tasks x seeds under one :class:`~snn.tasks.Protocol`."""

    architectures: tuple[str, ...]
    tasks: tuple[str, ...]
    seeds: tuple[int, ...]
    protocol: Protocol = Protocol()
    netrand_seed: int = 0
    ars: tuple[tuple[str, float], ...] = ()  # ARSConfig fields overriding every task's defaults
    #: (task, architecture, ((field, value), ...)): a row's own tuned ARS setting (brain_topokit.study.tuning),
    #: replacing its family default; not in the fingerprint (each job's configuration hash covers it)
    tuned: tuple[tuple[str, str, tuple[tuple[str, float], ...]], ...] = ()
    tuned_by: str = TUNED_SOURCES[0]   # where the tuned settings come from (TUNED_SOURCES), for the report

    def __post_init__(self):
        check_choice("tuned_by", self.tuned_by, TUNED_SOURCES)
        if not self.architectures or not self.tasks or not self.seeds:
            raise ConstraintError("a study needs at least one architecture, one task and one seed")
        known = [f.name for f in fields(ARSConfig)]
        for key, _ in self.ars:
            check_choice("ARS setting", key, known)
        for name in self.architectures:
            check_architecture(name)
        for task in self.tasks:
            check_choice("task", task, TASKS)

    def jobs(self) -> tuple[Job, ...]:
        """Every job, seed-major (seed 0 of every task and architecture first), so a study stopped
        early still has every cell of the table with fewer seeds."""
        return tuple(Job(t, a, s) for s in self.seeds for t in self.tasks for a in self.architectures)

    def ars_config(self, task: str, family: str | None = None) -> ARSConfig:
        """The ARS default of a policy family (``"snn"``, ``"mlp"``, ...) on the task
        (:meth:`snn.tasks.Task.ars_for`) with this grid's overrides."""
        return replace(get_task(task).ars_for(family), **dict(self.ars))

    def row_ars(self, task: str, architecture: str, family: str | None = None) -> ARSConfig:
        """The ARS setting of one row on a task: its own tuned one (:attr:`tuned`) if it has one, else
        its family's default (:meth:`ars_config`); this grid's overrides on top of either."""
        own = self.tuned_fields(task, architecture)
        if own is None:
            return self.ars_config(task, family)
        return replace(ARSConfig(**own), **dict(self.ars))

    def tuned_fields(self, task: str, architecture: str) -> dict | None:
        """The ARSConfig fields of the tuned setting the row trains on the task (:attr:`tuned`): its own, or
        for a variant its base row's (:func:`tuning_row`); None if there is none."""
        row = tuning_row(architecture)
        return next((dict(fields) for t, a, fields in self.tuned if (t, a) == (task, row)), None)

    def fingerprint(self) -> str:
        """Short hash of what makes a finished job reusable: the protocol, NET-Rand's seed, ARS overrides."""
        data = {"protocol": asdict(self.protocol), "netrand_seed": self.netrand_seed}
        if self.ars:
            data["ars"] = sorted(self.ars)
        return config_hash(data)[:10]

    def with_protocol(self, **changes) -> Grid:
        return replace(self, protocol=replace(self.protocol, **changes))


def task_id(name: str, gym_version: str = "v4") -> str:
    """The gymnasium id of a paper task name (``HalfCheetah`` -> ``HalfCheetah-v4``), or a known id itself."""
    if name in TASKS:
        return name
    check_choice("gymnasium version", gym_version, GYM_VERSIONS)
    by_lower = {t.lower(): t for t in PAPER_TASKS}
    if name.lower() not in by_lower:
        raise UnknownNameError("task", name, PAPER_TASKS + tuple(TASKS))
    paper = by_lower[name.lower()]
    return "MountainCarContinuous-v0" if paper == "MountainCarContinuous" else f"{paper}-{gym_version}"


def parse_population(name: str) -> tuple[str, int]:
    """``(base architecture, neurons per motor region)``: ``("NET-46", 4)`` for ``NET-46-M4``, ``(name, 1)``
    for a name without the mark."""
    base, mark, k = name.rpartition(POPULATION_MARK)
    if mark and k.isdigit() and int(k) >= 2 and base not in BASELINES:
        return base, int(k)
    return name, 1


def tuning_row(name: str) -> str:
    """The row whose tuned setting architecture ``name`` trains under ``--tuned``: itself, or for a variant
    of a row (``NET-46-M4``, ``NET-Rand-M16``, ``NET-46-LIF``, ``NET-46-authors``) that row, so that a
    variant differs from its row in one thing only (the readout, the neuron, the edges)."""
    base, k = parse_population(name)
    if k > 1:
        return tuning_row(base)
    return VARIANT_OF.get(name, name)


def check_architecture(name: str) -> str:
    """``name`` if it is a known architecture, else :class:`UnknownNameError` listing the known ones."""
    base, k = parse_population(name)
    if k > 1 and check_architecture(base):
        return name
    if name in PAPER_ARCHITECTURES or name in EXTRA_ARCHITECTURES or name in BASELINES:
        return name
    if name.startswith(SELECT_PREFIX) and name[len(SELECT_PREFIX):].isdigit() and int(name[len(SELECT_PREFIX):]) >= 1:
        return name
    known = tuple(dict.fromkeys(PAPER_ARCHITECTURES + EXTRA_ARCHITECTURES + tuple(BASELINES))) + (
        "SELECT-1", "SELECT-2", "...", "NET-46-M4 (any topology, -M<k>, k >= 2)")
    raise UnknownNameError("architecture", name, known)


@validate_params(seeds=Interval(Integral, 1), steps=Interval(Integral, 1), eval_every=Interval(Integral, 1),
                 eval_episodes=Interval(Integral, 1), max_episode_steps=Interval(Integral, 1),
                 select_top=Interval(Integral, 0), netrand_seed=Interval(Integral, 0),
                 ars=InstanceOf(dict, "a dict of ARSConfig fields", none_ok=True))
def paper_grid(seeds: int = PAPER_N_SEEDS, steps: int = PAPER_STEPS, tasks=None, architectures=None, *,
               eval_every: int = PAPER_EVAL_EVERY, eval_episodes: int = PAPER_EVAL_EPISODES,
               max_episode_steps: int = 1000, gym_version: str = "v4", select_top: int = DEFAULT_SELECT_TOP,
               netrand_seed: int = 0, ars: dict | None = None, tuned: dict | None = None,
               tuned_by: str = TUNED_SOURCES[0]) -> Grid:
    """The paper's grid (defaults: all six architectures plus ``select_top`` selected candidates,
    the four tasks, 10 seeds, 300k steps, evaluation of 10 episodes every 10k steps).
    ``tasks``: paper names or gymnasium ids; ``architectures``: names (see :func:`check_architecture`);
    ``ars``: :class:`~snn.tasks.ARSConfig` fields to override on every task, e.g. ``{"n_directions": 8}``;
    ``tuned``: ``{(task, architecture): ARSConfig fields}``, rows' own tuned settings
    (:func:`brain_topokit.study.tuning.tuned_settings`, or :func:`brain_topokit.study.confirm.race_picks`
    with ``tuned_by="race"``), for the rows and tasks of the grid."""
    for name, given in (("architectures", architectures), ("tasks", tasks)):
        if given is not None and (isinstance(given, str) or not len(given)):
            raise ConstraintError(f"{name} must be a non-empty list of names (None for the paper's), got {given!r}")
    archs = tuple(architectures) if architectures else (
        PAPER_ARCHITECTURES + tuple(f"{SELECT_PREFIX}{k}" for k in range(1, select_top + 1)))
    ids = tuple(dict.fromkeys(task_id(t, gym_version) for t in (tasks or PAPER_TASKS)))
    protocol = Protocol(steps=int(steps), eval_every=min(int(eval_every), int(steps)),
                        eval_episodes=int(eval_episodes), max_episode_steps=int(max_episode_steps))
    overrides = tuple(sorted((k, v) for k, v in (ars or {}).items() if v is not None))
    archs = tuple(dict.fromkeys(archs))
    rows = tuple(sorted((t, a, tuple(sorted(fields.items()))) for (t, a), fields in (tuned or {}).items()
                        if t in ids and a in {tuning_row(x) for x in archs}))
    return Grid(archs, ids, tuple(range(seeds)), protocol, netrand_seed, overrides, rows, tuned_by)


def resolve(name: str, netrand_seed: int = 0):
    """What :func:`snn.score` trains for architecture ``name``: a LayeredGraph or a baseline name."""
    check_architecture(name)
    if name in BASELINES:
        return BASELINES[name][0]
    return _topology(name, netrand_seed)


def policy_family(name: str, netrand_seed: int = 0) -> str:
    """The ARS policy family of architecture ``name`` (the key of ``Task.ars_for``): a baseline's own
    (``mlp``, ``lstm``, ...), ``snn`` for a topology."""
    entry = resolve(name, netrand_seed)
    return entry if isinstance(entry, str) else "snn"


def snn_options(name: str) -> dict:
    """The :class:`snn.SNNPolicy` options architecture ``name`` is built with (``NET-46-LIF``:
    :data:`snn.policies.LIF_CURRENT`; every other: none)."""
    check_architecture(name)
    if name != "NET-46-LIF":
        return {}
    from snn.policies import LIF_CURRENT

    return LIF_CURRENT


def rule(name: str) -> str:
    """The rule that trains architecture ``name``: ``ARS`` (the SNNs and the ``-ARS`` baselines), ``PPO``
    or ``BPTT`` (RecurrentPPO), as the paper's Table 1 names its rules."""
    check_architecture(name)
    return BASELINES[name][1] if name in BASELINES else "ARS"


def paper_row(name: str) -> str | None:
    """The paper's Table 1 row that architecture ``name`` stands beside (``MLP-PPO`` -> ``MLP``), or None."""
    check_architecture(name)
    if parse_population(name)[1] > 1:
        return None                       # beyond the paper: no Table 1 row
    return BASELINES[name][2] if name in BASELINES else name


@cache
def _topology(name: str, netrand_seed: int):
    from topokit.netrand import net_rand

    from atlas import presets

    base, k = parse_population(name)
    if k > 1:
        from topokit.populations import motor_populations

        return motor_populations(_topology(base, netrand_seed), k, name=name)
    if name in ("NET-31", "NET-46", "NET-49"):
        return presets.preset(name)
    if name == "NET-46-authors":
        return presets.net46(edges="authors")
    if name == "NET-46-LIF":
        return replace(presets.net46(), name=name)
    if name == "NET-Rand":
        return net_rand(presets.net46(), seed=netrand_seed, name="NET-Rand")
    rank = int(name[len(SELECT_PREFIX):])
    candidates = _selection()
    if rank > len(candidates):
        raise ConstraintError(f"{name}: topokit.select finds only {len(candidates)} candidates on the shipped "
                              f"connectome with the default rules; ask for SELECT-1 .. SELECT-{len(candidates)}")
    return replace(candidates[rank - 1].layered, name=name)


@lru_cache(maxsize=1)
def _selection():
    from topokit.selection import select

    from atlas.presets import shipped_connectome

    return select(shipped_connectome()).candidates


def describe(name: str, netrand_seed: int = 0) -> str:
    """Where architecture ``name`` comes from, in a few words."""
    check_architecture(name)
    if name in BASELINES:
        kind, how, _ = BASELINES[name]
        if how == "ARS":
            return f"{kind.upper() if kind != 'linear' else 'linear'} policy by our ARS, sized to {REFERENCE}'s parameter count"
        return (("stable-baselines3 PPO, MlpPolicy" if kind == "ppo" else
                 "sb3-contrib RecurrentPPO, MlpLstmPolicy with whole-sequence LSTM passes (snn.recurrent_policy)")
                + " with rl-baselines3-zoo's hyperparameters for the task (snn.sb3)")
    base, k = parse_population(name)
    if k > 1:
        return f"{describe(base, netrand_seed)}, with {k} LIF neurons per motor region (beyond the paper)"
    if name == "NET-Rand":
        return f"G(n, m) random rewiring of NET-46 (topokit.net_rand, erdos_renyi: layers and edge count kept, seed {netrand_seed})"
    if name == "NET-46-authors":
        return "the authors' 720-edge NET-46"
    if name == "NET-46-LIF":
        return "NET-46, LIF hidden, NIR-exact (every neuron LIF, current synapses: snn.policies.LIF_CURRENT)"
    if name.startswith(SELECT_PREFIX):
        c = _selection()[int(name[len(SELECT_PREFIX):]) - 1]
        return f"topokit.select candidate {c.layered.name} (height {c.height:g}, {c.n_links} community links)"
    return "atlas.presets, every connectome edge among the paper's regions"


def is_topology(name: str) -> bool:
    return name not in BASELINES


def topology_kind(name: str) -> str | None:
    """Where architecture ``name``'s wiring comes from: ``"random"`` for NET-Rand and its variants
    (``NET-Rand-M4``), ``"brain"`` for a topology drawn from the connectome (NET-31/46/49, ``SELECT-k`` and
    their variants), None for a baseline (no topology)."""
    check_architecture(name)
    if not is_topology(name):
        return None
    return "random" if tuning_row(name) == "NET-Rand" else "brain"

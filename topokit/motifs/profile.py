"""Motif profile of a graph against null graphs (Wang et al. 2024, Section 3.7, Figure 3G-I).

Per connected class (motif numbers 1..13, see :mod:`topokit.motifs.classes`):

- ``count`` in the graph and ``frequency`` = count / all connected triads;
- ``null_mean``, ``null_std`` (ddof=0) of the count over the nulls, ``z = (count - mean) / std``
  (NaN where std = 0);
- ``p`` = the share of nulls whose count is **>= the observed one** (ties count against the motif).
  ``p_convention="fraction"`` (the paper's, default): #(null >= observed) / nulls, which can be 0;
  ``"plus_one"``: (#(null >= observed) + 1) / (nulls + 1) (North et al. 2002, Am. J. Hum. Genet.
  71:439), never 0, the valid Monte-Carlo p-value;
- ``credible_frequency`` = frequency x (1 - p), the paper's score.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from topokit.convert import as_graph
from topokit.errors import ConstraintError
from topokit.motifs.census import binary_adjacency, census_counts
from topokit.motifs.classes import CONNECTED, MOTIFS, motif_class
from topokit.nulls import NULL_MODELS, Mixing, null_batches
from topokit.validation import as_rng, check_choice

P_CONVENTIONS = ("fraction", "plus_one")
STATISTICS = ("count", "frequency", "null_mean", "null_std", "z", "p", "credible_frequency")
PAPER_HIGHLIGHT = (5, 9)  # the feed-forward loop and the 3-cycle, discussed in the paper


@dataclass(frozen=True, eq=False)
class MotifProfile:
    """Counts and null statistics of the 13 connected classes, in motif-number order."""

    name: str
    counts: np.ndarray
    frequency: np.ndarray
    null_counts: np.ndarray  # (nulls, 13)
    null_mean: np.ndarray
    null_std: np.ndarray
    z: np.ndarray
    p: np.ndarray
    credible_frequency: np.ndarray
    null_model: str
    swaps_per_edge: float
    p_convention: str
    seed: int | None
    n_nodes: int
    n_edges: int  # between distinct nodes; self-loops are ignored
    mixing: Mixing

    @property
    def accepted_swaps_per_edge(self) -> float:
        """Mean accepted switches per edge of a null (NaN for ``erdos_renyi``); see ``mixing``."""
        return self.mixing.accepted_per_edge_mean

    @property
    def nulls(self) -> int:
        return int(self.null_counts.shape[0])

    @property
    def numbers(self) -> tuple[int, ...]:
        return tuple(m.number for m in MOTIFS)

    def to_frame(self):
        """One row per motif number: triad name, Milo ID, count, frequency, null mean/std, z, p, credible frequency."""
        import pandas as pd

        frame = pd.DataFrame({"triad": [m.name for m in MOTIFS], "milo_id": [m.milo_id for m in MOTIFS],
                              **{s: getattr(self, "counts" if s == "count" else s) for s in STATISTICS}},
                             index=pd.Index(self.numbers, name="motif"))
        frame.attrs.update(name=self.name, null_model=self.null_model, nulls=self.nulls, p_convention=self.p_convention)
        return frame

    def to_json(self) -> str:
        """The settings and the per-motif table (not the raw null counts) as JSON; NaN becomes null."""
        import json

        frame = self.to_frame().reset_index()
        meta = {"name": self.name, "null_model": self.null_model, "nulls": self.nulls, "p_convention": self.p_convention,
                "swaps_per_edge": self.swaps_per_edge, "seed": None if self.seed is None else int(self.seed),
                "n_nodes": self.n_nodes, "n_edges": self.n_edges,
                "mixing": {k: None if isinstance(v, float) and np.isnan(v) else v
                           for k, v in dataclasses.asdict(self.mixing).items()}}
        return json.dumps({**meta, "motifs": json.loads(frame.to_json(orient="records"))}, indent=1)

    def plot(self, ax=None, what: str = "credible_frequency", highlight=PAPER_HIGHLIGHT, glyphs: bool = True):
        """Bars per motif (as Figure 3G-I: credible frequency by default), ``highlight`` motifs in red,
        the class drawn under each bar."""
        return plot_bars([self], ax=ax, what=what, highlight=highlight, glyphs=glyphs)

    def compare(self, others, what: str = "credible_frequency") -> MotifComparison:
        """This profile side by side with ``others`` (a profile or a list of them)."""
        others = [others] if isinstance(others, MotifProfile) else list(others)
        return compare_profiles([self, *others], what=what)


@dataclass(frozen=True, eq=False)
class MotifComparison:
    """Several profiles' ``what`` statistic side by side."""

    profiles: tuple[MotifProfile, ...]
    what: str = "credible_frequency"

    def to_frame(self):
        """Rows = motif numbers, one column per profile (named by the graph, made unique)."""
        import pandas as pd

        names = _unique_names([p.name or f"graph {i + 1}" for i, p in enumerate(self.profiles)])
        data = {name: getattr(p, "counts" if self.what == "count" else self.what) for name, p in zip(names, self.profiles)}
        return pd.DataFrame(data, index=pd.Index(self.profiles[0].numbers, name="motif"))

    def plot(self, ax=None, highlight=PAPER_HIGHLIGHT, glyphs: bool = True):
        """Grouped bars, one colour per graph."""
        return plot_bars(list(self.profiles), ax=ax, what=self.what, highlight=highlight, glyphs=glyphs)


def _unique_names(names):
    out, seen = [], {}
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        out.append(name if seen[name] == 1 else f"{name} ({seen[name]})")
    return out


def compare_profiles(profiles, what: str = "credible_frequency") -> MotifComparison:
    """Profiles side by side (their ``what`` statistic). Nothing checks that they share a null model,
    null count or p convention: compare like with like."""
    profiles = tuple(profiles)
    if not profiles or not all(isinstance(p, MotifProfile) for p in profiles):
        raise ConstraintError("compare needs one or more MotifProfile objects (from topokit.motif_profile)")
    check_choice("motif statistic", what, STATISTICS)
    return MotifComparison(profiles, what)


def plot_bars(profiles, ax=None, what: str = "credible_frequency", highlight=PAPER_HIGHLIGHT, glyphs: bool = True):
    """Bars of ``what`` per motif for one or more profiles (grouped), highlighted motifs marked."""
    import matplotlib.pyplot as plt

    check_choice("motif statistic", what, STATISTICS)
    if ax is None:
        _, ax = plt.subplots(figsize=(8.0 if len(profiles) == 1 else 10.0, 3.6))
    marked = {motif_class(h).number for h in highlight}
    x = np.arange(1, 14)
    width = 0.8 / len(profiles)
    single = len(profiles) == 1
    for i, prof in enumerate(profiles):
        values = getattr(prof, "counts" if what == "count" else what)
        offset = (i - (len(profiles) - 1) / 2) * width
        colors = ["tab:red" if single and n in marked else f"C{i}" if not single else "0.55" for n in x]
        ax.bar(x + offset, values, width * 0.95, color=colors, label=prof.name or f"graph {i + 1}")
    for n in marked:
        ax.axvspan(n - 0.45, n + 0.45, color="tab:red", alpha=0.08, zorder=0)
    ax.set_xticks(x, [str(n) for n in x])
    ax.set_xlim(0.4, 13.6)
    ax.set_ylabel(what.replace("_", " "))
    first = profiles[0]
    ax.set_title(f"{', '.join(p.name or '?' for p in profiles)}: {what.replace('_', ' ')} vs {first.nulls} "
                 f"{first.null_model} nulls", fontsize=9)
    if not single:
        ax.legend(fontsize=8, frameon=False)
    if glyphs:
        _glyph_row(ax, marked)
    return ax


def _glyph_row(ax, marked) -> None:
    """The 13 classes drawn in a strip under the bars, aligned with them."""
    from topokit.motifs.classes import draw_motif

    height = 0.22
    gax = ax.inset_axes([0, -0.1 - height, 1, height])
    gax.set_xlim(ax.get_xlim())
    gax.set_ylim(0, 1)
    gax.axis("off")
    fig_w, fig_h = ax.figure.get_size_inches()
    pos = ax.get_position()
    x_unit = fig_w * pos.width / np.diff(ax.get_xlim())[0]  # inches per x unit
    y_unit = fig_h * pos.height * height  # inches per y unit of the strip
    yscale = x_unit / y_unit
    size = min(0.6, 0.75 / (1.05 * yscale))  # glyph height (with its nodes) stays inside the strip
    for m in MOTIFS:
        draw_motif(gax, m, center=(m.number, 0.5), size=size, color="tab:red" if m.number in marked else "0.25",
                   yscale=yscale)


def p_values(observed: np.ndarray, null_counts: np.ndarray, convention: str = "fraction") -> np.ndarray:
    """P per class: the share of nulls with count >= observed (see the module docstring for conventions)."""
    check_choice("p convention", convention, P_CONVENTIONS)
    at_least = (null_counts >= observed[None, :]).sum(axis=0)
    nulls = null_counts.shape[0]
    return at_least / nulls if convention == "fraction" else (at_least + 1) / (nulls + 1)


def motif_profile(graph, nulls: int = 1000, null_model: str = "erdos_renyi", *, swaps_per_edge: float = 10,
                  accepted_per_edge: float = 5, seed=0, p_convention: str = "fraction",
                  progress: bool = False) -> MotifProfile:
    """Census of ``graph`` (anything :func:`~topokit.as_graph` reads) against ``nulls`` null graphs of ``null_model`` (see :mod:`topokit.nulls`).

    Switch nulls run until each has ``accepted_per_edge`` accepted switches per edge (and at least
    ``swaps_per_edge`` proposed; :mod:`topokit.nulls`); ``profile.mixing`` reports what they reached.
    Self-loops and weights are ignored. ``seed``: a whole number >= 0 (default 0) or a numpy Generator; the same number gives
    the same profile, bit for bit.
    """
    from tqdm import tqdm

    check_choice("null model", null_model, NULL_MODELS)
    check_choice("p convention", p_convention, P_CONVENTIONS)
    graph = as_graph(graph)
    adj = binary_adjacency(graph)
    observed = census_counts(adj, include_disconnected=False)[0, list(CONNECTED)]
    total = observed.sum()
    if total == 0:
        raise ConstraintError(f"{graph!r} has no connected triad (no two edges share a node): there is no motif to score")
    rng = as_rng(seed)
    rows, batches = [], []
    with tqdm(total=nulls if isinstance(nulls, (int, np.integer)) else 0, desc=f"{null_model} nulls",
              disable=not progress, leave=False) as bar:
        try:
            for batch in null_batches(adj, nulls, null_model, swaps_per_edge, rng, bar, accepted_per_edge):
                rows.append(census_counts(batch.adjacency, include_disconnected=False)[:, list(CONNECTED)])
                batches.append(dataclasses.replace(batch, adjacency=None))  # the adjacencies can go
        except ConstraintError as exc:
            raise ConstraintError(f"{graph.name or 'graph'}: {exc}") from None
    null_counts = np.concatenate(rows)
    mean, std = null_counts.mean(axis=0), null_counts.std(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        z = np.where(std > 0, (observed - mean) / np.where(std > 0, std, 1), np.nan)
    p = p_values(observed, null_counts, p_convention)
    frequency = observed / total
    m = int(adj.sum())
    return MotifProfile(
        name=graph.name, counts=observed, frequency=frequency, null_counts=null_counts, null_mean=mean,
        null_std=std, z=z, p=p, credible_frequency=frequency * (1 - p), null_model=null_model,
        swaps_per_edge=float(swaps_per_edge), p_convention=p_convention,
        seed=seed if isinstance(seed, (int, np.integer)) else None, n_nodes=graph.n_nodes, n_edges=m,
        mixing=Mixing.of(batches, null_model, m, accepted_per_edge),
    )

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
from numbers import Integral

import numpy as np

from topokit.errors import ConstraintError
from topokit.motifs.census import binary_adjacency, census_counts
from topokit.motifs.classes import CONNECTED, MOTIFS, motif_class
from topokit.nulls import NULL_PARAMETERS, Mixing, null_batches
from topokit.validation import Boolean, GraphLike, Interval, Options, Seed, as_rng, check_choice, validate_params

P_CONVENTIONS = ("fraction", "plus_one")
STATISTICS = ("count", "frequency", "null_mean", "null_std", "z", "p", "credible_frequency")
PAPER_HIGHLIGHT = (5, 9)  # the feed-forward loop and the 3-cycle, discussed in the paper


@dataclass(frozen=True, eq=False)
class MotifProfile:
    """Counts and null statistics of the 13 connected classes, in motif-number order.

    Made by :func:`motif_profile`; the arrays have one entry per motif number 1..13 (Wang et al.
    2024 [1]_, Section 3.7).

    Parameters
    ----------
    name : str
        The graph's name.
    counts : numpy.ndarray of int64, shape (13,)
        The graph's census.
    frequency : numpy.ndarray, shape (13,)
        The count over all connected triads.
    null_counts : numpy.ndarray of int64, shape (nulls, 13)
        The census of every null graph.
    null_mean, null_std : numpy.ndarray, shape (13,)
        Mean and standard deviation (ddof=0) of the null counts.
    z : numpy.ndarray, shape (13,)
        ``(count - null_mean) / null_std``, NaN where the std is 0.
    p : numpy.ndarray, shape (13,)
        Share of nulls whose count is >= the observed one (by ``p_convention``).
    credible_frequency : numpy.ndarray, shape (13,)
        ``frequency * (1 - p)``, the paper's score.
    null_model : str
        One of :data:`topokit.NULL_MODELS`.
    swaps_per_edge : float
        The least switches proposed per edge (switch models).
    p_convention : {"fraction", "plus_one"}
        How ``p`` was computed (module docstring).
    seed : int or None
        The seed, None when a Generator was passed.
    n_nodes : int
        Nodes of the graph.
    n_edges : int
        Edges between distinct nodes (self-loops are ignored).
    mixing : Mixing
        What the switch chains reached (:class:`topokit.nulls.Mixing`).

    See Also
    --------
    compare_profiles : Several profiles side by side.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.

    Examples
    --------
    >>> import topokit
    >>> from topokit.examples import feed_forward_loop
    >>> ffl = feed_forward_loop()
    >>> profile = topokit.motif_profile(ffl, nulls=200)
    >>> profile.to_frame().loc[[5, 9], ["triad", "count", "frequency"]]
          triad  count  frequency
    motif
    5      030T      1        1.0
    9      030C      0        0.0
    """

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
        """Number of null graphs."""
        return int(self.null_counts.shape[0])

    @property
    def numbers(self) -> tuple[int, ...]:
        """The motif numbers 1..13, the order of every array."""
        return tuple(m.number for m in MOTIFS)

    def to_frame(self):
        """One row per motif number: triad name, Milo ID, count, frequency, null mean/std, z, p, credible frequency.

        Returns
        -------
        pandas.DataFrame
            Indexed by ``motif`` (1..13); columns ``triad``, ``milo_id``, ``count``, ``frequency``,
            ``null_mean``, ``null_std``, ``z``, ``p``, ``credible_frequency``. ``attrs`` holds the
            name, null model, null count and p convention.
        """
        import pandas as pd

        frame = pd.DataFrame({"triad": [m.name for m in MOTIFS], "milo_id": [m.milo_id for m in MOTIFS],
                              **{s: getattr(self, "counts" if s == "count" else s) for s in STATISTICS}},
                             index=pd.Index(self.numbers, name="motif"))
        frame.attrs.update(name=self.name, null_model=self.null_model, nulls=self.nulls, p_convention=self.p_convention)
        return frame

    def to_json(self) -> str:
        """The settings and the per-motif table (not the raw null counts) as JSON; NaN becomes null.

        Returns
        -------
        str
            An indented JSON object: ``name``, ``null_model``, ``nulls``, ``p_convention``,
            ``swaps_per_edge``, ``seed``, ``n_nodes``, ``n_edges``, ``mixing`` and ``motifs`` (one
            record per row of :meth:`to_frame`).

        Examples
        --------
        >>> import json
        >>> import topokit
        >>> from topokit.examples import feed_forward_loop
        >>> ffl = feed_forward_loop()
        >>> profile = topokit.motif_profile(ffl, nulls=200)
        >>> record = json.loads(profile.to_json())
        >>> record["nulls"], record["motifs"][4]["triad"]
        (200, '030T')
        """
        import json

        frame = self.to_frame().reset_index()
        meta = {"name": self.name, "null_model": self.null_model, "nulls": self.nulls, "p_convention": self.p_convention,
                "swaps_per_edge": self.swaps_per_edge, "seed": None if self.seed is None else int(self.seed),
                "n_nodes": self.n_nodes, "n_edges": self.n_edges,
                "mixing": {k: None if isinstance(v, float) and np.isnan(v) else v
                           for k, v in dataclasses.asdict(self.mixing).items()}}
        return json.dumps({**meta, "motifs": json.loads(frame.to_json(orient="records"))}, indent=1)

    def plot(self, ax=None, what: str = "credible_frequency", highlight=PAPER_HIGHLIGHT, glyphs: bool = True):
        """Bars per motif (as Figure 3G-I: credible frequency by default), ``highlight`` motifs in red.

        The class is drawn under each bar.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw; default a new figure's axes (through pyplot).
        what : str, default "credible_frequency"
            The statistic: ``"count"``, ``"frequency"``, ``"null_mean"``, ``"null_std"``, ``"z"``,
            ``"p"`` or ``"credible_frequency"``.
        highlight : iterable of int or str, default (5, 9)
            Motifs marked in red (the feed-forward loop and the 3-cycle the paper discusses).
        glyphs : bool, default True
            Draw the classes under the bars.

        Returns
        -------
        matplotlib.axes.Axes
            The axes drawn on.

        Raises
        ------
        UnknownNameError
            If ``what`` is not a statistic.
        """
        return plot_bars([self], ax=ax, what=what, highlight=highlight, glyphs=glyphs)

    def compare(self, others, what: str = "credible_frequency") -> MotifComparison:
        """This profile side by side with ``others`` (a profile or a list of them).

        Parameters
        ----------
        others : MotifProfile or iterable of MotifProfile
            The profiles to compare with.
        what : str, default "credible_frequency"
            The statistic compared (see :meth:`plot`).

        Returns
        -------
        MotifComparison
            This profile first, then ``others``.
        """
        others = [others] if isinstance(others, MotifProfile) else list(others)
        return compare_profiles([self, *others], what=what)


@dataclass(frozen=True, eq=False)
class MotifComparison:
    """Several profiles' ``what`` statistic side by side.

    Made by :func:`compare_profiles` or :meth:`MotifProfile.compare`.

    Parameters
    ----------
    profiles : tuple of MotifProfile
        The profiles, in column order.
    what : str, default "credible_frequency"
        The statistic compared: ``"count"``, ``"frequency"``, ``"null_mean"``, ``"null_std"``,
        ``"z"``, ``"p"`` or ``"credible_frequency"``.

    Examples
    --------
    >>> import topokit
    >>> from topokit.examples import feed_forward_loop, three_cycle
    >>> ffl, cycle = feed_forward_loop(), three_cycle()
    >>> both = topokit.compare_profiles([topokit.motif_profile(g, nulls=200) for g in (ffl, cycle)], what="count")
    >>> both.to_frame().loc[[5, 9]]
           ffl  cycle
    motif
    5        1      0
    9        0      1
    """

    profiles: tuple[MotifProfile, ...]
    what: str = "credible_frequency"

    def to_frame(self):
        """Rows = motif numbers, one column per profile (named by the graph, made unique).

        Returns
        -------
        pandas.DataFrame
            Indexed by ``motif`` (1..13); a profile without a name is ``"graph <k>"``, a repeated
            name gets ``" (2)"``, ``" (3)"``, ...
        """
        import pandas as pd

        names = _unique_names([p.name or f"graph {i + 1}" for i, p in enumerate(self.profiles)])
        data = {name: getattr(p, "counts" if self.what == "count" else self.what) for name, p in zip(names, self.profiles)}
        return pd.DataFrame(data, index=pd.Index(self.profiles[0].numbers, name="motif"))

    def plot(self, ax=None, highlight=PAPER_HIGHLIGHT, glyphs: bool = True):
        """Grouped bars, one colour per graph.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw; default a new figure's axes (through pyplot).
        highlight : iterable of int or str, default (5, 9)
            Motifs marked by a red band.
        glyphs : bool, default True
            Draw the classes under the bars.

        Returns
        -------
        matplotlib.axes.Axes
            The axes drawn on.
        """
        return plot_bars(list(self.profiles), ax=ax, what=self.what, highlight=highlight, glyphs=glyphs)


def _unique_names(names):
    out, seen = [], {}
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        out.append(name if seen[name] == 1 else f"{name} ({seen[name]})")
    return out


def compare_profiles(profiles, what: str = "credible_frequency") -> MotifComparison:
    """Profiles side by side (their ``what`` statistic).

    Nothing checks that they share a null model, null count or p convention: compare like with like.

    Parameters
    ----------
    profiles : iterable of MotifProfile
        One or more profiles (:func:`motif_profile`).
    what : str, default "credible_frequency"
        The statistic: ``"count"``, ``"frequency"``, ``"null_mean"``, ``"null_std"``, ``"z"``,
        ``"p"`` or ``"credible_frequency"``.

    Returns
    -------
    MotifComparison
        The profiles in the order given; ``.to_frame()`` and ``.plot()``.

    Raises
    ------
    ConstraintError
        If ``profiles`` is empty or holds something other than a MotifProfile.
    UnknownNameError
        If ``what`` is not a statistic.

    Examples
    --------
    >>> import topokit
    >>> from topokit.examples import feed_forward_loop, three_cycle
    >>> ffl, cycle = feed_forward_loop(), three_cycle()
    >>> profiles = [topokit.motif_profile(g, nulls=200) for g in (ffl, cycle)]
    >>> topokit.compare_profiles(profiles, what="frequency").to_frame().loc[[5, 9]]
           ffl  cycle
    motif
    5      1.0    0.0
    9      0.0    1.0
    """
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


@validate_params(graph=GraphLike(), nulls=Interval(Integral, 1), seed=Seed(),
                 p_convention=Options(P_CONVENTIONS, "p convention"), progress=Boolean(), **NULL_PARAMETERS)
def motif_profile(graph, nulls: int = 1000, null_model: str = "erdos_renyi", *, swaps_per_edge: float = 10,
                  accepted_per_edge: float = 5, seed=0, p_convention: str = "fraction",
                  progress: bool = False) -> MotifProfile:
    """Census of ``graph`` against ``nulls`` null graphs of ``null_model`` (see :mod:`topokit.nulls`).

    Wang et al. 2024 [1]_, Section 3.7 and Figure 3G-I: per connected class (motif numbers 1..13,
    Milo et al. [2]_), the count and frequency in the graph, the null mean and std, ``z``, the
    share ``p`` of nulls with a count >= the observed one, and the credible frequency
    ``frequency * (1 - p)``. ``p_convention="plus_one"`` gives the Monte-Carlo p-value
    ``(#(null >= observed) + 1) / (nulls + 1)`` of North et al. [3]_, never 0.
    Switch nulls run until each has ``accepted_per_edge`` accepted switches per edge (and at least
    ``swaps_per_edge`` proposed; :mod:`topokit.nulls`); ``profile.mixing`` reports what they reached.
    Self-loops and weights are ignored.

    Parameters
    ----------
    graph : Graph or graph-like
        A directed graph with >= 3 nodes and a connected triad; anything
        :func:`~topokit.as_graph` reads.
    nulls : int, default 1000
        Number of null graphs (the paper's 1000).
    null_model : {"erdos_renyi", "degree", "degree_reciprocal"}, default "erdos_renyi"
        G(n, m) (the paper's), the in/out-degree-preserving switch chain (Maslov & Sneppen), or
        that chain also keeping every node's reciprocal pairs.
    swaps_per_edge : float, default 10
        Switch models: the least switches proposed per edge, in (0, 1000].
    accepted_per_edge : float, default 5
        Switch models: the accepted switches per edge of each kind every null must reach.
    seed : int or numpy.random.Generator, default 0
        A whole number >= 0 (the same number gives the same profile, bit for bit) or a
        :class:`numpy.random.Generator`, used as it is.
    p_convention : {"fraction", "plus_one"}, default "fraction"
        ``#(null >= observed) / nulls`` (the paper's, can be 0) or North et al.'s.
    progress : bool, default False
        Show a progress bar over the nulls.

    Returns
    -------
    MotifProfile
        The 13 classes' statistics; ``.to_frame()``, ``.plot()``, ``.compare()``.

    Raises
    ------
    InvalidGraphError
        If the graph is undirected or has fewer than 3 nodes.
    ConstraintError
        If it has no connected triad, no edge to randomise, no switch is possible (complete
        graph, or a degree sequence that admits only the graph), or ``nulls`` or a switch
        setting is out of range.
    UnknownNameError
        If ``null_model`` or ``p_convention`` is unknown.

    Warns
    -----
    UserWarning
        If a switch chain stops at its cap before the mixing criterion is met.

    See Also
    --------
    topokit.null_graphs : The null graphs themselves.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
    .. [2] Milo, R. et al. (2002). Network motifs: simple building blocks of complex networks.
       Science 298, 824-827.
    .. [3] North, B. V., Curtis, D. & Sham, P. C. (2002). A note on the calculation of empirical P
       values from Monte Carlo procedures. Am. J. Hum. Genet. 71, 439-441.

    Examples
    --------
    The feed-forward loop on 3 nodes against G(3, 3): of the 20 graphs with 3 of the 6 possible
    edges, 6 are feed-forward loops (motif 5, one per node labelling), 2 are 3-cycles (motif 9)
    and 6 each are 111U and 111D (motifs 3 and 7), so ``p`` for motif 5 is about 6/20 = 0.3 and
    its credible frequency about 1 * (1 - 0.3):

    >>> import topokit
    >>> from topokit.examples import feed_forward_loop
    >>> ffl = feed_forward_loop()
    >>> profile = topokit.motif_profile(ffl, nulls=1000, seed=0)
    >>> profile.counts
    array([0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0])
    >>> round(float(profile.p[4]), 1), round(float(profile.credible_frequency[4]), 1)
    (0.3, 0.7)
    >>> [round(float(x), 1) for x in profile.null_mean[[2, 4, 6, 8]]]  # motifs 3, 5, 7, 9: 6, 6, 6, 2 of 20
    [0.3, 0.3, 0.3, 0.1]
    """
    from tqdm import tqdm

    adj = binary_adjacency(graph)
    observed = census_counts(adj, include_disconnected=False)[0, list(CONNECTED)]
    total = observed.sum()
    if total == 0:
        raise ConstraintError(f"{graph!r} has no connected triad (no two edges share a node): there is no motif to score")
    rng = as_rng(seed)
    rows, batches = [], []
    with tqdm(total=nulls, desc=f"{null_model} nulls",
              disable=not progress, leave=False) as bar:
        try:
            for batch in null_batches(adj, nulls, null_model, swaps_per_edge, rng, bar, accepted_per_edge, census=True):
                rows.append(batch.census[:, list(CONNECTED)])
                batches.append(dataclasses.replace(batch, census=None))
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

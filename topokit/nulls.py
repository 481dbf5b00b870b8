"""Random graphs that keep chosen features of a graph: the one rewiring engine of topokit, serving
the motif nulls (:func:`topokit.motif_profile`) and NET-Rand (:func:`topokit.net_rand`), generated in
vectorised batches.

Self-loops of the input are left out (they take no part in 3-node classes; NET-Rand keeps them in
place) and the nulls have none. Weights are dropped: nulls are binary.

Models (``NULL_MODELS``):

- ``erdos_renyi`` (the paper's): uniformly random directed graphs with the same number of nodes and
  edges, G(n, m), no loops.
- ``degree``: the switch chain that keeps every in- and out-degree (Milo et al. 2002; Maslov &
  Sneppen 2002): a -> b, c -> d becomes a -> d, c -> b when that creates no loop and no multi-edge.
- ``degree_reciprocal``: also keeps every node's number of reciprocal (mutual) pairs, hence the
  total number of reciprocal pairs: single edges switch among single edges (the new pairs must be
  empty both ways, so no new mutual pair appears) and mutual pairs switch among mutual pairs
  ({a,b}, {c,d} -> {a,d}, {c,b} or {a,c}, {b,d}).

Mixing criterion of the switch models: a batch of nulls is switched until every null in it has had
at least ``accepted_per_edge`` switches *accepted* per edge of each kind (5 by default; the kinds
are single edges and, in ``degree_reciprocal``, mutual pairs, so neither stays put while the other
moves) and at least
``swaps_per_edge`` x edges proposed (10 by default), a count of successes rather than of proposals,
since a dense graph accepts few (NET-46 under ``degree_reciprocal``: about 1 in 20). A chain that
has not met it after ``MAX_SWAPS_PER_EDGE`` proposals per edge stops with a warning;
:class:`Mixing` (``MotifProfile.mixing``) reports what was reached. Switches run in rounds, vectorised over a batch of nulls: each round draws k distinct edges twice (one
per stratum of the edge list, rotated at random), pairs them, and every pair proposes its switch at
once (k ~ n^2 / 32, so proposals rarely collide). A proposal is accepted when its new edges are
absent, no other proposal of the round creates the same edge, and no other proposal creates an edge
this one removes. Under these rules a round undone by the same draw returns exactly the graph it
started from, so the chain is symmetric and its stationary distribution is uniform over the graphs
it can reach, as for the sequential switch chain (tested against exhaustive enumeration on small
graphs). In the reciprocal model each null switches either single edges or mutual pairs in a round,
chosen with probability equal to their share of the edges. As with any 2-switch chain, some degree
sequences need a 3-cycle reversal to reach every graph (Rao et al. 1996); the chain cannot do that.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np
import scipy.sparse as sp

from topokit.errors import ConstraintError
from topokit.graph import Graph
from topokit.motifs.census import binary_adjacency
from topokit.validation import Boolean, GraphLike, Interval, Options, check_choice, check_number, seeded, validate_params

NULL_MODELS = ("erdos_renyi", "degree", "degree_reciprocal")
BATCH_CELLS = 1_000_000  # batch size = this many adjacency cells (n^2 per null), at most 1000 nulls
PROPOSAL_CELLS = 32  # one switch proposed per this many adjacency cells per round (fewer collisions)
MAX_SWAPS_PER_EDGE = 1000  # a switch chain stops here (with a warning) if the mixing criterion is not met
#: The parameters every null-graph entry point declares (``null_graphs``, ``motif_profile``, ``net_rand``).
NULL_PARAMETERS = dict(null_model=Options(NULL_MODELS, "null model"),
                       swaps_per_edge=Interval(Real, 0, MAX_SWAPS_PER_EDGE, closed="right"),
                       accepted_per_edge=Interval(Real, 0))


@dataclass(frozen=True, eq=False)
class NullBatch:
    """A batch of binary null adjacencies ``(b, n, n)``, the switches each accepted (0 for G(n, m)) and
    the switches proposed per null."""

    adjacency: np.ndarray
    accepted: np.ndarray
    proposed: float = 0.0
    mixed: bool = True


@dataclass(frozen=True)
class Mixing:
    """How mixed a set of nulls is: the criterion and, per edge of the graph, the fewest and the mean
    accepted switches of a null and the mean proposed (NaN for ``erdos_renyi``, an exact sampler)."""

    criterion: str
    met: bool
    accepted_per_edge_min: float = float("nan")
    accepted_per_edge_mean: float = float("nan")
    proposed_per_edge: float = float("nan")

    @classmethod
    def of(cls, batches: list[NullBatch], null_model: str, edges: int, accepted_per_edge: float) -> Mixing:
        if null_model == "erdos_renyi":
            return cls("independent uniform draws (no chain)", True)
        accepted = np.concatenate([b.accepted for b in batches]) / edges
        proposed = sum(b.proposed * len(b.accepted) for b in batches) / len(accepted) / edges
        return cls(f">= {accepted_per_edge:g} accepted switches per edge of each kind in every null",
                   all(b.mixed for b in batches), float(accepted.min()), float(accepted.mean()), float(proposed))


def check_null_request(adj: np.ndarray, nulls: int, null_model: str, swaps_per_edge: float,
                       accepted_per_edge: float = 5) -> None:
    """Raise a ConstraintError for a request no null model can satisfy."""
    check_choice("null model", null_model, NULL_MODELS)
    check_number("nulls", nulls, low=1, integer=True)
    n, m = adj.shape[0], int(adj.sum())
    if m == 0:
        raise ConstraintError("the graph has no edges between distinct nodes: there is nothing to randomise")
    if null_model != "erdos_renyi":
        check_number("swaps_per_edge", swaps_per_edge, low=0, low_inclusive=False, high=MAX_SWAPS_PER_EDGE)
        check_number("accepted_per_edge", accepted_per_edge, low=0)
        if m == n * (n - 1):
            raise ConstraintError(f"the graph is complete ({m} edges on {n} nodes): no {null_model!r} switch is possible, "
                                  "every null would be the graph itself")


def batch_size(n_nodes: int, nulls: int) -> int:
    return int(max(1, min(nulls, 1000, BATCH_CELLS // n_nodes**2)))


def _erdos_renyi(b: int, n: int, m: int, rng: np.random.Generator) -> NullBatch:
    cells = n * (n - 1)
    off = np.flatnonzero(~np.eye(n, dtype=bool))  # the n(n-1) off-diagonal cells, row-major
    adj = np.zeros((b, n * n), dtype=bool)
    if m == cells:
        adj[:, off] = True
    else:
        pick = np.argpartition(rng.random((b, cells)), m - 1, axis=1)[:, :m]
        np.put_along_axis(adj, off[pick], True, axis=1)
    return NullBatch(adj.reshape(b, n, n), np.zeros(b, dtype=np.int64))


class _Switcher:
    """Rounds of simultaneous switches on ``b`` copies of a graph (see the module docstring)."""

    def __init__(self, adj: np.ndarray, b: int, reciprocal: bool, rng: np.random.Generator):
        self.n, self.b, self.rng, self.reciprocal = adj.shape[0], b, rng, reciprocal
        self.flat = np.tile(adj.reshape(-1), b)  # the b copies' adjacencies, flat
        self.diagonal = (np.arange(b)[:, None] * adj.size + np.arange(self.n) * (self.n + 1)).ravel()
        self.flat[self.diagonal] = True  # a loop cell counts as taken: loop-making switches fail as occupied
        self.int = np.int32 if b * adj.size < 2**31 else np.int64  # cell numbers; int32 halves memory traffic
        self.base = (np.arange(b, dtype=self.int) * adj.size)[:, None]
        self.accepted = np.zeros(b, dtype=np.int64)
        mutual = adj & adj.T if reciprocal else np.zeros_like(adj)
        lists = {"single": np.nonzero(adj & ~mutual), "mutual": np.nonzero(np.triu(mutual))}
        # per kind: first and second ends of every edge (x -> y) or mutual pair {x, y}, flat over the b copies
        self.lists = {kind: (np.tile(x, b).astype(self.int), np.tile(y, b).astype(self.int))
                      for kind, (x, y) in lists.items() if len(x) >= 2}
        edges = int(adj.sum())
        per_round = max(1, min(edges // 2, adj.size // PROPOSAL_CELLS))  # proposals per copy and round
        # each round a copy switches one kind only, chosen with probability = the kind's share of the edges
        # (a fixed schedule, so the chain stays symmetric; two kinds in one round would couple them)
        self.share = {kind: len(x) // b * (2 if kind == "mutual" else 1) / edges for kind, (x, _) in self.lists.items()}
        self.per_round = {kind: max(1, min(len(x) // b // 2, per_round)) for kind, (x, _) in self.lists.items()}
        self.expected_per_round = sum(self.share[k] * self.per_round[k] for k in self.lists)
        self.accepted_by_kind = {kind: np.zeros(b, dtype=np.int64) for kind in self.lists}

    def mixed(self, accepted_per_edge: float) -> bool:
        """Whether every copy has accepted ``accepted_per_edge`` switches per item of each kind (single
        edges; mutual pairs), so that neither kind stays put while the other moves."""
        return all(self.accepted_by_kind[k].min() >= accepted_per_edge * (len(x) // self.b)
                   for k, (x, _) in self.lists.items())

    def _cells(self, x, y, base):
        """Flat cells of x -> y and y -> x, and the conflict key: the cell (degree model) or the
        unordered pair (reciprocal model: the smaller cell, as x*n + y < y*n + x when x < y)."""
        xy = base + x * self.n + y
        if not self.reciprocal:
            return xy, None, xy
        yx = base + y * self.n + x
        return xy, yx, np.minimum(xy, yx)

    def _empty(self, xy, yx):
        """Whether the cell (reciprocal model: the pair, both ways) has no edge."""
        return ~self.flat[xy] if yx is None else ~(self.flat[xy] | self.flat[yx])

    def _positions(self, count: int, k: int, rows: np.ndarray):
        """2k distinct random slots per copy, one in each of 2k strata of the slot cycle (rotated at random),
        stratum i < k paired with stratum k + (i + r) mod k, r random: every pair of slots can meet."""
        bounds = np.arange(2 * k + 1) * count // (2 * k)
        width = np.diff(bounds).astype(self.int)
        slots = (self.rng.random((len(rows), 2 * k), dtype=np.float32) * width.astype(np.float32)).astype(self.int)
        np.minimum(slots, width - 1, out=slots)  # float32 rounding may reach the next stratum
        slots += (bounds[:-1] + self.rng.integers(0, count, (len(rows), 1))).astype(self.int)
        slots[slots >= count] -= count
        slots += (rows * count).astype(self.int)[:, None]
        second = np.concatenate([slots[:, k:], slots[:, k:]], axis=1)
        return slots[:, :k], np.take_along_axis(second, np.arange(k) + self.rng.integers(0, k, (len(rows), 1)), axis=1)

    def _proposals(self):
        """Per kind: the copies that switch it this round, their flat positions (p1, p2), and the cells
        of the two edges (or pairs) before and after each proposal."""
        every = np.arange(self.b)
        rows = {kind: every for kind in self.lists}
        if len(self.lists) == 2:  # reciprocal model with both kinds: each copy switches one kind per round
            single = self.rng.random(self.b) * sum(self.share.values()) < self.share["single"]
            rows = {"single": every[single], "mutual": every[~single]}
        for kind, (xs, ys) in self.lists.items():
            if not len(rows[kind]):
                continue
            base = self.base[rows[kind]]
            p1, p2 = self._positions(len(xs) // self.b, self.per_round[kind], rows[kind])
            a, b, c, d = xs[p1], ys[p1], xs[p2], ys[p2]
            if kind == "mutual":  # {a,b},{c,d} -> {a,c},{b,d} (flip) or {a,d},{c,b}
                flip = self.rng.random(a.shape) < 0.5
                after = (a, np.where(flip, c, d), np.where(flip, b, c), np.where(flip, d, b))
            else:  # a -> b, c -> d  becomes  a -> d, c -> b
                after = (a, d, c, b)
            old = (self._cells(a, b, base), self._cells(c, d, base))
            new = (self._cells(after[0], after[1], base), self._cells(after[2], after[3], base))
            yield kind, rows[kind], p1, p2, after, old, new

    def round(self) -> None:
        """One round: every proposal at once. A loop fails as occupied (the diagonal is marked taken); a
        no-op (shared source or target) creates one of its own removed edges and fails the hit count."""
        props = list(self._proposals())
        # the slots are distinct, so the removed edges are; what can clash is a created edge with another
        # one or with a removed one: count the created keys of every proposal, valid or not
        hits = np.bincount(np.concatenate([cells[2].ravel() for *_, new in props for cells in new]),
                           minlength=self.flat.size)
        for kind, rows, p1, p2, after, (o1, o2), (n1, n2) in props:
            ok = self._empty(n1[0], n1[1]) & self._empty(n2[0], n2[1])
            ok &= (hits[n1[2]] == 1) & (hits[n2[2]] == 1) & (hits[o1[2]] == 0) & (hits[o2[2]] == 0)
            self.accepted[rows] += ok.sum(axis=1)
            self.accepted_by_kind[kind][rows] += ok.sum(axis=1)
            idx = np.flatnonzero(ok)
            for cells, value in ((o1, False), (o2, False), (n1, True), (n2, True)):
                self.flat[cells[0].ravel()[idx]] = value
                if kind == "mutual":
                    self.flat[cells[1].ravel()[idx]] = value
            xs, ys = self.lists[kind]
            q1, q2 = p1.ravel()[idx], p2.ravel()[idx]
            xs[q1], ys[q1], xs[q2], ys[q2] = (v.ravel()[idx] for v in after)

    def adjacency(self) -> np.ndarray:
        out = self.flat.copy()
        out[self.diagonal] = False
        return out.reshape(self.b, self.n, self.n)


def _switched(adj: np.ndarray, b: int, reciprocal: bool, swaps_per_edge: float, accepted_per_edge: float,
              rng) -> NullBatch:
    """Rounds until the mixing criterion (module docstring) holds for all ``b`` nulls, or the cap."""
    switcher = _Switcher(adj, b, reciprocal, rng)
    if not switcher.lists:
        raise ConstraintError("fewer than two edges of a kind to switch: no degree-preserving null exists but the graph")
    m = int(adj.sum())
    least, most = (math.ceil(x * m / switcher.expected_per_round) for x in (swaps_per_edge, MAX_SWAPS_PER_EDGE))
    rounds = 0
    while rounds < least or (rounds < most and not switcher.mixed(accepted_per_edge)):
        switcher.round()
        rounds += 1
        if rounds == least and not switcher.accepted.any():
            break  # nothing moves: null_batches says why
    return NullBatch(switcher.adjacency(), switcher.accepted, rounds * switcher.expected_per_round,
                     switcher.mixed(accepted_per_edge))


def null_batches(adj: np.ndarray, nulls: int, null_model: str, swaps_per_edge: float = 10,
                 rng: np.random.Generator | None = None, progress=None,
                 accepted_per_edge: float = 5) -> Iterator[NullBatch]:
    """Yield batches of ``nulls`` binary null adjacencies of ``adj`` (bool, no diagonal) under ``null_model``,
    switch chains run until the mixing criterion of the module docstring holds.

    Raises ConstraintError if no switch at all is accepted in the first batch (the degree sequence
    admits essentially only this graph); warns when a batch stopped at the cap unmixed.
    """
    check_null_request(adj, nulls, null_model, swaps_per_edge, accepted_per_edge)
    rng = np.random.default_rng(rng)
    n, m = adj.shape[0], int(adj.sum())
    size, done, warned = batch_size(n, nulls), 0, False
    while done < nulls:
        b = min(size, nulls - done)
        if null_model == "erdos_renyi":
            batch = _erdos_renyi(b, n, m, rng)
        else:
            batch = _switched(adj, b, null_model == "degree_reciprocal", swaps_per_edge, accepted_per_edge, rng)
            if done == 0 and not batch.accepted.any():
                raise ConstraintError(
                    f"no {null_model!r} switch was accepted in {b} nulls x {swaps_per_edge} swaps per edge: this degree "
                    "sequence admits (essentially) only the graph itself; use null_model='erdos_renyi'")
            if not warned and not batch.mixed:
                warned = True
                warnings.warn(f"{null_model!r} nulls not mixed after {batch.proposed / m:.0f} proposed switches per "
                              f"edge: fewer than {accepted_per_edge:g} accepted per edge of some kind (single edges or "
                              "reciprocal pairs) in some null; this degree sequence admits few switches", stacklevel=3)
        done += b
        if progress is not None:
            progress.update(b)
        yield batch


@seeded
@validate_params(graph=GraphLike(), nulls=Interval(Integral, 1), progress=Boolean(), **NULL_PARAMETERS)
def null_graphs(graph, nulls: int = 1000, null_model: str = "erdos_renyi", *, swaps_per_edge: float = 10,
                accepted_per_edge: float = 5, seed=0, progress: bool = False) -> list[Graph]:
    """``nulls`` binary null graphs of ``graph`` under ``null_model`` (see the module docstring), same node names.

    ``erdos_renyi``: G(n, m), uniform over the directed loopless graphs with the graph's n nodes and
    m edges (the paper's nulls, Wang et al. 2024 [1]_, Section 3.7); ``degree``: the switch chain
    keeping every in- and out-degree (Milo et al. [2]_, Maslov & Sneppen [3]_);
    ``degree_reciprocal``: also every node's number of reciprocal pairs. Self-loops and weights of
    the graph are left out: nulls are binary and loopless. Same ``seed``, same graphs.

    Parameters
    ----------
    graph : Graph or graph-like
        A directed graph with >= 3 nodes; anything :func:`~topokit.as_graph` reads.
    nulls : int, default 1000
        Number of null graphs, >= 1.
    null_model : {"erdos_renyi", "degree", "degree_reciprocal"}, default "erdos_renyi"
        What the nulls keep (see above).
    swaps_per_edge : float, default 10
        Switch models: the least switches proposed per edge, in (0, 1000].
    accepted_per_edge : float, default 5
        Switch models: the accepted switches per edge of each kind every null must reach before
        the chain stops.
    seed : int or numpy.random.Generator, default 0
        A whole number >= 0 or a :class:`numpy.random.Generator` (used as it is).
    progress : bool, default False
        Show a progress bar.

    Returns
    -------
    list of Graph
        The nulls: weight 1 on every edge, the graph's node names and roles, named
        ``"<name> <null_model> null"``.

    Raises
    ------
    InvalidGraphError
        If the graph is undirected or has fewer than 3 nodes.
    ConstraintError
        If there is nothing to randomise (no edge, a complete graph, or a degree sequence that
        admits only the graph itself under a switch model), or a number is out of range.
    UnknownNameError
        If ``null_model`` is unknown.

    Warns
    -----
    UserWarning
        If a switch chain stops at its cap before the mixing criterion is met.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
    .. [2] Milo, R. et al. (2002). Network motifs: simple building blocks of complex networks.
       Science 298, 824-827.
    .. [3] Maslov, S. & Sneppen, K. (2002). Specificity and stability in topology of protein
       networks. Science 296, 910-913.

    Examples
    --------
    >>> import topokit
    >>> g = topokit.from_numpy([[0, 1, 1, 0], [0, 0, 1, 1], [1, 0, 0, 1], [0, 0, 0, 0]], nodes=tuple("abcd"))
    >>> nulls = topokit.null_graphs(g, nulls=20, null_model="degree", seed=0)
    >>> len(nulls), nulls[0]
    (20, Graph('degree null', 4 nodes, 6 edges, directed))
    >>> {tuple(n.adjacency.sum(axis=1).astype(int).tolist()) for n in nulls}  # every out-degree kept
    {(2, 2, 2, 0)}
    >>> {tuple(n.adjacency.sum(axis=0).astype(int).tolist()) for n in nulls}  # and every in-degree
    {(1, 1, 2, 2)}
    >>> len({n.adjacency.toarray().tobytes() for n in nulls}) > 1  # while the wiring changes
    True
    """
    from tqdm import tqdm

    adj = binary_adjacency(graph)
    out = []
    with tqdm(total=nulls, desc=f"{null_model} nulls", disable=not progress, leave=False) as bar:
        for batch in null_batches(adj, nulls, null_model, swaps_per_edge, seed, bar, accepted_per_edge):
            out.extend(Graph(sp.csr_array(a.astype(np.float64)), graph.nodes, graph.roles,
                             name=f"{graph.name} {null_model} null".strip()) for a in batch.adjacency)
    return out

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

Mixing criterion of the switch models: each null's chain runs until it has had at least
``accepted_per_edge`` switches *accepted* per edge of each kind (5 by default; the kinds are single
edges and, in ``degree_reciprocal``, mutual pairs, so neither stays put while the other moves) and
at least ``swaps_per_edge`` x edges proposed (10 by default), a count of successes rather than of
proposals, since a dense graph accepts few (NET-46 under ``degree_reciprocal``: about 1 in 20). The
criterion is checked every m proposals once the least are made (not at each acceptance, which would
favour graphs that accept often). A chain that has not met it after ``MAX_SWAPS_PER_EDGE`` proposals
per edge stops with a warning; :class:`Mixing` (``MotifProfile.mixing``) reports what was reached.

Every null is its own sequential switch chain from the graph, on its own random stream (a seed per
null drawn from the caller's generator): each step picks two distinct items of one kind uniformly
(the kind with probability equal to its share of the edges) and switches them when that creates no
loop and no multi-edge (reciprocal model: when the new pairs are empty both ways), else stays. The
proposal is symmetric, so the stationary distribution is uniform over the graphs the chain can
reach (tested against exhaustive enumeration on small graphs). The chains are compiled and run on
all cores (:mod:`topokit.motifs.kernels`); a null depends on its seed only, so the nulls are the
same bit for bit for any thread count. Asked for their triad census only (``census=True``, as
:func:`topokit.motif_profile` does), the kernels count each null from its bit rows as soon as its
chain ends, and no adjacency is made. As with any 2-switch chain, some degree sequences need a
3-cycle reversal to reach every graph (Rao et al. 1996); the chain cannot do that.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np
import scipy.sparse as sp

from topokit.errors import ConstraintError
from topokit.graph import Graph
from topokit.motifs.census import DENSE_LIMIT, binary_adjacency, census_counts, triad_table
from topokit.validation import Boolean, GraphLike, Interval, Options, check_choice, check_number, seeded, validate_params

NULL_MODELS = ("erdos_renyi", "degree", "degree_reciprocal")
BATCH_CELLS = 1_000_000  # batch size = this many adjacency cells (n^2 per null), at most 1000 nulls
BATCH_PROPOSALS = 50_000_000  # census-only switch nulls: a batch is about this many proposals (~20 per edge a null)
MAX_SWAPS_PER_EDGE = 1000  # a switch chain stops here (with a warning) if the mixing criterion is not met
#: The parameters every null-graph entry point declares (``null_graphs``, ``motif_profile``, ``net_rand``).
NULL_PARAMETERS = dict(null_model=Options(NULL_MODELS, "null model"),
                       swaps_per_edge=Interval(Real, 0, MAX_SWAPS_PER_EDGE, closed="right"),
                       accepted_per_edge=Interval(Real, 0))


@dataclass(frozen=True, eq=False)
class NullBatch:
    """A batch of binary null adjacencies ``(b, n, n)`` (None when only their census was asked for), the
    switches each accepted (0 for G(n, m)), the mean switches proposed per null, whether every null met
    the mixing criterion, and the ``(b, 16)`` triad counts of the nulls when asked for."""

    adjacency: np.ndarray | None
    accepted: np.ndarray
    proposed: float = 0.0
    mixed: bool = True
    census: np.ndarray | None = None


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


def batch_size(n_nodes: int, nulls: int, edges: int = 0, census: bool = False) -> int:
    """Nulls per batch: at most 1000 and BATCH_CELLS adjacency cells, or, for census-only switch nulls
    (no adjacency kept), about BATCH_PROPOSALS proposals."""
    per_batch = BATCH_PROPOSALS // (20 * edges) if census and edges else BATCH_CELLS // n_nodes**2
    return int(max(1, min(nulls, 1000, per_batch)))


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


def _switch_lists(adj: np.ndarray, reciprocal: bool):
    """Per kind, the items a chain switches, packed as int64 ``x << 32 | y`` in row-major order: single
    edges x -> y (all edges in the degree model) and, in the reciprocal model, mutual pairs {x, y}
    (x < y); a kind with fewer than 2 items stays put (empty)."""
    mutual = adj & adj.T if reciprocal else np.zeros_like(adj)
    items = []
    for cells in (adj & ~mutual, np.triu(mutual)):
        x, y = (v.astype(np.int64) for v in np.nonzero(cells))
        items.append(x << 32 | y if len(x) >= 2 else x[:0])
    return tuple(items)


def _switched(adj: np.ndarray, b: int, reciprocal: bool, swaps_per_edge: float, accepted_per_edge: float,
              rng, census: bool = False) -> NullBatch:
    """``b`` nulls, each a sequential switch chain on its own random stream (seeds drawn from ``rng``),
    run until the mixing criterion (module docstring) holds or the cap; compiled and spread over the
    cores (:mod:`topokit.motifs.kernels`). With ``census``, their triad counts instead of adjacencies."""
    from numba import get_num_threads

    from topokit._threads import prepare_parallel
    from topokit.motifs.kernels import switch_batch

    prepare_parallel()
    singles, mutual = _switch_lists(adj, reciprocal)
    if not len(singles) and not len(mutual):
        raise ConstraintError("fewer than two edges of a kind to switch: no degree-preserving null exists but the graph")
    m = int(adj.sum())
    # each proposal switches one kind, chosen with probability = the kind's share of the edges (a fixed
    # mixture of two symmetric chains, so uniform stays stationary)
    share_single = len(singles) / (len(singles) + 2 * len(mutual))
    least, most = (math.ceil(x * m) for x in (swaps_per_edge, MAX_SWAPS_PER_EDGE))
    seeds = rng.integers(0, 2**64, size=b, dtype=np.uint64)
    adjacency, counts, proposed, acc_s, acc_m, met = switch_batch(
        np.ascontiguousarray(adj, dtype=bool), singles, mutual, reciprocal, share_single, least, max(least, most),
        float(accepted_per_edge), seeds, triad_table(), census, get_num_threads())
    # a switch of two mutual pairs moves four edges, twice a single switch: it counts twice per edge
    return NullBatch(None if census else adjacency, acc_s + 2 * acc_m, float(proposed.mean()), bool(met.all()),
                     counts if census else None)


def null_batches(adj: np.ndarray, nulls: int, null_model: str, swaps_per_edge: float = 10,
                 rng: np.random.Generator | None = None, progress=None,
                 accepted_per_edge: float = 5, census: bool = False) -> Iterator[NullBatch]:
    """Yield batches of ``nulls`` binary null adjacencies of ``adj`` (bool, no diagonal) under ``null_model``,
    switch chains run until the mixing criterion of the module docstring holds; with ``census``, the
    nulls' triad counts (``NullBatch.census``) instead of their adjacencies (the same nulls).

    Raises ConstraintError if no switch at all is accepted in the first batch (the degree sequence
    admits essentially only this graph); warns when a batch stopped at the cap unmixed.
    """
    check_null_request(adj, nulls, null_model, swaps_per_edge, accepted_per_edge)
    rng = np.random.default_rng(rng)
    n, m = adj.shape[0], int(adj.sum())
    in_chains = census and null_model != "erdos_renyi" and n <= DENSE_LIMIT  # counted by the chain kernels
    size, done, warned = batch_size(n, nulls, m, in_chains), 0, False
    while done < nulls:
        b = min(size, nulls - done)
        if null_model == "erdos_renyi":
            batch = _erdos_renyi(b, n, m, rng)
        else:
            batch = _switched(adj, b, null_model == "degree_reciprocal", swaps_per_edge, accepted_per_edge, rng, in_chains)
            if done == 0 and not batch.accepted.any():
                raise ConstraintError(
                    f"no {null_model!r} switch was accepted in {b} nulls x {swaps_per_edge} swaps per edge: this degree "
                    "sequence admits (essentially) only the graph itself; use null_model='erdos_renyi'")
            if not warned and not batch.mixed:
                warned = True
                warnings.warn(f"{null_model!r} nulls not mixed after {batch.proposed / m:.0f} proposed switches per "
                              f"edge: fewer than {accepted_per_edge:g} accepted per edge of some kind (single edges or "
                              "reciprocal pairs) in some null; this degree sequence admits few switches", stacklevel=3)
        if census and batch.census is None:
            batch = dataclasses.replace(batch, adjacency=None, census=census_counts(batch.adjacency))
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

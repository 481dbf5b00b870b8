"""The Allen mouse mesoscale connectome (Oh et al. 2014, Nature 508:207), shipped in the package.

Rows are source (injection) regions, columns targets; strengths are the paper's linear-model
normalized connection strengths, with a p-value per cell. Which cells count as edges is explicit:
``edge_rule="nonzero"`` (every non-zero cell, as Wang et al. 2024 did; density ~37%),
``"pvalue"`` (p < alpha, as Oh et al. 2014 did), or ``"weight"`` (strength >= min_weight).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib.resources import files
from numbers import Real

import numpy as np
import pandas as pd

from topokit.errors import ConstraintError, UnknownNameError
from topokit.graph import ROLES, Graph
from topokit.validation import Boolean, InstanceOf, Interval, Options, validate_params

from atlas.roles import default_role

HEMISPHERES = ("ipsi", "contra", "both")
EDGE_RULES = ("nonzero", "pvalue", "weight")
DATA = files("atlas") / "data"


@lru_cache(maxsize=1)
def _arrays() -> dict[str, np.ndarray]:
    with (DATA / "oh2014_connectome.npz").open("rb") as fh, np.load(fh, allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


@lru_cache(maxsize=1)
def _region_table() -> pd.DataFrame:
    with (DATA / "regions_213.csv").open("r") as fh:
        return pd.read_csv(fh, keep_default_na=False, na_values=[""])


def regions(roles: dict[str, str] | None = None, role_rule=default_role) -> pd.DataFrame:
    """Return the table of the 213 Oh et al. 2014 regions, in matrix order.

    One row per region: acronym, Allen structure id, name, major division, colours, right/left
    centroids (CCF um), CCF mesh id and role. Roles come from ``role_rule(acronym, division)``
    (default: the rule of :mod:`atlas.roles`), then ``roles`` overrides single regions.

    Parameters
    ----------
    roles : dict of {str: str}, optional
        ``{acronym: role}`` overrides applied after ``role_rule``; a role is one of ``sensory``,
        ``memory``, ``motor`` or ``other``. Default: no overrides.
    role_rule : callable, default atlas.roles.default_role
        ``role_rule(acronym, division) -> role``, applied to every region first.

    Returns
    -------
    pandas.DataFrame
        213 rows in the order of the connectome matrix; columns include ``acronym``,
        ``structure_id``, ``name``, ``division``, ``division_name``, ``color_hex``, the centroids
        ``ap_um_right`` ... ``ml_um_left``, ``mesh_id`` and ``role``.

    Raises
    ------
    topokit.errors.UnknownNameError
        An acronym in ``roles`` that is not one of the 213, or a role that is not one of
        :data:`topokit.ROLES` (the message names the closest known ones).

    References
    ----------
    .. [1] Oh, S. W. et al. (2014). A mesoscale connectome of the mouse brain. Nature 508,
       207-214. https://doi.org/10.1038/nature13186

    Examples
    --------
    >>> from atlas import regions
    >>> table = regions()
    >>> len(table)
    213
    >>> table.set_index("acronym").loc["MOp", ["name", "division", "role"]].tolist()
    ['Primary motor area', 'Isocortex', 'motor']
    >>> table.role.value_counts().to_dict()
    {'other': 120, 'sensory': 48, 'memory': 34, 'motor': 11}
    >>> regions(roles={"CL": "other"}).set_index("acronym").role["CL"]
    'other'
    """
    table = _region_table().copy()
    table["role"] = [role_rule(a, d) for a, d in zip(table.acronym, table.division)]
    for acronym, role in (roles or {}).items():
        table.loc[table.acronym == resolve_acronyms([acronym])[0], "role"] = role
    unknown = sorted(set(table.role) - set(ROLES))
    if unknown:
        raise UnknownNameError("role", unknown[0], ROLES)
    return table


@lru_cache(maxsize=1)
def _known_acronyms() -> tuple[list[str], frozenset[str]]:
    known = list(_region_table().acronym)
    return known, frozenset(known)


def resolve_acronyms(acronyms) -> list[str]:
    """Check region acronyms against the 213 regions of the shipped connectome.

    Acronyms are case-sensitive, as in the Allen ontology (``MOp``, not ``MOP``).

    Parameters
    ----------
    acronyms : str or iterable of str
        One acronym or several.

    Returns
    -------
    list of str
        The acronyms, in the given order (a single string gives a one-element list).

    Raises
    ------
    topokit.errors.UnknownNameError
        An acronym that is not one of the 213; the message names the closest known ones.

    Examples
    --------
    >>> from atlas import resolve_acronyms
    >>> resolve_acronyms("MOp")
    ['MOp']
    >>> resolve_acronyms(["SSp-bfd", "VISp"])
    ['SSp-bfd', 'VISp']
    >>> resolve_acronyms(["MOP"])
    Traceback (most recent call last):
    ...
    topokit.errors.UnknownNameError: unknown region acronym 'MOP'; did you mean 'MOp', ...?
    (213 region acronyms are known)
    """
    known, known_set = _known_acronyms()
    if isinstance(acronyms, str):
        acronyms = [acronyms]
    out = []
    for a in acronyms:
        if a not in known_set:
            raise UnknownNameError("region acronym", a, known)
        out.append(a)
    return out


@dataclass(frozen=True, eq=False)
class Connectome:
    """A connectome graph with its region table and the p-value of every cell.

    Made by :func:`load_connectome` (or :meth:`subgraph`); frozen.

    Parameters
    ----------
    graph : topokit.Graph
        Weighted directed graph whose nodes are region acronyms (``<acronym>_L`` for the left
        targets of ``hemisphere="both"``) and carry their roles; rows are sources.
    regions : pandas.DataFrame
        The source regions' table (:func:`regions`), one row per source in matrix order.
    pvalues : numpy.ndarray
        ``(sources, targets)`` p-values of the linear model's strengths (213 x 426 for ``both``);
        NaN where the strength is 0.
    hemisphere : {'ipsi', 'contra', 'both'}
        Which targets the graph covers (see :func:`load_connectome`).
    edge_rule : {'nonzero', 'pvalue', 'weight'}
        Which cells became edges.

    See Also
    --------
    load_connectome : Build one from the shipped data.

    References
    ----------
    .. [1] Oh, S. W. et al. (2014). A mesoscale connectome of the mouse brain. Nature 508,
       207-214. https://doi.org/10.1038/nature13186

    Examples
    --------
    >>> from atlas import load_connectome
    >>> connectome = load_connectome()
    >>> connectome
    Connectome(ipsi, edge_rule='nonzero', Graph('oh2014-ipsi-nonzero', 213 nodes, 16954 edges, directed))
    >>> connectome.pvalues.shape, len(connectome.regions)
    ((213, 213), 213)
    """

    graph: Graph
    regions: pd.DataFrame
    pvalues: np.ndarray  # sources x targets (213 x 426 for "both"); NaN where the strength is 0
    hemisphere: str
    edge_rule: str

    def subgraph(self, acronyms) -> Connectome:
        """Return the node-induced sub-connectome on some regions, in the given order.

        Every edge among the chosen regions is kept with its weight and p-value. For
        ``hemisphere="both"`` the nodes are the regions followed by their left copies
        ``<acronym>_L``.

        Parameters
        ----------
        acronyms : str or iterable of str
            Region acronyms of the 213 (checked by :func:`resolve_acronyms`).

        Returns
        -------
        Connectome
            The sub-connectome, same hemisphere and edge rule.

        Raises
        ------
        topokit.errors.UnknownNameError
            An acronym that is not one of the 213.

        Examples
        --------
        >>> from atlas import load_connectome
        >>> sub = load_connectome().subgraph(["MOp", "MOs", "SSp-bfd"])
        >>> sub.graph.nodes, sub.graph.n_edges
        (('MOp', 'MOs', 'SSp-bfd'), 9)
        >>> load_connectome("both").subgraph(["MOp", "MOs"]).graph.nodes
        ('MOp', 'MOs', 'MOp_L', 'MOs_L')
        """
        acronyms = resolve_acronyms(acronyms)
        idx = self.graph.indices(acronyms)
        cols, nodes = idx, list(acronyms)
        if self.hemisphere == "both":
            cols = np.r_[idx, idx + len(self.regions)]
            nodes += [a + "_L" for a in acronyms]
        table = self.regions.set_index("acronym", drop=False).loc[acronyms].reset_index(drop=True)
        return Connectome(self.graph.subgraph(nodes), table, self.pvalues[np.ix_(idx, cols)],
                          self.hemisphere, self.edge_rule)

    def to_frame(self) -> pd.DataFrame:
        """Return the edge list as a table.

        Returns
        -------
        pandas.DataFrame
            One row per edge, in the graph's edge order (by source, then target), with columns
            ``source``, ``target``, ``weight``, ``p_value``, ``source_role`` and ``target_role``.

        Examples
        --------
        >>> from atlas import load_connectome
        >>> edges = load_connectome().subgraph(["MOp", "SSp-bfd"]).to_frame()
        >>> edges[["source", "target", "source_role", "target_role"]]
            source   target source_role target_role
        0      MOp      MOp       motor       motor
        1      MOp  SSp-bfd       motor     sensory
        2  SSp-bfd      MOp     sensory       motor
        3  SSp-bfd  SSp-bfd     sensory     sensory
        >>> round(float(edges.weight[1]), 3)
        0.305
        """
        src, dst, w = self.graph.edges()
        nodes = np.array(self.graph.nodes)
        roles = np.array(self.graph.roles) if self.graph.roles is not None else np.full(len(nodes), None)
        return pd.DataFrame({"source": nodes[src], "target": nodes[dst], "weight": w,
                             "p_value": self.pvalues[src, dst], "source_role": roles[src],
                             "target_role": roles[dst]})

    def __repr__(self) -> str:
        return f"Connectome({self.hemisphere}, edge_rule={self.edge_rule!r}, {self.graph!r})"


@validate_params(hemisphere=Options(HEMISPHERES, "hemisphere"), edge_rule=Options(EDGE_RULES, "edge rule"),
                 alpha=Interval(Real, 0, 1, closed="right"), min_weight=Interval(Real, 0, none_ok=True),
                 self_loops=Boolean(), roles=InstanceOf(dict, "a dict {acronym: role}", none_ok=True))
def load_connectome(hemisphere: str = "ipsi", edge_rule: str = "nonzero", *, alpha: float = 0.05,
                    min_weight: float | None = None, self_loops: bool = True,
                    roles: dict[str, str] | None = None, role_rule=default_role) -> Connectome:
    """Load the shipped Oh et al. 2014 connectome as a :class:`Connectome`.

    Cell ``(i, j)`` is the normalized connection strength from source region ``i`` (injections in the
    right hemisphere) to target ``j`` of Oh et al.'s linear model. Which cells become edges is the
    ``edge_rule``: every non-zero cell (as Wang et al. 2024 did; ipsilateral density 37%), the
    cells with p < ``alpha`` (as Oh et al. 2014 did) or those of strength >= ``min_weight``.

    Parameters
    ----------
    hemisphere : {'ipsi', 'contra', 'both'}, default 'ipsi'
        ``ipsi``: 213 x 213, right -> right; ``contra``: right -> left; ``both``: a 426-node graph
        whose nodes are ``ACAd`` (right) and ``ACAd_L`` (left), the left nodes without out-edges
        since all injections were in the right hemisphere.
    edge_rule : {'nonzero', 'pvalue', 'weight'}, default 'nonzero'
        Which cells count as edges (see above).
    alpha : float, default 0.05
        Significance level of ``edge_rule="pvalue"``, in (0, 1].
    min_weight : float, optional
        Strength threshold of ``edge_rule="weight"`` (required there, unused otherwise).
    self_loops : bool, default True
        Keep the diagonal cells (a region's projection into itself, around the injection site).
    roles : dict of {str: str}, optional
        ``{acronym: role}`` overrides of single regions, as in :func:`regions`.
    role_rule : callable, default atlas.roles.default_role
        ``role_rule(acronym, division) -> role``, as in :func:`regions`.

    Returns
    -------
    Connectome
        The graph (nodes = acronyms, with roles), the region table and the p-values.

    Raises
    ------
    topokit.errors.UnknownNameError
        An unknown ``hemisphere``, ``edge_rule``, acronym or role.
    topokit.errors.ConstraintError
        ``edge_rule="weight"`` without ``min_weight``, or ``alpha`` outside (0, 1].

    See Also
    --------
    summarize : Edge counts and densities under every rule.

    References
    ----------
    .. [1] Oh, S. W. et al. (2014). A mesoscale connectome of the mouse brain. Nature 508,
       207-214. https://doi.org/10.1038/nature13186
    .. [2] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
       https://doi.org/10.3389/fnins.2024.1325062

    Examples
    --------
    >>> from atlas import load_connectome
    >>> graph = load_connectome().graph
    >>> graph.n_nodes, graph.n_edges, round(graph.density, 3)
    (213, 16954, 0.374)
    >>> graph.role_of("MOp")
    'motor'
    >>> load_connectome("ipsi", "pvalue").graph.n_edges
    3123
    >>> load_connectome("ipsi", "weight", min_weight=0.1).graph.n_edges
    2938
    >>> load_connectome("both").graph.n_nodes
    426
    >>> load_connectome("ipsi", "weight")
    Traceback (most recent call last):
    ...
    topokit.errors.ConstraintError: edge_rule='weight' needs min_weight=<strength threshold>
    """
    if edge_rule == "weight" and min_weight is None:
        raise ConstraintError("edge_rule='weight' needs min_weight=<strength threshold>")
    arr = _arrays()
    table = regions(roles, role_rule)
    n = len(table)
    if hemisphere == "both":
        w = np.zeros((2 * n, 2 * n))
        w[:n, :n], w[:n, n:] = arr["W_ipsi"], arr["W_contra"]
        p = np.hstack([arr["P_ipsi"], arr["P_contra"]])
        nodes = [*table.acronym, *(a + "_L" for a in table.acronym)]
        node_roles = [*table.role, *table.role]
    else:
        w, p = arr[f"W_{hemisphere}"].copy(), arr[f"P_{hemisphere}"]
        nodes, node_roles = list(table.acronym), list(table.role)
    if edge_rule == "pvalue":
        pad = np.zeros_like(w, dtype=bool)
        pad[:n, : p.shape[1]] = np.nan_to_num(p, nan=np.inf) < alpha
        w = np.where(pad, w, 0.0)
    elif edge_rule == "weight":
        w = np.where(w >= min_weight, w, 0.0)
    if not self_loops:
        np.fill_diagonal(w, 0.0)
    graph = Graph(w, nodes=tuple(nodes), roles=tuple(node_roles), name=f"oh2014-{hemisphere}-{edge_rule}")
    return Connectome(graph, table, p, hemisphere, edge_rule)

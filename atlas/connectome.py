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

import numpy as np
import pandas as pd

from atlas.roles import default_role
from topokit.errors import ConstraintError, UnknownNameError
from topokit.graph import ROLES, Graph
from topokit.validation import check_choice, check_number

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
    """The 213 regions in matrix order: acronym, structure id, name, division, colours,
    right/left centroids (um), CCF mesh id and role.

    Roles come from ``role_rule(acronym, division)`` (default: the rule of :mod:`atlas.roles`),
    then ``roles`` (``{acronym: role}``) overrides single regions.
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
    """Check region acronyms (a list, or one string) against the 213; an unknown one raises with the
    closest names."""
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
    """A connectome graph (nodes = region acronyms, with roles) plus its region table and p-values."""

    graph: Graph
    regions: pd.DataFrame
    pvalues: np.ndarray  # sources x targets (213 x 426 for "both"); NaN where the strength is 0
    hemisphere: str
    edge_rule: str

    def subgraph(self, acronyms) -> Connectome:
        """The node-induced sub-connectome on these regions, in the given order (for
        ``hemisphere="both"``: the regions and their left copies ``<acronym>_L``)."""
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
        """One row per edge: source, target, weight, p-value and the two roles."""
        src, dst, w = self.graph.edges()
        nodes = np.array(self.graph.nodes)
        roles = np.array(self.graph.roles) if self.graph.roles is not None else np.full(len(nodes), None)
        return pd.DataFrame({"source": nodes[src], "target": nodes[dst], "weight": w,
                             "p_value": self.pvalues[src, dst], "source_role": roles[src],
                             "target_role": roles[dst]})

    def __repr__(self) -> str:
        return f"Connectome({self.hemisphere}, edge_rule={self.edge_rule!r}, {self.graph!r})"


def load_connectome(hemisphere: str = "ipsi", edge_rule: str = "nonzero", *, alpha: float = 0.05,
                    min_weight: float | None = None, self_loops: bool = True,
                    roles: dict[str, str] | None = None, role_rule=default_role) -> Connectome:
    """Load the shipped Oh 2014 connectome as a :class:`Connectome`.

    ``hemisphere``: ``ipsi`` (213 x 213, right -> right), ``contra`` (right -> left) or ``both``
    (a 426-node graph whose nodes are ``ACAd`` (right) and ``ACAd_L`` (left); the left nodes have no
    out-edges since all injections were in the right hemisphere). ``roles`` and ``role_rule`` set the
    node roles as in :func:`regions`.
    """
    check_choice("hemisphere", hemisphere, HEMISPHERES)
    check_choice("edge rule", edge_rule, EDGE_RULES)
    if edge_rule == "weight" and min_weight is None:
        raise ConstraintError("edge_rule='weight' needs min_weight=<strength threshold>")
    if edge_rule == "pvalue":
        check_number("alpha", alpha, low=0, high=1, low_inclusive=False)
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

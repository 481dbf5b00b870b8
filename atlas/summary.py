"""A summary of the shipped connectome (what ``topokit info`` prints): regions per division and
role, edges and density under each edge rule for both hemispheres, and the strongest connections."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pandas as pd

from topokit.graph import ROLES
from topokit.validation import check_number

from atlas.connectome import load_connectome, regions


@dataclass(frozen=True, eq=False)
class ConnectomeSummary:
    """A summary of the shipped connectome, as made by :func:`summarize`.

    Frozen; :meth:`to_text` is what ``topokit info`` prints, :meth:`to_json` what
    ``topokit info --json`` writes.

    Parameters
    ----------
    regions : pandas.DataFrame
        Major division x role counts of the 213 regions, indexed by division, with the division's
        ``name``, one column per role, a ``total`` column and a ``total`` row.
    edge_rules : pandas.DataFrame
        One row per edge rule (``edge rule`` label) with ``ipsi_edges``, ``ipsi_density``,
        ``contra_edges`` and ``contra_density`` (densities over all 213 x 213 cells, diagonal
        included).
    strongest : pandas.DataFrame
        The heaviest connections of either hemisphere, heaviest first: ``source``, ``target``,
        ``hemisphere``, ``weight``, ``p_value`` and ``roles`` (``"<source role> -> <target role>"``).

    References
    ----------
    .. [1] Oh, S. W. et al. (2014). A mesoscale connectome of the mouse brain. Nature 508,
       207-214. https://doi.org/10.1038/nature13186

    Examples
    --------
    >>> import json
    >>> from atlas import summarize
    >>> summary = summarize(top=3)
    >>> summary.to_text().splitlines()[0]
    'Oh et al. 2014 mouse mesoscale connectome (Allen CCF v3): 213 regions, rows = sources
    (injections, right hemisphere), columns = targets (ipsi = right, contra = left).'
    >>> sorted(json.loads(summary.to_json()))
    ['edge_rules', 'regions', 'strongest']
    """

    regions: pd.DataFrame
    edge_rules: pd.DataFrame
    strongest: pd.DataFrame

    def to_json(self) -> str:
        """Return the three tables as one JSON document.

        Returns
        -------
        str
            A JSON object with ``regions`` (``{division: {column: value}}``), ``edge_rules`` and
            ``strongest`` (lists of row records), indented by 2.
        """
        return json.dumps({
            "regions": self.regions.to_dict(orient="index"),
            "edge_rules": self.edge_rules.to_dict(orient="records"),
            "strongest": self.strongest.to_dict(orient="records"),
        }, indent=2)

    def to_text(self) -> str:
        """Return the summary as plain text, the way ``topokit info`` prints it.

        Returns
        -------
        str
            A heading line, the division x role table, the edge rules with densities in percent and
            the strongest connections, separated by blank lines.
        """
        n = int(self.regions.loc["total", "total"])
        rules = self.edge_rules.copy()
        for side in ("ipsi", "contra"):
            rules[f"{side}_density"] = rules[f"{side}_density"].map("{:.1%}".format)
        strongest = self.strongest.copy()
        strongest["weight"] = strongest.weight.map("{:.3f}".format)
        strongest["p_value"] = strongest.p_value.map("{:.2g}".format)
        return "\n\n".join([
            f"Oh et al. 2014 mouse mesoscale connectome (Allen CCF v3): {n} regions, rows = sources "
            "(injections, right hemisphere), columns = targets (ipsi = right, contra = left).",
            "Regions per major division and role (rule: atlas.roles):\n" + self.regions.to_string(),
            "Edges and density (edges / 213^2 cells) under each edge rule:\n" + rules.to_string(index=False),
            f"Strongest {len(strongest)} connections:\n" + strongest.to_string(index=False),
        ])


def summarize(alpha: float = 0.05, min_weights=(0.01, 0.1, 1.0), top: int = 10, self_loops: bool = False,
              roles: dict[str, str] | None = None) -> ConnectomeSummary:
    """Summarise the shipped connectome: regions per division and role, edges per rule, strongest links.

    The edge rules are those of :func:`~atlas.connectome.load_connectome`: all non-zero cells, p <
    ``alpha`` and one weight threshold per entry of ``min_weights``, each counted for the ipsi- and
    the contralateral matrix.

    Parameters
    ----------
    alpha : float, default 0.05
        Significance level of the p-value rule, in (0, 1].
    min_weights : sequence of float, default (0.01, 0.1, 1.0)
        Strength thresholds, one weight rule each.
    top : int, default 10
        How many of the strongest connections to list (>= 0).
    self_loops : bool, default False
        Let the diagonal cells (a region into itself, around the injection site) count among the
        strongest connections.
    roles : dict of {str: str}, optional
        ``{acronym: role}`` overrides of the default role rule, as in :func:`atlas.regions`.

    Returns
    -------
    ConnectomeSummary
        The three tables (``regions``, ``edge_rules``, ``strongest``).

    Raises
    ------
    topokit.errors.ConstraintError
        ``top`` that is not a whole number >= 0, or ``alpha`` outside (0, 1].

    References
    ----------
    .. [1] Oh, S. W. et al. (2014). A mesoscale connectome of the mouse brain. Nature 508,
       207-214. https://doi.org/10.1038/nature13186

    Examples
    --------
    >>> from atlas import summarize
    >>> summary = summarize(top=3)
    >>> summary.regions.loc["total", ["sensory", "memory", "motor", "other", "total"]].tolist()
    [48, 34, 11, 120, 213]
    >>> summary.edge_rules[["edge rule", "ipsi_edges", "contra_edges"]]
                edge rule  ipsi_edges  contra_edges
    0  all non-zero cells       16954         15868
    1            p < 0.05        3123          2451
    2      weight >= 0.01        7810          4606
    3       weight >= 0.1        2938          1221
    4         weight >= 1         376           106
    >>> summary.strongest[["source", "target", "hemisphere", "roles"]]
      source target hemisphere            roles
    0    FRP     CP       ipsi  other -> memory
    1    STN    SCm       ipsi  memory -> motor
    2     AD   RSPv       ipsi   other -> other
    """
    check_number("top", top, low=0, integer=True)
    table = regions(roles)
    counts = pd.crosstab(table.division, table.role).reindex(columns=list(ROLES), fill_value=0)
    counts.insert(0, "name", table.groupby("division").division_name.first())
    counts["total"] = counts[list(ROLES)].sum(axis=1)
    totals = counts[[*ROLES, "total"]].sum().to_frame("total").T.assign(name="")
    counts = pd.concat([counts, totals[counts.columns]])
    counts.index.name, counts.columns.name = "division", None

    rules = [("nonzero", "all non-zero cells", {}), ("pvalue", f"p < {alpha:g}", {"alpha": alpha})]
    rules += [("weight", f"weight >= {w:g}", {"min_weight": w}) for w in min_weights]
    rows = []
    for rule, label, kwargs in rules:
        row = {"edge rule": label}
        for side in ("ipsi", "contra"):
            g = load_connectome(side, rule, **kwargs).graph
            row[f"{side}_edges"], row[f"{side}_density"] = g.n_edges, g.density
        rows.append(row)

    role = dict(zip(table.acronym, table.role))
    parts = []
    for side in ("ipsi", "contra"):
        c = load_connectome(side, roles=roles)
        w = c.graph.adjacency.toarray()
        if not self_loops:
            np.fill_diagonal(w, 0.0)
        flat = np.argsort(w, axis=None)[::-1][:top]
        i, j = np.unravel_index(flat, w.shape)
        parts.append(pd.DataFrame({
            "source": [c.graph.nodes[k] for k in i], "target": [c.graph.nodes[k] for k in j],
            "hemisphere": side, "weight": w[i, j], "p_value": c.pvalues[i, j],
        }))
    strongest = pd.concat(parts).sort_values("weight", ascending=False, kind="stable").head(top)
    strongest = strongest[strongest.weight > 0].reset_index(drop=True)
    strongest["roles"] = [f"{role[s]} -> {role[t]}" for s, t in zip(strongest.source, strongest.target)]
    return ConnectomeSummary(counts, pd.DataFrame(rows), strongest)

"""A summary of the shipped connectome (what ``topokit info`` prints): regions per division and
role, edges and density under each edge rule for both hemispheres, and the strongest connections."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pandas as pd

from atlas.connectome import load_connectome, regions
from topokit.graph import ROLES
from topokit.validation import check_number


@dataclass(frozen=True, eq=False)
class ConnectomeSummary:
    """``regions``: division x role counts (with totals); ``edge_rules``: one row per rule with
    ipsi/contra edge counts and densities (over all 213 x 213 cells, diagonal included);
    ``strongest``: the heaviest connections, self-loops (injection sites) left out unless asked."""

    regions: pd.DataFrame
    edge_rules: pd.DataFrame
    strongest: pd.DataFrame

    def to_json(self) -> str:
        return json.dumps({
            "regions": self.regions.to_dict(orient="index"),
            "edge_rules": self.edge_rules.to_dict(orient="records"),
            "strongest": self.strongest.to_dict(orient="records"),
        }, indent=2)

    def to_text(self) -> str:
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
    """Summarise the shipped connectome; ``alpha`` and ``min_weights`` set the p-value and weight rules,
    ``top`` the number of strongest projections listed."""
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

"""Directed 3-node motif statistics: census, null graphs, credible frequencies (Wang et al. 2024, Section 3.7).

- :mod:`~topokit.motifs.classes`: the one numbering table (motif number, MAN name, Milo ID, igraph
  isoclass, Sporns-Kötter ID) and drawings of the classes;
- :mod:`~topokit.motifs.census`: the census (``motif_census``);
- :mod:`topokit.nulls` (shared with NET-Rand): null graphs (``null_graphs``: G(n, m), degree-preserving,
  degree- and reciprocity-preserving);
- :mod:`~topokit.motifs.profile`: ``motif_profile`` -> :class:`MotifProfile` (z, P, credible frequency).
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs={
    "census": ["MotifCensus", "motif_census"],
    "classes": ["MOTIFS", "TRIADS", "MotifClass", "motif_class", "motif_classes", "plot_motif_classes"],
    "profile": ["P_CONVENTIONS", "MotifComparison", "MotifProfile", "compare_profiles", "motif_profile"],
})

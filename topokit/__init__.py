"""topokit: graph analysis and topology design for brain-inspired spiking networks.

Works on any weighted directed graph (:class:`Graph`); the Allen mouse connectome shipped in
``atlas`` is one source. Implements Wang et al. 2024 (Front. Neurosci. 18:1325062), Sections 3.2-3.7.
Public names are loaded on first use (``lazy_loader``), so ``import topokit`` costs almost nothing.
"""

import lazy_loader

__version__ = "0.1.0"

__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs={
    "controls": ["dense_like", "shuffle_weights"],
    "convert": ["as_graph", "from_igraph", "from_networkx", "from_numpy", "from_scipy", "to_igraph", "to_networkx",
                "to_numpy", "to_scipy"],
    "errors": ["ConstraintError", "EmptyGraphError", "GraphFormatError", "InvalidGraphError", "LabelMismatchError",
               "TopokitError", "UnknownNameError"],
    "examples": ["bowtie", "feed_forward_loop", "small_layered", "three_cycle", "tiny_layered", "two_triangles"],
    "graph": ["ROLES", "Graph"],
    "io": ["read_graph", "write_edge_list_csv", "write_graphml", "write_matrix_csv"],
    "layered": ["LAYERS", "LayeredGraph"],
    "linkcomm": ["LinkCommunities", "Partition", "link_communities"],
    "motifs": ["MotifProfile", "compare_profiles", "motif_census", "motif_classes", "motif_profile",
               "plot_motif_classes"],
    "netrand": ["net_rand"],
    "nulls": ["NULL_MODELS", "null_graphs"],
    "populations": ["motor_populations"],
    "roles": ["roles_from_table"],
    "selection": ["Rules", "Selection", "select"],
    "wirings": ["from_ncps"],
})

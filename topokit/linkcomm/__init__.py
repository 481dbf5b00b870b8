"""Link communities (Ahn, Bagrow & Lehmann 2010) as used by Wang et al. 2024, Sections 3.2-3.3.

``link_communities(graph)`` -> :class:`LinkCommunities` (dendrogram, D at every merge) ->
``.cut(height)`` -> :class:`Partition` (link and overlapping node communities, connectedness).
Names load on first use.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs={
    "communities": ["SETTINGS", "LinkCommunities", "link_communities"],
    "connectedness": ["community_connectedness"],
    "links": ["MODES", "LinkSet", "select_links"],
    "partition": ["Partition"],
    "similarity": ["LinkPairs", "link_similarities"],
})

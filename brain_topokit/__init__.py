"""brain_topokit: the composition root, the one package that wires ``atlas``, ``topokit`` and ``snn``.

It holds what uses all three: the ``topokit`` command line (:mod:`brain_topokit.cli`), the main
pipeline (``topokit pipeline``) and the paper's study (:mod:`brain_topokit.study`). Nothing imports it.

::

    floor 3   brain_topokit: CLI, pipeline, study          (imports atlas, snn, topokit)
    floor 2   atlas (data, presets, viewer)   snn (network, ARS, score)   (each imports topokit only)
    floor 1   topokit (graphs, link communities, motifs, select, LayeredGraph, NET-Rand)   (imports none of ours)
"""

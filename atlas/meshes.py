"""CCF v3 (2017) triangle meshes of the 213 Oh et al. 2014 regions and the whole-brain outline.

Coordinates are CCF micrometres with axes (AP, DV, ML): anterior -> posterior, dorsal -> ventral,
left -> right, midline at ML = 5700 um (Wang Q et al. 2020, Cell 181:936). Allen's meshes cover both
hemispheres. The build cuts each at the midline into a right half (ML >= 5700, the side of the
Oh 2014 injections, "ipsi") and a left half, each closed by a planar cap on the midline, so
``hemisphere="right"`` or ``"left"`` is a closed surface wherever the Allen mesh is; ``"both"`` is
the two halves together.

The shipped meshes are decimated by ``tools/build_atlas_data.py`` (quadric edge collapse,
fast-simplification); see ``mesh_table()`` for the faces kept per structure. SUBd and SUBv do not
exist in CCF 2017: both are drawn with the mesh of SUB (structure 502).
"""

from __future__ import annotations

from functools import cache, lru_cache
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from topokit.errors import UnknownNameError
from topokit.validation import check_choice

from atlas.connectome import DATA, _region_table, resolve_acronyms

if TYPE_CHECKING:  # trimesh is imported on first use: it costs 0.4 s
    import trimesh

MIDLINE_ML_UM = 5700.0
OUTLINE_ID = 997  # "root": the whole brain
MESH_HEMISPHERES = ("right", "left", "both")


@lru_cache(maxsize=1)
def _packed() -> dict[str, np.ndarray]:
    with (DATA / "ccf_meshes.npz").open("rb") as fh, np.load(fh, allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def mesh_table() -> pd.DataFrame:
    """Return one row per shipped half mesh, with its size before and after decimation.

    The 213 regions use 212 CCF structures (SUBd and SUBv share SUB's mesh); with the whole-brain
    outline (structure 997) that is 213 structures, each cut at the midline into a right and a left
    half.

    Returns
    -------
    pandas.DataFrame
        Columns ``structure_id``, ``side`` (``right`` or ``left``), ``n_vertices`` and ``n_faces``
        (shipped, decimated, midline cap included) and ``n_faces_original`` (the bilateral Allen
        mesh before decimation).

    Examples
    --------
    >>> from atlas import mesh_table
    >>> table = mesh_table()
    >>> len(table), table.structure_id.nunique()
    (426, 213)
    >>> table.side.value_counts().to_dict()
    {'right': 213, 'left': 213}
    >>> table.columns.tolist()
    ['structure_id', 'side', 'n_vertices', 'n_faces', 'n_faces_original']
    """
    p = _packed()
    return pd.DataFrame({
        "structure_id": p["structure_id"],
        "side": p["side"],
        "n_vertices": np.diff(p["vertex_start"]),
        "n_faces": np.diff(p["face_start"]),
        "n_faces_original": p["n_faces_original"],
    })


@cache
def _arrays(structure_id: int, hemisphere: str) -> tuple[np.ndarray, np.ndarray]:
    p = _packed()
    if hemisphere == "both":
        (rv, rf), (lv, lf) = _arrays(structure_id, "right"), _arrays(structure_id, "left")
        vertices, faces = np.vstack([rv, lv]), np.vstack([rf, lf + len(rv)])
    else:
        k = np.flatnonzero((p["structure_id"] == structure_id) & (p["side"] == hemisphere))
        if not len(k):
            raise UnknownNameError("mesh structure id", str(structure_id), sorted(set(map(str, p["structure_id"]))))
        k = int(k[0])
        v0, v1 = p["vertex_start"][k : k + 2]
        f0, f1 = p["face_start"][k : k + 2]
        vertices = float(p["origin_um"]) + p["vertices"][v0:v1].astype(np.float64) * float(p["quantum_um"])
        faces = p["faces"][f0:f1].astype(np.int64)
    vertices.setflags(write=False)
    faces.setflags(write=False)
    return vertices, faces


def _mesh(structure_id: int, hemisphere: str, metadata: dict) -> trimesh.Trimesh:
    import trimesh

    check_choice("mesh hemisphere", hemisphere, MESH_HEMISPHERES)
    vertices, faces = _arrays(structure_id, hemisphere)
    mesh = trimesh.Trimesh(vertices.copy(), faces.copy(), process=False)
    mesh.metadata.update(metadata, structure_id=structure_id, hemisphere=hemisphere, units="um",
                         axes=("AP", "DV", "ML"))
    return mesh


@lru_cache(maxsize=1)
def _region_meshes() -> dict[str, dict]:
    table = _region_table()
    return {a: {"mesh_id": int(m), "acronym": a, "name": n, "color_hex": c}
            for a, m, n, c in zip(table.acronym, table.mesh_id, table.name, table.color_hex)}


def region_mesh(acronym: str, hemisphere: str = "right") -> trimesh.Trimesh:
    """Return the CCF v3 triangle mesh of one of the 213 regions.

    Vertices are CCF micrometres with axes (AP, DV, ML), midline at ML = 5700 um
    (:data:`MIDLINE_ML_UM`). Each call returns a fresh copy, free to modify.

    Parameters
    ----------
    acronym : str
        One of the 213 region acronyms (SUBd and SUBv are drawn with SUB's mesh, structure 502).
    hemisphere : {'right', 'left', 'both'}, default 'right'
        ``right``: ML >= 5700, the side of the Oh 2014 injections (closed by a planar cap on the
        midline); ``left``: the mirror half; ``both``: the two halves together.

    Returns
    -------
    trimesh.Trimesh
        The mesh; ``metadata`` holds ``acronym``, ``name``, ``color_hex``, ``structure_id``,
        ``hemisphere``, ``units`` (``"um"``) and ``axes``.

    Raises
    ------
    topokit.errors.UnknownNameError
        An acronym that is not one of the 213, or an unknown ``hemisphere``.

    References
    ----------
    .. [1] Wang, Q. et al. (2020). The Allen Mouse Brain Common Coordinate Framework: a 3D
       reference atlas. Cell 181, 936-953. https://doi.org/10.1016/j.cell.2020.04.007

    Examples
    --------
    >>> from atlas import MIDLINE_ML_UM, region_mesh
    >>> mesh = region_mesh("MOp")
    >>> mesh.metadata["name"], mesh.metadata["structure_id"], mesh.metadata["hemisphere"]
    ('Primary motor area', 985, 'right')
    >>> bool(mesh.is_watertight), bool(mesh.bounds[0, 2] >= MIDLINE_ML_UM)
    (True, True)
    >>> both = region_mesh("MOp", "both")
    >>> bool(both.bounds[0, 2] < MIDLINE_ML_UM < both.bounds[1, 2])
    True
    """
    (acronym,) = resolve_acronyms([acronym])
    info = dict(_region_meshes()[acronym])
    return _mesh(info.pop("mesh_id"), hemisphere, info)


def brain_outline(hemisphere: str = "both") -> trimesh.Trimesh:
    """Return the whole-brain surface (CCF structure 997, "root") as a triangle mesh.

    Parameters
    ----------
    hemisphere : {'both', 'right', 'left'}, default 'both'
        Which half of the outline (cut at ML = 5700 um and capped, as :func:`region_mesh`).

    Returns
    -------
    trimesh.Trimesh
        The outline in CCF um (AP, DV, ML), with ``metadata`` as :func:`region_mesh`
        (``acronym`` ``"root"``).

    Raises
    ------
    topokit.errors.UnknownNameError
        An unknown ``hemisphere``.

    References
    ----------
    .. [1] Wang, Q. et al. (2020). The Allen Mouse Brain Common Coordinate Framework: a 3D
       reference atlas. Cell 181, 936-953. https://doi.org/10.1016/j.cell.2020.04.007

    Examples
    --------
    >>> from atlas import brain_outline
    >>> outline = brain_outline()
    >>> outline.metadata["acronym"], outline.metadata["structure_id"], bool(outline.is_watertight)
    ('root', 997, True)
    >>> float(brain_outline("right").bounds[0, 2])
    5700.0
    """
    return _mesh(OUTLINE_ID, hemisphere, {"acronym": "root", "name": "Whole brain", "color_hex": "B0B0B0"})

"""A closed mesh at another resolution: decimated (quadric edge collapse) or Loop-subdivided.

Scans arrive at every density, and a hole's curvature image changes with it (the fill's
triangles follow the surrounding edge length, the discrete curvature its sampling), so the
repair-time training pairs render every training mesh at several resolutions. ``ratio`` is the
target face count over the input's: below 1, pymeshlab's quadric edge collapse
(``meshing_decimation_quadric_edge_collapse``, topology and normals preserved, planar quadrics
on, a quality threshold of 0.3 against slivers); a power of 4, that many Loop subdivisions
(trimesh). The result must still be closed, manifold and one component, or the call says why.
"""
from __future__ import annotations

import numpy as np

from srcurvann.mesh import topology as topo


class ResampleError(ValueError):
    """A resampling that would not give a closed manifold single-component mesh."""


def resample(V, F, ratio: float, *, max_faces: int | None = None):
    """``(V, F)`` at ``ratio`` times its face count (module notes).

    Parameters
    ----------
    V : (n,3) float array, F : (m,3) int array
        Closed, manifold, one component.
    ratio : float
        1: unchanged; (0, 1): decimate; 4, 16, ...: subdivide.
    max_faces : int, optional
        Refuse a result with more faces.

    Returns
    -------
    V2 : (k,3) float64 array, F2 : (l,3) int64 array

    Raises
    ------
    ResampleError
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    if ratio == 1:
        return V, F
    if ratio <= 0:
        raise ResampleError(f"resolution ratio {ratio} is not positive")
    if ratio < 1:
        import pymeshlab

        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(V, F))
        ms.meshing_decimation_quadric_edge_collapse(
            targetfacenum=max(int(round(ratio * len(F))), 4), preservetopology=True,
            preservenormal=True, planarquadric=True, qualitythr=0.3, autoclean=True)
        m = ms.current_mesh()
        V2, F2 = np.asarray(m.vertex_matrix(), np.float64), np.asarray(m.face_matrix(), np.int64)
        V2, F2, _ = topo.remove_unreferenced(V2, F2)
    else:
        levels = int(round(np.log(ratio) / np.log(4)))
        if 4 ** levels != ratio:
            raise ResampleError(f"resolution ratio {ratio}: above 1 only powers of 4 (Loop "
                                f"subdivisions) are supported")
        if max_faces is not None and len(F) * ratio > max_faces:
            raise ResampleError(f"{len(F)} faces x {ratio:g} is more than {max_faces}")
        import trimesh

        V2, F2 = trimesh.remesh.subdivide_loop(V, F, iterations=levels)
        V2, F2 = np.asarray(V2, np.float64), np.asarray(F2, np.int64)
    if max_faces is not None and len(F2) > max_faces:
        raise ResampleError(f"{len(F2)} faces after resampling, more than {max_faces}")
    rep = topo.topology_report(F2, len(V2))
    if not rep.closed_manifold or rep.components != 1:
        raise ResampleError(f"resampling by {ratio:g} broke the surface ({rep.boundary_edges} "
                            f"boundary, {rep.nonmanifold_edges} non-manifold edges, "
                            f"{rep.components} components)")
    if topo.signed_volume(V2, F2) * topo.signed_volume(V, F) < 0:
        F2 = F2[:, ::-1].copy()
    return V2, F2

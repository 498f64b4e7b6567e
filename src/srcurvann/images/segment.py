"""Farthest-point geodesic Voronoi patches (paper, "Curvature images for training", first method).

``k`` seeds are chosen by farthest-point sampling in geodesic distance, each region being the
faces closer (heat-method geodesics, libigl, Crane et al. 2013) to its seed than to any other.
A face goes to the seed with the smallest mean distance over its three vertices. Regions are
split into edge-connected pieces; :func:`is_disk` tells which pieces can be parametrized as they
are (one boundary loop, Euler characteristic 1).

The paper picks seeds "with a similar methodology as for the holes" (Euclidean farthest points);
we use geodesic distance for both the seeds and the cells, so that a seed never lands across a
thin gap from another and cells follow the surface, not the ambient space.
"""
from __future__ import annotations

import numpy as np

from srcurvann.mesh import topology as topo


class HeatGeodesics:
    """Precomputed heat-method solver for one mesh; ``distance(sources)`` per call."""

    def __init__(self, V, F):
        import igl

        self._data = igl.HeatGeodesicsData()
        igl.heat_geodesics_precompute(np.ascontiguousarray(V, np.float64),
                                      np.ascontiguousarray(F, np.int64), self._data)

    def distance(self, sources):
        import igl

        d = igl.heat_geodesics_solve(self._data, np.atleast_1d(np.asarray(sources, np.int64)))
        return np.maximum(np.asarray(d, dtype=np.float64), 0.0)


def fps_patches(V, F, k: int, *, first: int, solver: HeatGeodesics | None = None):
    """Label faces by geodesic Voronoi cell of ``k`` farthest-point seeds.

    Parameters
    ----------
    V : (n,3) float array
    F : (m,3) int array
    k : int
        Seeds (the paper uses 2, 5 and 10).
    first : int
        The first seed vertex.
    solver : HeatGeodesics, optional
        Reused across several ``k`` on the same mesh.

    Returns
    -------
    seeds : (k,) int64 array
    label : (m,) int64 array, index into ``seeds``.
    """
    solver = solver or HeatGeodesics(V, F)
    seeds = np.empty(k, dtype=np.int64)
    D = np.empty((len(V), k))
    seeds[0] = first
    D[:, 0] = solver.distance(first)
    for i in range(1, k):
        seeds[i] = int(np.argmax(D[:, :i].min(1)))
        D[:, i] = solver.distance(seeds[i])
    label = np.argmin(D[F].mean(1), axis=1)                 # (m, k) -> (m,)
    return seeds, label


def is_disk(F) -> bool:
    """One boundary loop and Euler characteristic 1 (``F`` indexes a compact vertex range)."""
    F = np.asarray(F, dtype=np.int64)
    rep = topo.topology_report(F, int(F.max()) + 1)
    if rep.nonmanifold_edges or rep.nonmanifold_vertices or rep.components != 1:
        return False
    try:
        return len(topo.boundary_loops(F)) == 1 and rep.euler == 1
    except topo.LoopError:
        return False


def region_pieces(F, label):
    """Split every labelled region into edge-connected pieces.

    Returns
    -------
    pieces : list of (faces,) int64 arrays of face ids, ordered by label then first face.
    """
    pieces = []
    for lab in np.unique(label):
        faces = np.flatnonzero(label == lab)
        _, comp = topo.face_components(F[faces])
        pieces.extend(faces[comp == c] for c in range(comp.max() + 1))
    return pieces

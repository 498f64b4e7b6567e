"""Checks that a fill adds no defect: no new face crosses the surface or another new face, and the
output is manifold and consistently oriented.

**Intersections.** :class:`FaceIndex` is a k-d tree of the face centroids, built once per mesh
(scipy); a hole's check asks it for the faces near its fill (centroids within the fill's
bounding sphere plus the longest edge), so the cost is local to the hole. Each pair of a new face
and a nearby face is tested with the separating-axis theorem for triangles (the two face
normals, the nine edge cross products and, for coplanar pairs, the six in-plane edge normals),
vectorized over the pairs. Triangles that share a vertex or an edge touch by construction: each
is shrunk towards its centroid by ``SHRINK`` of its size first, so only a genuine overlap
(a fold-over, a fill through a nearby sheet) counts.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from srcurvann.mesh import topology as topo

SHRINK = 1e-6


def _shrink(T, rel: float):
    c = T.mean(1, keepdims=True)
    return c + (T - c) * (1.0 - rel)


def triangles_intersect(A, B) -> np.ndarray:
    """Whether triangles ``A[i]`` and ``B[i]`` ``(k,3,3)`` intersect (closed sets): ``(k,)`` bool,
    by the separating-axis theorem."""
    A, B = np.asarray(A, np.float64), np.asarray(B, np.float64)
    eA = np.roll(A, -1, 1) - A                                  # (k,3,3) edges
    eB = np.roll(B, -1, 1) - B
    nA, nB = np.cross(eA[:, 0], eA[:, 1]), np.cross(eB[:, 0], eB[:, 1])
    axes = [nA, nB]
    axes += [np.cross(eA[:, i], eB[:, j]) for i in range(3) for j in range(3)]
    axes += [np.cross(nA, eA[:, i]) for i in range(3)] + [np.cross(nB, eB[:, i]) for i in range(3)]
    X = np.stack(axes, 1)                                       # (k,17,3)
    scale = np.linalg.norm(X, axis=2, keepdims=True)
    ok = scale[..., 0] > 1e-30 * (np.abs(A).max() + np.abs(B).max() + 1.0) ** 2
    X = X / np.where(scale > 0, scale, 1.0)
    pa = np.einsum("kac,kvc->kav", X, A)                        # (k,17,3) projections
    pb = np.einsum("kac,kvc->kav", X, B)
    sep = (pa.max(2) < pb.min(2)) | (pb.max(2) < pa.min(2))
    return ~(sep & ok).any(1)


class FaceIndex:
    """A k-d tree of a mesh's face centroids (built once per mesh)."""

    def __init__(self, V, F):
        self.F = np.asarray(F, np.int64)
        T = np.asarray(V, np.float64)[self.F]
        self.tree = cKDTree(T.mean(1))
        self.reach = float(np.linalg.norm(T - T.mean(1, keepdims=True), axis=2).max()) \
            if len(T) else 0.0

    def near(self, T):
        """For each triangle of ``T`` ``(k,3,3)``, the indexed faces whose centroid is near enough
        to touch it (within both faces' radii): ``(i, b)`` candidate pairs, ``i`` into ``T``."""
        c = T.mean(1)
        r = np.linalg.norm(T - c[:, None], axis=2).max(1) + self.reach
        near = self.tree.query_ball_point(c, r)
        i = np.repeat(np.arange(len(T)), [len(x) for x in near])
        b = np.concatenate([np.asarray(x, np.int64) for x in near]) if len(near) else i
        return i, b


def crossing_faces(V, F, faces, index: FaceIndex) -> np.ndarray:
    """The faces of ``faces`` (ids into ``F``) that intersect a face of ``index`` (built on
    ``index.F`` at the positions ``V``) other than by a shared vertex or edge, themselves
    excepted: ``(j,)`` ids. Work local to ``faces``."""
    faces = np.asarray(faces, np.int64)
    if len(faces) == 0:
        return faces
    V = np.asarray(V, np.float64)
    i, b = index.near(V[F[faces]])
    a = faces[i]
    keep = ~(np.sort(F[a], 1) == np.sort(index.F[b], 1)).all(1)    # (itself)
    a, b = a[keep], b[keep]
    if len(a) == 0:
        return np.zeros(0, np.int64)
    TA, TB = V[F[a]], V[index.F[b]]
    boxes = (TA.min(1) <= TB.max(1)).all(1) & (TB.min(1) <= TA.max(1)).all(1)
    a, TA, TB = a[boxes], TA[boxes], TB[boxes]
    if len(a) == 0:
        return np.zeros(0, np.int64)
    hit = triangles_intersect(_shrink(TA, SHRINK), _shrink(TB, SHRINK))
    return np.unique(a[hit])


def output_checks(V, F, open_loops: int) -> dict:
    """One check of a repaired mesh: ``manifold``, ``oriented`` (consistent winding) and
    ``closed`` (no boundary but the ``open_loops`` left open on purpose), with the counts."""
    rep = topo.topology_report(F, len(V))
    loops = len(topo.boundary_loops(F)) if rep.boundary_edges and not rep.nonmanifold_edges else 0
    return {"manifold": rep.nonmanifold_edges == 0 and rep.nonmanifold_vertices == 0,
            "oriented": rep.inconsistent_edges == 0,
            "closed": loops <= open_loops,
            "open_loops": int(loops), "nonmanifold_edges": rep.nonmanifold_edges,
            "inconsistent_edges": rep.inconsistent_edges}

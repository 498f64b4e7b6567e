"""Checks that a fill adds no defect: no new face crosses the surface or another new face, and the
output is manifold and consistently oriented.

**Intersections.** :class:`FaceIndex` holds k-d trees of the face centroids by size class, built
once per mesh (scipy); a hole's check asks it for the faces near its fill (centroids within the
two faces' radii), so the cost is local to the hole. Each pair of a new face
and a nearby face is tested with the separating-axis theorem for triangles (the two face
normals, the nine edge cross products and, for coplanar pairs, the six in-plane edge normals),
vectorized over the pairs. Triangles that share a vertex or an edge touch by construction: such
a pair is shrunk towards its centroids by ``SHRINK`` of its size first, so only a genuine overlap
(a fold-over) counts; any other pair is tested as closed triangles, so a fill that touches a
nearby sheet counts as crossing it, also where the two meet at vertices of the same position
(the copies a split pinch or non-manifold edge leaves): pymeshlab's per-face test, the
independent scorer of ``benchmarks/defects.py``, counts these too, so such a hole is left open
with its reason rather than filled through the other sheet. CGAL's ``does_self_intersect``
answers for a whole mesh; here the question is which of one hole's new faces cross, against an
index built once, so the per-hole cost is that of the faces near the fill.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from srcurvann.mesh import topology as topo

SHRINK = 1e-6


def _shrink(T, rel: float):
    c = T.mean(1, keepdims=True)
    return c + (T - c) * (1.0 - rel)


def _separated(X, A, B, tiny):
    """Whether axis ``X[i]`` ``(k,3)`` separates triangles ``A[i]`` and ``B[i]``; an axis of
    (near) zero length separates nothing."""
    pa = np.einsum("kc,kvc->kv", X, A)
    pb = np.einsum("kc,kvc->kv", X, B)
    ok = np.einsum("kc,kc->k", X, X) > tiny
    return ok & ((pa.max(1) < pb.min(1)) | (pb.max(1) < pa.min(1)))


def triangles_intersect(A, B) -> np.ndarray:
    """Whether triangles ``A[i]`` and ``B[i]`` ``(k,3,3)`` intersect (closed sets): ``(k,)`` bool,
    by the separating-axis theorem: the two face normals (which separate most pairs and are tried
    first), then, for the pairs still undecided, the nine edge cross products and the six
    in-plane edge normals (coplanar pairs)."""
    A, B = np.asarray(A, np.float64), np.asarray(B, np.float64)
    hit = np.ones(len(A), bool)
    if not len(A):
        return hit
    tiny = 1e-60 * (np.abs(A).max() + np.abs(B).max() + 1.0) ** 4
    eA = np.roll(A, -1, 1) - A                                  # (k,3,3) edges
    eB = np.roll(B, -1, 1) - B
    nA, nB = np.cross(eA[:, 0], eA[:, 1]), np.cross(eB[:, 0], eB[:, 1])
    live = np.arange(len(A))
    for axis in (lambda: nA[live], lambda: nB[live]):
        sep = _separated(axis(), A[live], B[live], tiny)
        hit[live[sep]] = False
        live = live[~sep]
    more = [(lambda i=i, j=j: np.cross(eA[live, i], eB[live, j])) for i in range(3) for j in range(3)]
    more += [(lambda i=i: np.cross(nA[live], eA[live, i])) for i in range(3)]
    more += [(lambda i=i: np.cross(nB[live], eB[live, i])) for i in range(3)]
    for axis in more:
        if not len(live):
            break
        sep = _separated(axis(), A[live], B[live], tiny)
        hit[live[sep]] = False
        live = live[~sep]
    return hit


class FaceIndex:
    """k-d trees of a mesh's face centroids, one per size class (built once per mesh).

    A face can touch a query triangle only when their centroids are within the sum of their
    radii. One tree searched with the largest radius of the mesh would return, around every
    query, every face within the largest sliver's reach; faces are therefore binned by radius in
    factors of two above the median (all below it share one class), and each class is searched
    with its own largest radius: the candidates stay near each query face whatever the spread of
    face sizes.
    """

    def __init__(self, V, F):
        self.F = np.asarray(F, np.int64)
        T = np.asarray(V, np.float64)[self.F]
        self.classes = []                     # (face ids, tree, reach)
        if not len(T):
            return
        c = T.mean(1)
        rad = np.linalg.norm(T - c[:, None], axis=2).max(1)
        base = max(float(np.median(rad)), 1e-300)
        k = np.floor(np.log2(np.maximum(rad, base) / base)).astype(np.int64)
        for level in np.unique(k):
            ids = np.flatnonzero(k == level)
            self.classes.append((ids, cKDTree(c[ids]), float(rad[ids].max())))

    def near(self, T):
        """For each triangle of ``T`` ``(k,3,3)``, the indexed faces whose centroid is near enough
        to touch it (within both faces' radii): ``(i, b)`` candidate pairs, ``i`` into ``T``."""
        c = T.mean(1)
        r = np.linalg.norm(T - c[:, None], axis=2).max(1)
        I, B = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
        for ids, tree, reach in self.classes:
            near = tree.query_ball_point(c, r + reach)
            n = np.fromiter((len(x) for x in near), np.int64, len(near))
            if n.sum():
                I.append(np.repeat(np.arange(len(T)), n))
                B.append(ids[np.concatenate([np.asarray(x, np.int64) for x in near if len(x)])])
        return np.concatenate(I), np.concatenate(B)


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
    a, b, TA, TB = a[boxes], b[boxes], TA[boxes], TB[boxes]
    if len(a) == 0:
        return np.zeros(0, np.int64)
    # pairs connected through a vertex touch there by construction and are tested shrunk; the
    # others are tested as closed triangles, so touching counts (pymeshlab's test counts it):
    # a fill glued to one copy of a split pinch or edge touches the sheet at the other copy
    common = (F[a][:, :, None] == index.F[b][:, None, :]).any((1, 2))
    TA = np.where(common[:, None, None], _shrink(TA, SHRINK), TA)
    TB = np.where(common[:, None, None], _shrink(TB, SHRINK), TB)
    hit = triangles_intersect(TA, TB)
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

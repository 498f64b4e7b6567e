"""Checks that a fill adds no defect: no new face crosses the surface or another new face, and the
output is manifold and consistently oriented.

**Intersections.** :class:`FaceIndex` holds k-d trees of the face centroids by size class, built
once per mesh (scipy); a hole's check asks it for the faces near its fill (centroids within the
two faces' radii), so the cost is local to the hole. Each pair of a new face
and a nearby face is tested with the separating-axis theorem for triangles (the two face
normals, the nine edge cross products and, for coplanar pairs, each triangle's in-plane edge
normals against both face normals),
vectorized over the pairs. Triangles that share a vertex or an edge touch by construction: such
a pair is shrunk towards its centroids by ``SHRINK`` of its size first, so only a genuine overlap
(a fold-over) counts; any other pair is tested as closed triangles, so a fill that touches a
nearby sheet counts as crossing it, also where the two meet at vertices of the same position
(the copies a split pinch or non-manifold edge leaves): pymeshlab's per-face test, the
independent scorer of ``benchmarks/defects.py``, counts these too, so such a hole is left open
with its reason rather than filled through the other sheet. CGAL's ``self_intersections``
answers for a whole mesh (:func:`self_crossing_pairs`, its pairs then tested as above); for one
hole the question is which of its new faces cross, against an index built once, so the per-hole
cost is that of the faces near the fill.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from srcurvann.mesh import topology as topo

SHRINK = 1e-6
NEAREST = 24             # neighbours asked of a tree at once (more: a ball query for that face)
PIECE_RADIUS = 8.0        # query triangles are cut into pieces of at most this many median radii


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


def _first_corner_least(T):
    """Triangles ``T`` ``(k,3,3)`` with their corners rotated (the winding kept) so the
    lexicographically least corner comes first: the same triangle always gives the same
    rounded normals, however its face lists it."""
    c = np.lexsort((T[:, :, 2], T[:, :, 1], T[:, :, 0]))[:, 0]
    return T[np.arange(len(T))[:, None], (c[:, None] + np.arange(3)) % 3]


def triangles_intersect(A, B) -> np.ndarray:
    """Whether triangles ``A[i]`` and ``B[i]`` ``(k,3,3)`` intersect (closed sets): ``(k,)`` bool,
    by the separating-axis theorem: the two face normals (which separate most pairs and are tried
    first), then, for the pairs still undecided, the nine edge cross products and the in-plane
    edge normals of coplanar pairs, each triangle's edges against both normals (a sliver's own
    normal is rounding noise; the other face's is not). Any axis that separates proves the
    pair disjoint, so the extra axes only decide more pairs. The answer does not depend on
    which corner a face lists first, nor on which triangle is ``A``."""
    A, B = np.asarray(A, np.float64), np.asarray(B, np.float64)
    hit = np.ones(len(A), bool)
    if not len(A):
        return hit
    A, B = _first_corner_least(A), _first_corner_least(B)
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
    more += [(lambda i=i: np.cross(nA[live], eB[live, i])) for i in range(3)]
    more += [(lambda i=i: np.cross(nB[live], eA[live, i])) for i in range(3)]
    for axis in more:
        if not len(live):
            break
        sep = _separated(axis(), A[live], B[live], tiny)
        hit[live[sep]] = False
        live = live[~sep]
    return hit


class FaceIndex:
    """k-d trees of a mesh's face centroids, one per size class (built once per mesh), that
    faces can be removed from and added to.

    A face can touch a query triangle only when their centroids are within the sum of their
    radii. One tree searched with the largest radius of the mesh would return, around every
    query, every face within the largest sliver's reach; faces are therefore binned by radius in
    factors of two above the median (all below it share one class), and each class is searched
    with its own largest radius: the candidates stay near each query face whatever the spread of
    face sizes. :meth:`kill` removes faces and :meth:`add` indexes new faces (or faces that
    moved) in *runs* of their own, merged as a binary counter merges (a run absorbs the runs
    before it that are no larger), so a repair that edits many regions keeps one index of the
    mesh at a logarithmic number of runs and a cost proportional to what it adds.
    """

    def __init__(self, V, F):
        self.F = np.asarray(F, np.int64)
        m = len(self.F)
        self._alive = np.ones(max(m, 1), bool)
        self._version = np.zeros(max(m, 1), np.int64)
        self.n = m
        self.base = 1.0                       # the median face radius
        self.classes = self._classes(np.asarray(V, np.float64), np.arange(m), first=True)
        self.runs = []                        # (face ids, their classes)

    @property
    def alive(self):
        return self._alive[:self.n]

    @property
    def version(self):
        return self._version[:self.n]

    def _classes(self, V, ids, first: bool = False):
        """``[(face ids, tree, reach, version of each id)]`` of the faces ``ids``."""
        if not len(ids):
            return []
        T = V[self.F[ids]]
        c = T.mean(1)
        rad = np.sqrt(((T - c[:, None]) ** 2).sum(2).max(1))
        base = max(float(np.median(rad)), 1e-300)
        if first:
            self.base = base
        k = np.floor(np.log2(np.maximum(rad, base) / base)).astype(np.int64)
        out = []
        for level in np.unique(k):
            sel = np.flatnonzero(k == level)
            out.append((ids[sel], cKDTree(c[sel], balanced_tree=False, compact_nodes=False),
                        float(rad[sel].max()), self._version[ids[sel]].copy()))
        return out

    def _grow(self, m: int):
        if m > len(self._alive):
            cap = max(m, 2 * len(self._alive))
            self._alive = np.r_[self._alive, np.zeros(cap - len(self._alive), bool)]
            self._version = np.r_[self._version, np.zeros(cap - len(self._version), np.int64)]
        self._alive[self.n:m] = True
        self.n = m

    def add(self, V, F, ids=None):
        """Index the faces ``ids`` of ``F`` (default: the rows beyond the indexed ones) at the
        positions ``V``; ``F`` extends the indexed faces (same rows first). Faces indexed
        before under the same ids are replaced (a face that moved)."""
        F = np.asarray(F, np.int64)
        old = self.n
        self.F = F
        self._grow(len(F))
        ids = np.arange(old, len(F)) if ids is None else np.asarray(ids, np.int64)
        self._version[ids] += 1
        self._alive[ids] = True
        V = np.asarray(V, np.float64)
        while self.runs and len(self.runs[-1][0]) <= len(ids):
            prev = self.runs.pop()[0]
            ids = np.union1d(prev[self._alive[prev]], ids)      # (the stale copies drop out)
        self.runs.append((ids, self._classes(V, ids)))

    def kill(self, ids):
        """Remove the faces ``ids`` from the index (:meth:`revive` puts them back)."""
        self._alive[np.asarray(ids, np.int64)] = False

    def revive(self, V, ids):
        """Put back faces killed before, at the positions ``V``."""
        ids = np.asarray(ids, np.int64)
        moved = self._version[ids] > 0                 # (in a run, which may have dropped them)
        self._alive[ids[~moved]] = True
        if moved.any():
            self.add(V, self.F, ids[moved])

    def near(self, T):
        """For each triangle of ``T`` ``(k,3,3)``, the indexed live faces whose centroid is near
        enough to touch it (within both faces' radii): ``(i, b)`` candidate pairs, ``i`` into
        ``T``, each pair once. A query triangle much larger than the indexed faces (a needle
        across a hole, a cap) is cut into pieces first (:func:`pieces`), so its candidates are
        the faces near the triangle, not every face in its bounding sphere."""
        T = np.asarray(T, np.float64)
        if not len(T) or not self.classes:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        P, parent = pieces(T, PIECE_RADIUS * self.base)
        i, b = self._near(P)
        if len(P) == len(T):
            return i, b
        key = np.unique(parent[i] * len(self.F) + b)
        return key // len(self.F), key % len(self.F)

    def _near(self, T):
        c = T.mean(1)
        r = np.linalg.norm(T - c[:, None], axis=2).max(1)
        I, B = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
        for ids, tree, reach, ver in self.classes + [c for run in self.runs for c in run[1]]:
            k = min(NEAREST, tree.n)
            dist, j = tree.query(c, k=k, distance_upper_bound=float(r.max()) + reach)
            dist, j = dist.reshape(len(c), k), j.reshape(len(c), k)
            hit = dist <= (r + reach)[:, None]
            rows = np.nonzero(hit)
            ii, jj = [rows[0]], [j[rows]]
            over = np.flatnonzero(hit[:, -1]) if k < tree.n else np.zeros(0, np.int64)
            if len(over):                              # more than k near: all of them
                near = tree.query_ball_point(c[over], r[over] + reach)
                n = np.fromiter((len(x) for x in near), np.int64, len(near))
                keep = ~np.isin(rows[0], over)
                ii, jj = [rows[0][keep], np.repeat(over, n)], \
                    [j[rows][keep], np.concatenate([np.asarray(x, np.int64) for x in near])]
            ii, jj = np.concatenate(ii), np.concatenate(jj)
            ok = self.alive[ids[jj]] & (self.version[ids[jj]] == ver[jj])
            I.append(ii[ok])
            B.append(ids[jj][ok])
        return np.concatenate(I), np.concatenate(B)


def pieces(T, rmax: float):
    """Triangles ``T`` ``(k,3,3)`` cut at the midpoint of their longest edge until every piece's
    radius (largest centroid-to-corner distance) is at most ``rmax``: ``(pieces, parent)``,
    ``parent[j]`` the row of ``T`` piece ``j`` came from. A needle gives about length / rmax
    pieces, a fat triangle about area / rmax^2."""
    T = np.asarray(T, np.float64)
    parent = np.arange(len(T))
    done_T, done_p = [], []
    for _ in range(64):
        c = T.mean(1)
        big = np.linalg.norm(T - c[:, None], axis=2).max(1) > rmax
        done_T.append(T[~big])
        done_p.append(parent[~big])
        if not big.any():
            break
        T, parent = T[big], parent[big]
        e = np.linalg.norm(np.roll(T, -1, 1) - T, axis=2)       # edge j: corner j to j+1
        j = e.argmax(1)
        rows = np.arange(len(T))
        a, b, o = T[rows, j], T[rows, (j + 1) % 3], T[rows, (j + 2) % 3]
        m = (a + b) / 2
        T = np.concatenate([np.stack([a, m, o], 1), np.stack([m, b, o], 1)])
        parent = np.r_[parent, parent]
    else:
        done_T.append(T)
        done_p.append(parent)
    return np.concatenate(done_T), np.concatenate(done_p)


def crossing_pairs(V, F, faces, index: FaceIndex, *, by_position: bool = False,
                   touch: float = 0.0):
    """The pairs ``(a, b)`` of a face ``a`` of ``faces`` and a live face ``b`` of ``index``
    (``F`` is ``index.F``, at the positions ``V``) that intersect other than by a shared vertex
    or edge, ``a`` itself excepted: two ``(j,)`` arrays of face ids. With ``by_position``, two
    copies of a vertex (equal coordinates: the sheets of a split pinch or edge) count as
    shared; with ``touch`` > 0, every pair is tested shrunk by that share of its size, so faces
    that only touch (within the tolerance) do not count. Work local to ``faces``."""
    faces = np.asarray(faces, np.int64)
    none = (np.zeros(0, np.int64), np.zeros(0, np.int64))
    if len(faces) == 0:
        return none
    V = np.asarray(V, np.float64)
    Tq = V[F[faces]]
    i, b = index.near(Tq)
    keep = faces[i] != b                           # (itself; another face on the same three
    i, b = i[keep], b[keep]                        # vertices overlaps it, and counts)
    if len(i) == 0:
        return none
    ub, inv = np.unique(b, return_inverse=True)    # bounding boxes, once per face
    Tb = V[index.F[ub]]
    lo_b, hi_b = Tb.min(1)[inv], Tb.max(1)[inv]
    lo_a, hi_a = Tq.min(1)[i], Tq.max(1)[i]
    boxes = ((lo_a <= hi_b) & (lo_b <= hi_a)).all(1)
    a, b = faces[i[boxes]], b[boxes]
    if len(a) == 0:
        return none
    TA, TB = V[F[a]], V[index.F[b]]
    # pairs connected through a vertex touch there by construction and are tested shrunk; the
    # others are tested as closed triangles, so touching counts (pymeshlab's test counts it):
    # a fill glued to one copy of a split pinch or edge touches the sheet at the other copy
    common = (F[a][:, :, None] == index.F[b][:, None, :]).any((1, 2))
    if touch > 0:
        common[:] = True
    elif by_position:
        common |= (TA[:, :, None, :] == TB[:, None, :, :]).all(3).any((1, 2))
    TA = np.where(common[:, None, None], _shrink(TA, max(SHRINK, touch)), TA)
    TB = np.where(common[:, None, None], _shrink(TB, max(SHRINK, touch)), TB)
    hit = triangles_intersect(TA, TB)
    return a[hit], b[hit]


def self_crossing_pairs(V, F, touch: float):
    """The pairs ``(a, b)``, ``a < b``, of faces of the whole mesh ``(V, F)`` that cross: two
    ``(j,)`` arrays, the pairs :func:`crossing_pairs` of every face with ``touch`` > 0 finds
    (each pair shrunk by that share of its size, so faces that only touch do not cross).

    The candidates are the pairs that CGAL's exact ``self_intersections`` reports (an AABB tree
    over the faces; it counts a touch, and copies of a vertex at one position), and every pair
    of faces that share a vertex (:func:`_vertex_pairs`); the shrunk test decides them. Where a
    whole-mesh face index is slow (large faces among many small: its query cuts them into many
    pieces) this takes a fraction of a second. A mesh that CGAL cannot read as a polyhedral
    surface (non-manifold) is asked of a :class:`FaceIndex` instead."""
    import CGAL.CGAL_Polygon_mesh_processing as pmp
    from CGAL.CGAL_Kernel import Point_3
    from CGAL.CGAL_Polyhedron_3 import Polyhedron_3

    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    P = Polyhedron_3()
    pmp.polygon_soup_to_polygon_mesh([Point_3(*p) for p in V.tolist()], F.tolist(), P)
    if P.size_of_facets() != len(F) or P.size_of_vertices() != len(V):
        a, b = crossing_pairs(V, F, np.arange(len(F)), FaceIndex(V, F), touch=touch)
        return np.minimum(a, b), np.maximum(a, b)
    for i, f in enumerate(P.facets()):             # (CGAL keeps the soup's face order)
        f.set_id(i)
    out = []
    pmp.self_intersections(P, out)
    ab = np.array([(p.first.id(), p.second.id()) for p in out], np.int64).reshape(-1, 2)
    ab = np.unique(np.sort(np.r_[ab, _vertex_pairs(F)], 1), axis=0)
    rel = max(SHRINK, touch)
    hit = triangles_intersect(_shrink(V[F[ab[:, 0]]], rel), _shrink(V[F[ab[:, 1]]], rel))
    return ab[hit, 0], ab[hit, 1]


def _vertex_pairs(F):
    """Every pair of faces of ``F`` that share a vertex, ``(j,2)`` (twice where they share an
    edge; a face that repeats a vertex is not paired with itself). CGAL decides such a pair
    exactly, and a fold of two faces along their edge (a grazing seam, flat to within the
    rounding) is no intersection to it; the shrunk test counts it. Vectorized over the corners:
    the pairs of a vertex of valence ``d`` are ``d (d - 1) / 2``."""
    corner = F.reshape(-1)
    order = np.argsort(corner, kind="stable")
    v, f = corner[order], order // 3
    start = np.r_[0, np.flatnonzero(np.diff(v)) + 1]
    size = np.diff(np.r_[start, len(v)])
    rank = np.arange(len(v)) - np.repeat(start, size)          # a corner's place in its vertex
    after = np.repeat(size, size) - 1 - rank                   # corners after it at its vertex
    i = np.repeat(np.arange(len(v)), after)
    j = i + 1 + (np.arange(len(i)) - np.repeat(np.cumsum(after) - after, after))
    out = np.stack([f[i], f[j]], 1)
    return out[out[:, 0] != out[:, 1]]


def crossing_faces(V, F, faces, index: FaceIndex) -> np.ndarray:
    """The faces of ``faces`` that cross a live face of ``index`` (:func:`crossing_pairs`):
    ``(j,)`` sorted ids."""
    return np.unique(crossing_pairs(V, F, faces, index)[0])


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


def output_checks_local(F, n_vertices: int, m_kept: int, changed, loops, open_loops: int) -> dict:
    """:func:`output_checks` of a repair of a manifold, consistently oriented mesh, in work
    proportional to what the repair changed. ``F[:m_kept]`` are input faces, the rest new;
    ``changed`` the vertices of the input faces removed; ``loops`` the input's boundary loops.

    Only edges and vertices next to a change can differ from the input: an edge with both ends
    in ``R`` (the new faces' vertices and ``changed``) has all its faces among those touching
    ``R``, so its counts there are exact, and every other edge and vertex is as it was
    (manifold, consistently oriented). The loops left are the input's that ``R`` does not touch
    and those traced through ``R``.
    """
    F = np.asarray(F, np.int64)
    inR = np.zeros(n_vertices, bool)
    inR[F[m_kept:].reshape(-1)] = True
    inR[np.asarray(changed, np.int64)] = True
    sub = F[inR[F].any(1)]
    E, inv, count, order = topo.edge_index(sub)
    inner = inR[E].all(1)
    H = topo.halfedges(sub)
    twins = (count[inv] == 2) & inner[inv]
    dup = np.unique(topo.pair_keys(H[twins], n_vertices), return_counts=True)[1]
    fans = topo.vertex_fans(sub, n_vertices, inv, order)
    bad_v = int(((fans > 1) & inR).sum())
    B = H[(count[inv] == 1) & inner[inv]]
    try:
        traced = len(topo.halfedge_loops(B))
    except topo.LoopError:
        traced = len(B)                                   # (not simple: not closed either)
    kept_loops = sum(1 for lp in loops if not inR[np.asarray(lp, np.int64)].any())
    n_loops = traced + kept_loops
    nm = int(((count > 2) & inner).sum())
    inc = int((dup > 1).sum())
    return {"manifold": nm == 0 and bad_v == 0, "oriented": inc == 0,
            "closed": n_loops <= open_loops, "open_loops": int(n_loops), "nonmanifold_edges": nm,
            "inconsistent_edges": inc}


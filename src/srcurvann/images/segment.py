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


def piece_ids(F, label):
    """Edge-connected piece of every face within its label: ``(n_pieces, piece)``, pieces
    numbered by label then first face."""
    piece = np.empty(len(F), dtype=np.int64)
    n = 0
    for faces in region_pieces(F, label):
        piece[faces] = n
        n += 1
    return n, piece


def merge_small(F, label, min_faces: int, *, rounds: int = 20):
    """Relabel pieces smaller than ``min_faces`` with the neighbouring label they share the most
    edges with (segmentation slivers and ragged cut islands), a few rounds until none is left.

    Returns
    -------
    label : (m,) int64 array, a relabelled copy.
    """
    label = np.asarray(label, dtype=np.int64).copy()
    pairs, _ = topo.face_adjacency(F)
    for _ in range(rounds):
        n, piece = piece_ids(F, label)
        size = np.bincount(piece, minlength=n)
        small = size < min_faces
        if not small.any() or n == 1:
            break
        a, b = piece[pairs[:, 0]], piece[pairs[:, 1]]
        cross = a != b
        a, b = a[cross], b[cross]
        src = np.r_[a, b]
        dst = np.r_[b, a]
        keep = small[src]
        if not keep.any():
            break
        key, cnt = np.unique(np.stack([src[keep], dst[keep]], 1), axis=0, return_counts=True)
        # best neighbour per small piece: prefer large neighbours, then most shared edges
        score = cnt + (~small[key[:, 1]]) * (cnt.max() + 1)
        o = np.lexsort((-score, key[:, 0]))
        first = np.r_[True, key[o][1:, 0] != key[o][:-1, 0]]
        best = key[o][first]
        target = np.arange(n)
        target[best[:, 0]] = best[:, 1]
        piece_label = np.zeros(n, dtype=np.int64)
        piece_label[piece] = label
        label = piece_label[target[piece]]
    return label


def why_not_disk(F) -> str | None:
    """``None`` for a disk, else the reason (boundary loops, Euler characteristic, pinches)."""
    F = np.asarray(F, dtype=np.int64)
    rep = topo.topology_report(F, int(F.max()) + 1)
    if rep.nonmanifold_edges or rep.nonmanifold_vertices:
        return f"{rep.nonmanifold_vertices} pinched vertices, {rep.nonmanifold_edges} non-manifold edges"
    if rep.components != 1:
        return f"{rep.components} components"
    try:
        n_loops = len(topo.boundary_loops(F))
    except topo.LoopError as exc:
        return str(exc)
    if n_loops == 1 and rep.euler == 1:
        return None
    return f"{n_loops} boundary loops, Euler characteristic {rep.euler}"


def _bisect(V, F, *, by_loops: bool = True):
    """Split a non-disk patch in two Voronoi cells of two far-apart vertices (edge-graph
    Dijkstra, not heat geodesics, because the pieces being split may be pinched).

    With several boundary loops (a tube, a ring around a handle) the seeds are two antipodal
    vertices (half the arc length apart) of the shortest loop: the bisector then crosses that
    loop twice, so each half keeps only an arc of it and the loop count drops. Cutting at the
    longest geodesic instead can leave a ring whole on one side, or cut a tube across into two
    shorter tubes. Otherwise (or with ``by_loops=False``) the seeds are the ends of the longest
    geodesic.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    E, _, _ = topo.unique_edges(F)
    w = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)
    n = len(V)
    G = coo_matrix((np.r_[w, w], (np.r_[E[:, 0], E[:, 1]], np.r_[E[:, 1], E[:, 0]])), (n, n)).tocsr()
    try:
        loops = topo.boundary_loops(F)
    except topo.LoopError:
        loops = []
    if by_loops and len(loops) >= 2:
        seg = [np.linalg.norm(V[np.roll(lp, -1)] - V[lp], axis=1) for lp in loops]
        i = int(np.argmin([s.sum() for s in seg]))
        arc = np.r_[0.0, np.cumsum(seg[i])[:-1]]
        a = int(loops[i][0])
        b = int(loops[i][np.argmin(np.abs(arc - seg[i].sum() / 2))])
        da = dijkstra(G, indices=a)
    else:
        d0 = dijkstra(G, indices=int(F[0, 0]))
        a = int(np.argmax(np.where(np.isfinite(d0), d0, -1)))
        da = dijkstra(G, indices=a)
        b = int(np.argmax(np.where(np.isfinite(da), da, -1)))
    db = dijkstra(G, indices=b)
    return (da[F].mean(1) > db[F].mean(1)).astype(np.int64)


def disk_pieces(V, F, faces, *, min_faces: int, max_depth: int):
    """Cut one patch into topological disks by repeated bisection.

    A patch that is not a disk (several boundary loops, a handle, a pinch) is bisected, and each
    edge-connected half is tested again, down to ``max_depth`` levels. Pieces under ``min_faces``
    faces are dropped as slivers.

    Parameters
    ----------
    V : (n,3) float array
    F : (m,3) int array, the whole mesh
    faces : (p,) int array, the patch's face ids

    Returns
    -------
    disks : list of (faces, depth) with ``faces`` face ids of ``F``
    dropped : list of (faces, reason)
    """
    disks, dropped = [], []
    stack = [(np.asarray(faces, dtype=np.int64), 0)]
    while stack:
        fs, depth = stack.pop()
        if len(fs) < min_faces:
            dropped.append((fs, f"sliver: {len(fs)} faces < patches.min_faces={min_faces}"))
            continue
        Vs, Fs, _ = topo.remove_unreferenced(V, F[fs])
        why = why_not_disk(Fs)
        if why is None:
            disks.append((fs, depth))
            continue
        if depth >= max_depth:
            dropped.append((fs, f"not a disk after {depth} bisections: {why}"))
            continue
        # stray faces of one side inside the other would punch new holes: merge them first
        small = min(min_faces, max(len(fs) // 20, 1))
        parts = region_pieces(Fs, merge_small(Fs, _bisect(Vs, Fs), small))
        if len(parts) == 1:       # the loop cut peeled nothing off: cut at the longest geodesic
            parts = region_pieces(Fs, merge_small(Fs, _bisect(Vs, Fs, by_loops=False), small))
        parts = [fs[p] for p in parts]
        stack.extend((p, depth + 1) for p in reversed(parts))
    order = sorted(range(len(disks)), key=lambda i: int(disks[i][0].min()))
    return [disks[i] for i in order], dropped

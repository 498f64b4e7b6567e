"""Combinatorial checks on triangle meshes, vectorized over half-edges.

Conventions: face ``f`` has directed half-edges ``F[f,0]->F[f,1]``, ``F[f,1]->F[f,2]`` and
``F[f,2]->F[f,0]``. An undirected edge used by one face is a boundary edge, by more than two a
non-manifold edge. Two faces that traverse their shared edge in the same direction have
inconsistent winding. A vertex is manifold when its incident faces form one fan (a disk, or a
half-disk on the boundary).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Optional

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components


def halfedges(F):
    """Directed half-edges of every face.

    Returns
    -------
    H : (3m,2) int64 array, row ``3f+j`` is ``(F[f,j], F[f,(j+1)%3])``.
    """
    F = np.asarray(F, dtype=np.int64)
    return np.stack([F, np.roll(F, -1, axis=1)], axis=2).reshape(-1, 2)


def unique_edges(F):
    """Undirected edges with their use counts.

    Returns
    -------
    E : (k,2) int64 array, sorted endpoints.
    inv : (3m,) int64 array, the edge of each half-edge (as in :func:`halfedges`).
    count : (k,) int64 array, how many half-edges use each edge.
    """
    return edge_index(F)[:3]


def edge_index(F):
    """:func:`unique_edges` plus ``order``, the half-edges sorted by edge (``np.argsort(inv,
    kind="stable")``), from one sort: what the fans, the components and the report all need.

    Returns
    -------
    E, inv, count : as :func:`unique_edges`
    order : (3m,) int64 array
    """
    H = np.sort(halfedges(F), axis=1)
    n = int(H.max()) + 1 if len(H) else 1
    keys = pair_keys(H, n)
    order = np.argsort(keys, kind="stable")
    sk = keys[order]
    first = np.ones(len(sk), bool)
    first[1:] = sk[1:] != sk[:-1]
    inv = np.empty(len(sk), np.int64)
    inv[order] = np.cumsum(first) - 1
    uniq = sk[first]
    count = np.diff(np.r_[np.flatnonzero(first), len(sk)]).astype(np.int64)
    return np.stack([uniq // n, uniq % n], 1), inv, count, order


def pair_keys(P, n: int):
    """One int64 per row of the ``(k,2)`` int array ``P`` with entries in ``[0, n)``, ordered as
    the rows are lexicographically: ``np.unique`` on them is ``np.unique(P, axis=0)`` at a
    fraction of the cost (a 1-D sort instead of a row sort)."""
    P = np.asarray(P, dtype=np.int64)
    return P[:, 0] * np.int64(n) + P[:, 1]


def boundary_halfedges(F, edges=None):
    """Half-edges whose undirected edge belongs to one face only, ``(b,2)`` in face order
    (``edges``: :func:`unique_edges` of ``F``, when known)."""
    _, inv, count = (unique_edges(F) if edges is None else edges)[:3]
    return halfedges(F)[count[inv] == 1]


WALK_MAX = 64      # corners of a fan walked one by one; longer fans go to the graph


def _corner_fans(F, inv=None, order=None):
    """Fan label of every corner ``3f+j``: corners ``(f, v)`` and ``(g, v)`` share a label when
    faces ``f`` and ``g`` are joined around ``v`` by a chain of edges through ``v``. The label is
    a corner of the fan, the same for every corner of it (the ids are not consecutive).

    Where every edge at a vertex has at most two faces, wound consistently, the corners of a fan
    follow each other: a corner's next is the corner of the face across its incoming edge, so a
    fan is a cycle (inside the surface) or a path (from a border edge to a border edge). Such a
    vertex has one fan when it has at most one path end and one walk from its first corner (or
    from its path's start) meets all its corners: a walk over the vertices, not the corners, of
    as many steps as the longest fan (``WALK_MAX`` at most). The corners of the other vertices
    (several fans, a non-manifold or inconsistently wound edge, a longer fan) are labelled by
    connected components of their fan graph (:func:`_graph_fans`)."""
    F = np.asarray(F, dtype=np.int64)
    m = len(F)
    if m == 0:
        return np.zeros(0, np.int64)
    H = halfedges(F)                                   # (3m, 2)
    inv = unique_edges(F)[1] if inv is None else inv
    order = np.argsort(inv, kind="stable") if order is None else order
    count = np.bincount(inv)
    inv_sorted = inv.take(order)
    same = inv_sorted[1:] == inv_sorted[:-1]           # consecutive half-edges of one edge
    h0, h1 = order[:-1][same], order[1:][same]
    two = count.take(inv.take(h0)) == 2
    a0, a1 = h0[two], h1[two]
    tail, head = H[:, 0], H[:, 1]
    face = np.repeat(np.arange(m), 3)
    ok = (tail.take(a0) == head.take(a1)) & (face.take(a0) != face.take(a1))   # opposite ways
    twin = np.full(3 * m, -1, np.int64)
    twin[a0[ok]], twin[a1[ok]] = a1[ok], a0[ok]
    n = int(F.max()) + 1
    hard = np.zeros(n, bool)                           # vertices no walk can go round
    hard[H[np.r_[h0[~two], h1[~two], a0[~ok], a1[~ok]]].reshape(-1)] = True
    corner_v = F.reshape(-1)
    c = np.arange(3 * m)
    incoming = c + np.tile(np.array([2, -1, -1]), m)   # the half-edge into corner c's vertex
    nxt = twin.take(incoming)                          # (it leaves the vertex: the next corner)
    deg = np.bincount(corner_v, minlength=n)
    first = np.full(n, -1, np.int64)
    first[corner_v[::-1]] = c[::-1]                    # each vertex's least corner
    has_prev = np.zeros(3 * m, bool)
    has_prev[nxt[nxt >= 0]] = True
    start_c = np.flatnonzero(~has_prev)                # a path's first corner
    starts = np.bincount(corner_v.take(start_c), minlength=n)
    hard |= starts > 1
    begin = first.copy()
    begin[corner_v.take(start_c)] = start_c
    todo = np.flatnonzero(~hard & (deg > 0))
    at, steps = begin.take(todo), np.ones(len(todo), np.int64)
    one = np.zeros(n, bool)
    for _ in range(WALK_MAX):                          # one corner further per step
        at = nxt.take(at)
        done = (at < 0) | (at == begin.take(todo))
        one[todo[done]] = steps[done] == deg.take(todo[done])
        todo, at, steps = todo[~done], at[~done], steps[~done] + 1
        if not len(todo):
            break
    label = first.take(corner_v)
    slow = np.flatnonzero(~one.take(corner_v))
    if len(slow):
        label[slow] = _graph_fans(H, h0, h1, slow, m, ~one)
    return label


def _graph_fans(H, h0, h1, corners, m: int, vertices):
    """:func:`_corner_fans`' labels of the ``corners`` (every corner of the ``vertices``, a
    boolean mask) by connected components of the graph of corners joined across an edge: the
    least corner of each component."""
    near = vertices[H[h0, 0]] | vertices[H[h0, 1]]     # pairs of half-edges at those vertices
    h0, h1 = h0[near], h1[near]
    step = np.array([1, 1, -2])
    va = np.stack([h0, h0 + step[h0 % 3]], 1)          # (pairs, 2) corners of (a, b) in f
    vb = np.stack([h1, h1 + step[h1 % 3]], 1)
    same_dir = H[h0, 0] == H[h1, 0]
    vb = np.where(same_dir[:, None], vb, vb[:, ::-1])  # align the two faces' corners by vertex
    pos = np.full(3 * m, -1, np.int64)
    pos[corners] = np.arange(len(corners))
    x, y = pos[va.reshape(-1)], pos[vb.reshape(-1)]
    keep = (x >= 0) & (y >= 0)
    k = len(corners)
    g = sp.coo_matrix((np.ones(int(keep.sum())), (x[keep], y[keep])), shape=(k, k))
    comp = connected_components(g, directed=False)[1]
    least = np.full(int(comp.max()) + 1, np.iinfo(np.int64).max, np.int64)
    np.minimum.at(least, comp, corners)
    return least[comp]


def vertex_fans(F, n_vertices: int, inv=None, order=None):
    """How many face fans meet at each vertex (0 for an unreferenced vertex, 1 when manifold)."""
    F = np.asarray(F, dtype=np.int64)
    if len(F) == 0:
        return np.zeros(n_vertices, dtype=np.int64)
    labels = _corner_fans(F, inv, order)
    own = labels == np.arange(len(labels))             # one corner names each fan
    return np.bincount(F.reshape(-1)[own], minlength=n_vertices)


def split_nonmanifold_vertices(V, F):
    """Give each extra fan of a non-manifold vertex its own copy of the vertex.

    The first fan (in corner order) keeps the original id, so manifold vertices keep their ids and
    order; copies are appended. Edge-manifold input becomes vertex-manifold.

    Returns
    -------
    V2 : (n+k,3) float64 array
    F2 : (m,3) int64 array
    source : (n+k,) int64 array, the original vertex of every output vertex.
    """
    F = np.asarray(F, dtype=np.int64)
    return split_fans(V, F, _corner_fans(F))


def split_fans(V, F, label):
    """Give each fan of corners its own copy of their vertex: ``label`` (3m,) names the fan of
    every corner (row ``3f+j``); the first fan of a vertex (in corner order) keeps its id, the
    others get copies appended. Returns ``(V2, F2, source)`` as
    :func:`split_nonmanifold_vertices` does."""
    F = np.asarray(F, dtype=np.int64)
    corner_v = F.reshape(-1)
    label = np.asarray(label, np.int64)
    L = int(label.max()) + 1
    keys, first, inv = np.unique(pair_keys(np.stack([corner_v, label], 1), L),
                                 return_index=True, return_inverse=True)
    pairs = np.stack([keys // L, keys % L], 1)
    inv = inv.reshape(-1)
    # order the fans of each vertex by first appearance; fan 0 keeps the vertex id
    order = np.lexsort((first, pairs[:, 0]))
    rank = np.empty(len(pairs), np.int64)
    start = np.r_[0, np.flatnonzero(np.diff(pairs[order, 0])) + 1]
    run = np.repeat(start, np.diff(np.r_[start, len(order)]))
    rank[order] = np.arange(len(order)) - run
    extra = np.flatnonzero(rank > 0)
    new_id = pairs[:, 0].copy()
    extra = extra[np.argsort(first[extra], kind="stable")]
    new_id[extra] = len(V) + np.arange(len(extra))
    source = np.r_[np.arange(len(V)), pairs[extra, 0]]
    return V[source], new_id[inv].reshape(-1, 3), source


def face_components(F, n_vertices: Optional[int] = None, inv=None, order=None):
    """Label faces by connected component, faces sharing an edge being connected.

    Faces that touch only at a vertex are separate components (the pinch is a non-manifold
    vertex), so parts glued at a point, like Suzanne's eyes, count as components of their own.

    Returns
    -------
    n : int
    label : (m,) int64 array, components numbered by their first face.
    """
    F = np.asarray(F, dtype=np.int64)
    m = len(F)
    if m == 0:
        return 0, np.zeros(0, np.int64)
    inv = unique_edges(F)[1] if inv is None else inv
    order = np.argsort(inv, kind="stable") if order is None else order
    same = inv[order][1:] == inv[order][:-1]
    f0, f1 = order[:-1][same] // 3, order[1:][same] // 3
    g = sp.coo_matrix((np.ones(len(f0)), (f0, f1)), shape=(m, m))
    n, label = connected_components(g, directed=False)
    _, first = np.unique(label, return_index=True)
    rank = np.empty(n, np.int64)
    rank[np.argsort(first)] = np.arange(n)
    return int(n), rank[label]


def vertex_adjacency(F, n_vertices: int):
    """Symmetric ``(n,n)`` CSR adjacency of the mesh edges."""
    E, _, _ = unique_edges(F)
    A = sp.coo_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n_vertices, n_vertices))
    return (A + A.T).tocsr()


class LoopError(ValueError):
    """Boundary half-edges that do not form simple loops (a vertex where two holes touch)."""


def boundary_loops(F, edges=None):
    """The boundary as ordered vertex loops, each following the face orientation (``edges``:
    :func:`unique_edges` of ``F``, when known).

    Returns
    -------
    loops : list of (k,) int64 arrays, longest first, each starting at its smallest vertex id.

    Raises
    ------
    LoopError
        When a vertex starts two boundary half-edges (loops are then not simple).
    """
    return halfedge_loops(boundary_halfedges(F, edges))


def halfedge_loops(B):
    """The half-edges ``B`` ``(b,2)`` chained into loops (each vertex starting one of them), as
    :func:`boundary_loops` returns them: longest first, each from its smallest vertex id.

    Raises
    ------
    LoopError
        When a vertex starts two half-edges, or they do not close into loops.
    """
    B = np.asarray(B, dtype=np.int64).reshape(-1, 2)
    if len(B) == 0:
        return []
    if len(np.unique(B[:, 0])) != len(B):
        raise LoopError("a vertex lies on two boundary loops (non-simple boundary)")
    nxt = dict(zip(B[:, 0].tolist(), B[:, 1].tolist()))
    seen = set()
    loops = []
    for start in sorted(nxt):
        if start in seen:
            continue
        loop = [start]
        seen.add(start)
        v = nxt[start]
        while v != start:
            if v in seen or v not in nxt:
                raise LoopError("boundary half-edges do not close into loops")
            loop.append(v)
            seen.add(v)
            v = nxt[v]
        loops.append(np.array(loop, dtype=np.int64))
    loops.sort(key=lambda lp: (-len(lp), int(lp[0])))
    return loops


@dataclass
class TopologyReport:
    """Counts that decide whether a mesh is a closed, oriented, manifold single surface."""

    n_vertices: int
    n_faces: int
    n_edges: int
    boundary_edges: int
    nonmanifold_edges: int
    inconsistent_edges: int
    nonmanifold_vertices: int
    unreferenced_vertices: int
    components: int
    euler: int
    genus: Optional[int]

    @property
    def closed_manifold(self) -> bool:
        return (self.boundary_edges == 0 and self.nonmanifold_edges == 0
                and self.nonmanifold_vertices == 0 and self.inconsistent_edges == 0)

    def as_dict(self) -> dict:
        return asdict(self)


def topology_report(F, n_vertices: int, edges=None) -> TopologyReport:
    """Count boundary, non-manifold and inconsistently wound elements of ``F``; ``edges`` is
    :func:`edge_index` of ``F`` when the caller has it: one sort of
    the edges serves the report, the fans, the components and the boundary loops."""
    F = np.asarray(F, dtype=np.int64)
    E, inv, count, order = edge_index(F) if edges is None else edges
    # with two faces on an edge, consistent winding means opposite directions: the edge's two
    # half-edges sit next to each other in ``order``
    ends = np.cumsum(count)
    pair = order.take(ends[count == 2] - 2), order.take(ends[count == 2] - 1)
    tail = F.reshape(-1)                               # (half-edge 3f+j starts at F[f, j])
    inconsistent = int((tail.take(pair[0]) == tail.take(pair[1])).sum())
    fans = vertex_fans(F, n_vertices, inv, order)
    ncomp, _ = face_components(F, n_vertices, inv, order)
    euler = int(n_vertices - (fans == 0).sum()) - len(E) + len(F)
    closed = bool((count == 1).sum() == 0 and (count > 2).sum() == 0)
    genus = (2 - euler) // 2 if closed and ncomp == 1 and (fans > 1).sum() == 0 else None
    return TopologyReport(
        n_vertices=int(n_vertices), n_faces=len(F), n_edges=len(E),
        boundary_edges=int((count == 1).sum()), nonmanifold_edges=int((count > 2).sum()),
        inconsistent_edges=inconsistent, nonmanifold_vertices=int((fans > 1).sum()),
        unreferenced_vertices=int((fans == 0).sum()), components=ncomp, euler=euler,
        genus=genus)


def remove_unreferenced(V, F):
    """Drop vertices no face uses; returns ``(V, F, kept)`` with ``kept`` the old ids, in order."""
    used = np.zeros(len(V), dtype=bool)
    used[np.asarray(F).reshape(-1)] = True
    kept = np.flatnonzero(used)
    remap = np.full(len(V), -1, dtype=np.int64)
    remap[kept] = np.arange(len(kept))
    return V[kept], remap[F], kept


def signed_volume(V, F) -> float:
    """Enclosed volume by the divergence theorem; positive when normals point outward."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def face_areas(V, F):
    """``(m,)`` triangle areas."""
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)


def face_adjacency(F):
    """Pairs of faces sharing a manifold edge (an edge used by exactly two faces).

    Returns
    -------
    pairs : (k,2) int64 array of face ids, ``pairs[:,0] < pairs[:,1]``, sorted.
    edges : (k,2) int64 array, the shared edge's sorted endpoints.
    """
    E, inv, count = unique_edges(F)
    order = np.argsort(inv, kind="stable")
    shared = np.repeat(count == 2, count)                     # per half-edge in ``order``
    he = order[shared].reshape(-1, 2)                         # the two half-edges of each edge
    pairs = np.sort(he // 3, axis=1)
    edges = E[count == 2]
    keep = pairs[:, 0] != pairs[:, 1]
    pairs, edges = pairs[keep], edges[keep]
    o = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return pairs[o], edges[o]


def rows_in(A, B):
    """Whether each row of the int array ``A`` occurs among the rows of ``B`` (vectorized)."""
    A = np.ascontiguousarray(A, dtype=np.int64)
    B = np.ascontiguousarray(B, dtype=np.int64)
    view = np.dtype((np.void, A.dtype.itemsize * A.shape[1]))
    return np.isin(A.view(view).ravel(), B.view(view).ravel())


# --- local neighbourhoods: work proportional to the region, not to the mesh -------------------
# A per-hole loop over a scan must never touch every vertex or face; these helpers gather a
# region from a vertex-to-face index built once per mesh.

def vertex_faces(F, n_vertices: int):
    """The faces around every vertex, as CSR arrays built once per mesh.

    Returns
    -------
    indptr : (n+1,) int64 array
    faces : (3m,) int64 array; the faces of vertex ``v`` are ``faces[indptr[v]:indptr[v+1]]``,
        in increasing order.
    """
    F = np.asarray(F, dtype=np.int64)
    flat = F.reshape(-1)
    order = np.argsort(flat, kind="stable")
    indptr = np.zeros(n_vertices + 1, dtype=np.int64)
    np.cumsum(np.bincount(flat, minlength=n_vertices), out=indptr[1:])
    return indptr, order // 3


def gather_rows(indptr, indices, rows):
    """Concatenated ``indices[indptr[r]:indptr[r+1]]`` for every ``r`` in ``rows`` (vectorized)."""
    rows = np.asarray(rows, dtype=np.int64)
    start, stop = indptr[rows], indptr[rows + 1]
    lens = stop - start
    if lens.sum() == 0:
        return np.zeros(0, dtype=np.asarray(indices).dtype)
    offs = np.repeat(start - np.r_[0, np.cumsum(lens)[:-1]], lens)
    return indices[np.arange(int(lens.sum())) + offs]


def unpinched(F, T, passes: int):
    """The faces ``T`` less those at a vertex their border passes through twice (two fans meeting
    at a point), as many passes as it takes up to ``passes``: ``(kept, taken)``, ids into ``F``.
    What is left has a border of simple loops (where ``passes`` sufficed)."""
    T = np.asarray(T, dtype=np.int64)
    taken = [np.zeros(0, np.int64)]
    for _ in range(passes):
        if not len(T):
            break
        B = boundary_halfedges(F[T])
        starts, c = np.unique(B[:, 0], return_counts=True)
        if not (c > 1).any():
            break
        at = np.isin(F[T], starts[c > 1]).any(1)
        taken.append(T[at])
        T = T[~at]
    return T, np.concatenate(taken)


def grow_faces(F, vf, faces, rings: int):
    """Face sets grown from ``faces`` ring by ring over shared vertices.

    Parameters
    ----------
    vf : the :func:`vertex_faces` of ``F``
    faces : (k,) int array, the start
    rings : int, how many rings to add

    Returns
    -------
    levels : list of ``rings + 1`` sorted int64 arrays, ``levels[0]`` the start (unique) and
        ``levels[r]`` every face sharing a vertex with ``levels[r - 1]``.
    """
    F = np.asarray(F, dtype=np.int64)
    cur = np.unique(np.asarray(faces, dtype=np.int64))
    levels = [cur]
    for _ in range(rings):
        nxt = np.unique(gather_rows(*vf, np.unique(F[cur])))
        if len(nxt) == len(cur):                  # a whole component: nothing more to reach
            return levels + [cur] * (rings + 1 - len(levels))
        cur = nxt
        levels.append(cur)
    return levels


def vertex_ring_faces(F, vf, vertices, rings: int = 1):
    """Every face within ``rings`` rings of ``vertices`` (1: the faces touching them)."""
    start = np.unique(gather_rows(*vf, np.unique(np.asarray(vertices, dtype=np.int64))))
    return grow_faces(F, vf, start, max(rings - 1, 0))[-1]


def submesh(V, F, faces):
    """The faces ``faces`` of ``(V, F)`` as a mesh of their own, in work proportional to them.

    Returns
    -------
    Vs : (k,3) float64 array, Fs : (len(faces),3) int64 array (local ids, faces in the given
    order), vid : (k,) int64 array, sorted: local vertex ``i`` is vertex ``vid[i]``.
    """
    Fg = np.asarray(F, dtype=np.int64)[np.asarray(faces, dtype=np.int64)]
    vid, inv = np.unique(Fg.reshape(-1), return_inverse=True)
    return np.asarray(V)[vid], inv.reshape(-1, 3).astype(np.int64), vid


def local_ids(vid, ids):
    """Local ids of global vertices ``ids`` in a :func:`submesh` with sorted ``vid``; -1 where a
    vertex is not in it."""
    ids = np.asarray(ids, dtype=np.int64)
    pos = np.searchsorted(vid, ids)
    pos = np.minimum(pos, max(len(vid) - 1, 0))
    ok = (len(vid) > 0) & (vid[pos] == ids) if len(vid) else np.zeros(len(ids), bool)
    return np.where(ok, pos, -1)

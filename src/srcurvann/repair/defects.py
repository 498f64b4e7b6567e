"""Any triangle mesh into one a repair can take: what cannot be kept as part of a manifold,
consistently oriented surface is removed, and the holes it leaves are filled like any other.

In order (each step counts the faces it removes, by kind, in ``Repairable.removed``):

1. faces with a non-finite vertex (``non-finite``);
2. unreferenced vertices dropped, coincident vertices welded (``select.merge_tolerance``), as
   ``srcurvann check`` does; faces that collapse to a repeated vertex (``degenerate``);
3. repeated faces, the same three vertices in any order (``duplicate``): the first is kept;
4. faces of less than ``select.min_face_area`` times the squared diagonal (``zero-area``);
5. non-manifold edges (``non-manifold edge``): on an edge of more than two faces, the two faces
   kept are those of the largest surfaces met there (faces connected across manifold edges),
   oriented consistently with each other where such a pair exists; the others go;
6. non-manifold vertices are split into one vertex per fan (no face is removed);
7. winding: libigl's ``bfs_orient`` orients each inconsistent component where it can; where it
   cannot (a Möbius-like strip), the faces on the edges that stay inconsistent go, the smaller of
   each pair (``inconsistent winding``), and the rest is oriented again;
8. optionally, components of fewer than ``min_component_faces`` faces (``small component``), and
   always components of a single face whose three edges are all open (``isolated face``): its
   only hole would repeat it.

The vertices of kept faces keep their coordinates bit for bit (``source`` maps each output vertex
to its input vertex, so per-vertex attributes follow). A component re-oriented here is turned
outward when it is closed; a consistent mesh keeps its faces exactly.
numpy does the bookkeeping, scipy the connected components, libigl the orientation; the
topology counts are :func:`srcurvann.mesh.topology.topology_report`'s. pymeshlab's cleaning
filters and CGAL's ``orient_polygon_soup`` do steps 3 to 7 as well, but they renumber (CGAL:
duplicate) vertices without handing back which input vertex each output vertex is, and that map
is what keeps the original vertices and their attributes bit for bit.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from srcurvann.dataset.clean import Rejected, weld_vertices
from srcurvann.mesh import topology as topo

KINDS = ("non-finite", "degenerate", "duplicate", "zero-area", "non-manifold edge",
         "inconsistent winding", "isolated face", "small component")


@dataclass
class Repairable:
    """A mesh made repairable: manifold, consistently oriented, holes allowed."""
    V: np.ndarray                 # (n,3)
    F: np.ndarray                 # (m,3)
    source: np.ndarray            # (n,) input vertex of every output vertex
    notes: list = field(default_factory=list)
    removed: dict = field(default_factory=dict)      # kind -> faces removed
    touched: np.ndarray | None = None                # (k,) output vertices of removed faces
    loops: list | None = None                        # its boundary loops (topology.boundary_loops)


def _edge_faces(F):
    """``(E, inv, count)`` of :func:`srcurvann.mesh.topology.unique_edges` plus, per face corner
    edge, its face id: ``fid`` (3m,)."""
    E, inv, count = topo.unique_edges(F)
    fid = np.repeat(np.arange(len(F)), 3)
    return E, inv, count, fid


def manifold_components(F, n: int):
    """Component label per face, faces joined only across edges of exactly two faces: ``(m,)``."""
    E, inv, count, fid = _edge_faces(F)
    keep = count[inv] == 2
    order = np.argsort(inv[keep], kind="stable")
    pairs = fid[keep][order].reshape(-1, 2)
    A = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])),
                      shape=(len(F), len(F)))
    return connected_components(A, directed=False)[1]


def nonmanifold_edge_faces(V, F, edges=None):
    """The faces to remove so that no edge has more than two faces (module notes, step 5):
    ``(k,)`` face ids (``edges``: :func:`srcurvann.mesh.topology.edge_index` of ``F``, when
    known)."""
    if edges is None:
        E, inv, count, fid = _edge_faces(F)
    else:
        E, inv, count = edges[:3]
        fid = np.repeat(np.arange(len(F)), 3)
    bad = np.flatnonzero(count > 2)
    if len(bad) == 0:
        return np.zeros(0, np.int64)
    label = manifold_components(F, len(V))
    size = np.bincount(label)[label]
    area = topo.face_areas(V, F)
    H = topo.halfedges(F)                              # (3m, 2): corner edges, in face order
    drop = set()
    cand = np.flatnonzero(np.isin(inv, bad))
    cand = cand[np.argsort(inv[cand], kind="stable")]  # grouped by edge
    starts = np.flatnonzero(np.r_[True, inv[cand][1:] != inv[cand][:-1]])
    for rows in np.split(cand, starts[1:]):            # one small group per non-manifold edge
        faces = fid[rows]
        order = np.lexsort((faces, -area[faces], -size[faces]))
        rows, faces = rows[order], faces[order]
        first = H[rows[0]]
        opposite = np.flatnonzero(H[rows[1:], 0] == first[1]) + 1
        second = int(opposite[0]) if len(opposite) else 1
        keep = {int(faces[0]), int(faces[second])}
        drop.update(int(f) for f in faces if int(f) not in keep)
    return np.array(sorted(drop), np.int64)


def inconsistent_faces(V, F):
    """Faces on edges whose two faces are wound the same way, the smaller of each pair: ``(k,)``."""
    H = topo.halfedges(F)
    key = topo.pair_keys(H, len(V))
    uniq, inv, cnt = np.unique(key, return_inverse=True, return_counts=True)
    same = cnt[inv] > 1                                # a directed edge used twice
    if not same.any():
        return np.zeros(0, np.int64)
    fid = np.repeat(np.arange(len(F)), 3)[same]
    grp = inv[same]
    area = topo.face_areas(V, F)
    order = np.lexsort((fid, area[fid], grp))          # per edge: the smaller face first
    first = np.ones(len(order), bool)
    first[1:] = grp[order][1:] != grp[order][:-1]
    return np.unique(fid[order][first])


def _orient(V, F):
    """libigl's BFS orientation per component (called on an inconsistent mesh); the components it
    re-oriented that are closed are turned outward (BFS keeps an arbitrary seed's orientation)."""
    import igl

    F2, C = igl.bfs_orient(np.ascontiguousarray(F))
    F2 = np.asarray(F2, np.int64)
    C = np.asarray(C).ravel()
    for c in np.unique(C[(F2 != F).any(1)]):
        sel = C == c
        sub = F2[sel]
        if topo.topology_report(sub, len(V)).boundary_edges == 0 and \
                topo.signed_volume(V, sub) < 0:
            F2[sel] = sub[:, ::-1]
    return F2


def make_repairable(V, F, *, merge_tolerance: float, min_face_area: float,
                    min_component_faces: int = 0) -> Repairable:
    """Remove what a manifold, consistently oriented surface cannot keep (module notes).

    Parameters
    ----------
    V : (n,3) float array
    F : (m,3) int array
    merge_tolerance : float, weld distance over the bounding-box diagonal
    min_face_area : float, zero-area threshold over the squared diagonal
    min_component_faces : int, drop components with fewer faces (0: keep every one)

    Returns
    -------
    Repairable

    Raises
    ------
    Rejected
        No faces, no finite vertex, or nothing left after the removals.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    removed = dict.fromkeys(KINDS, 0)
    notes = []
    if len(F) == 0:
        raise Rejected(["no faces"])
    finite = np.isfinite(V).all(1)
    bad = ~finite[F].all(1)
    removed["non-finite"] = int(bad.sum())
    F = F[~bad]
    if len(F) == 0:
        raise Rejected([f"NaN or infinite coordinates: {int((~finite).sum())} vertices, every "
                        f"face touches one"])
    n0 = len(V)
    V, F, src = topo.remove_unreferenced(V, F)
    if len(V) < n0 - int((~finite).sum()):
        notes.append(f"dropped {n0 - len(V)} unreferenced vertices")
    touched = set()                                     # (input ids of vertices of removed faces)

    def drop(mask, kind):
        """Remove the faces of ``mask`` (a boolean mask, or face ids), counted as ``kind``."""
        nonlocal F
        mask = np.asarray(mask)
        if mask.dtype != bool:
            ids, mask = mask, np.zeros(len(F), bool)
            mask[ids] = True
        if mask.any():
            removed[kind] += int(mask.sum())
            touched.update(src[np.unique(F[mask])].tolist())
            F = F[~mask]

    diag = float(np.linalg.norm(V.max(0) - V.min(0)))
    if not diag > 0:
        raise Rejected(["degenerate geometry: zero or non-finite bounding box"])
    n1 = len(V)
    V, F, kept = weld_vertices(V, F, merge_tolerance * diag)
    src = src[kept]
    if len(V) < n1:
        notes.append(f"welded {n1 - len(V)} duplicate vertices")
    drop((F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 0] == F[:, 2]), "degenerate")
    S = np.sort(F, 1)
    order = np.lexsort((S[:, 2], S[:, 1], S[:, 0]))        # stable: the first of a run first
    dup = np.zeros(len(F), bool)
    dup[order[1:][(S[order[1:]] == S[order[:-1]]).all(1)]] = True
    drop(dup, "duplicate")
    drop(topo.face_areas(V, F) < min_face_area * diag ** 2, "zero-area")
    edges = None                                        # (the edge index of F, while valid)
    for _ in range(4):                                  # removals can uncover new ones
        edges = topo.edge_index(F)
        nm = nonmanifold_edge_faces(V, F, edges)
        if len(nm) == 0:
            break
        drop(nm, "non-manifold edge")
        edges = None
    if len(F) == 0:
        raise Rejected(["nothing left after removing the defective faces"])
    n2 = len(V)
    V, F, kept = topo.remove_unreferenced(V, F)
    src = src[kept]
    if len(V) != n2:                                    # (renumbered: the keys changed)
        edges = None
    rep_F = None                        # the faces ``rep`` (and ``edges``) describe
    for _ in range(8):
        edges = topo.edge_index(F) if edges is None else edges
        rep, rep_F = topo.topology_report(F, len(V), edges), F
        if rep.nonmanifold_vertices:
            V, F, kept = topo.split_nonmanifold_vertices(V, F)
            src = src[kept]
            notes.append(f"split {rep.nonmanifold_vertices} non-manifold (pinched) vertices")
            edges = topo.edge_index(F)
            rep, rep_F = topo.topology_report(F, len(V), edges), F
        if rep.inconsistent_edges == 0:
            break
        edges = None
        F2 = _orient(V, F)
        flipped = int((F2 != F).any(1).sum())
        if flipped:
            notes.append(f"re-oriented {flipped} faces")
        F = F2
        bad = inconsistent_faces(V, F)
        if len(bad) == 0:
            break
        drop(bad, "inconsistent winding")
        V, F, kept = topo.remove_unreferenced(V, F)
        src = src[kept]
    _, label = topo.face_components(F, len(V), *(edges[1::2] if rep_F is F else ()))
    drop(np.bincount(label)[label] == 1, "isolated face")        # (all three edges open)
    if min_component_faces > 0 and len(F):
        _, label = topo.face_components(F, len(V))
        drop(np.bincount(label)[label] < min_component_faces, "small component")
    if len(F) == 0:
        raise Rejected(["nothing left after removing the defective faces (" + ", ".join(
            f"{v} {k}" for k, v in removed.items() if v) + ")"])
    if rep_F is not F:                  # (a clean mesh reaches here unchanged)
        V, F, kept = topo.remove_unreferenced(V, F)
        src = src[kept]
        edges = topo.edge_index(F)
        rep = topo.topology_report(F, len(V), edges)
    if rep.nonmanifold_edges or rep.inconsistent_edges or rep.nonmanifold_vertices:
        raise Rejected([f"could not make it manifold and oriented ({rep.nonmanifold_edges} "
                        f"non-manifold edges, {rep.inconsistent_edges} inconsistent edges left)"])
    gone = {k: v for k, v in removed.items() if v}
    if gone:
        notes.append("removed " + ", ".join(f"{v} {k} face{'s' if v != 1 else ''}"
                                            for k, v in gone.items()) + " (their holes are filled)")
    lookup = np.full(int(src.max()) + 1 if len(src) else 0, -1, np.int64)
    lookup[src] = np.arange(len(src))
    t = np.fromiter(touched, np.int64, len(touched))
    t = lookup[t[t < len(lookup)]]
    loops = topo.boundary_loops(F, edges) if rep.boundary_edges else []
    return Repairable(V, np.ascontiguousarray(F), src, notes, gone, np.unique(t[t >= 0]), loops)

"""Parts that run through each other joined by a boolean union, so a hole whose every fill must
cross another part can still be closed.

A CAD model is often a soup of parts: a head with two eyeballs set into its sockets, a pot
with its lid sunk into the opening. A hole whose loop another part passes through cannot be
spanned by any surface that misses that part (the loop links it), so removing what the fill
crosses (:mod:`srcurvann.repair.resolve`) only eats the other part away. The union of the solids
is what the model means: once every hole of the parts involved is filled, each part is a closed
surface, and the outer boundary of their union is one closed, manifold surface that crosses
nothing (the approach of Zhou et al. 2016, "Mesh arrangements for solid geometry", through
libigl's exact CGAL arrangement, :func:`igl.copyleft.cgal.mesh_boolean`).

Each closed part is oriented outward first (a part of negative volume is reversed: parts of a
soup are wound independently). The union keeps the original vertices' coordinates bit for bit
(they are doubles, which the exact arithmetic rounds back to themselves); the vertices where
parts meet are new, rounded to doubles. What the rounding or a touching configuration can break
is mended where nothing of the input moves, then checked:

- an edge the rounding made of no length is collapsed (:func:`_collapse_zero_edges`);
- where solids touch, the surface is split into one sheet per solid (:func:`split_touches`),
  an edge along which a solid touches itself cut at its midpoint, one per sheet;
- a closed piece of the union that encloses no volume (a sliver of the rounding) is dropped;
- the copies of a new vertex at one position can be parted, into their own sheets
  (:func:`part_touches`, which the caller applies to the vertices that are new to it);
- faces that cross each other or have no area, where parts meet at a grazing angle and the
  rounding folds the seam, are removed with rings around them and the holes they leave filled
  by the minimum-weight triangulation of their loops (:func:`mend_union`, MeshFix's way on the
  union).

The union must then be closed, manifold at every edge and vertex, consistently oriented and
free of crossings (:func:`srcurvann.repair.validate.self_crossing_pairs`), or it is refused
with the reason.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srcurvann.mesh import topology as topo
from srcurvann.repair.validate import FaceIndex, crossing_pairs, self_crossing_pairs
from srcurvann.roi.fill import FillError, fill_hole


TOUCH = 1e-6     # faces of the union that touch within this share of their size do not cross
FLAT = 1e-4      # a part whose volume is below this times its area^1.5 is a sheet, not a solid
CUT_PASSES = 4   # passes of cutting the edges along which a solid touches itself
PART = 1e-3      # a touch the union made is parted by this share of the local edge
MEND_PASSES = 6  # passes of removing the union's bad faces, a ring more where a pass failed
MEND_SHARE = 0.1  # the mend removes at most this share of the union's faces, or MEND_MIN
MEND_MIN = 64
MEND_PINCH = 4   # passes of taking the faces at a vertex the mend's border passes twice


class JoinError(ValueError):
    """The parts cannot be joined into one valid surface (the message says why)."""


@dataclass
class Union:
    """What :func:`union_parts` returns."""
    V: np.ndarray        # (k,3) the union's vertices
    F: np.ndarray        # (t,3) its faces, outward
    birth: np.ndarray    # (t,) the row of the input ``F`` each face is a piece of
    flipped: np.ndarray  # (m,) bool, input faces whose part was reversed to face outward


def part_volumes(V, F, label=None):
    """Per face, its part's (edge-connected component's) signed volume and area:
    ``(volume (m,), area (m,))``; ``label`` (m,), the parts when known
    (:func:`srcurvann.mesh.topology.face_components`)."""
    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    if label is None:
        label = topo.face_components(F, len(V))[1]
    n = int(label.max()) + 1 if len(label) else 0
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    vol = np.bincount(label, np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0, minlength=n)
    area = np.bincount(label, topo.face_areas(V, F), minlength=n)
    return vol[label], area[label]


def outward(V, F, volume=None):
    """``F`` with every closed part (an edge-connected component) of negative signed volume
    reversed: ``(F', flipped)``, flipped an (m,) bool mask of the rows reversed; ``volume``
    (m,), :func:`part_volumes`' first array when known."""
    F = np.asarray(F, np.int64)
    flipped = (part_volumes(V, F)[0] if volume is None else np.asarray(volume)) < 0
    out = F.copy()
    out[flipped] = out[flipped][:, ::-1]
    return out, flipped


def union_parts(V, F) -> Union:
    """The boolean union of the closed parts ``(V, F)`` (module notes).

    Parameters
    ----------
    V : (n,3) float array
    F : (m,3) int array, closed parts (every edge has two faces), each consistently wound

    Returns
    -------
    Union

    Raises
    ------
    JoinError
        A part is open, or the union is not closed, manifold, oriented and free of crossings.
    """
    import igl.copyleft.cgal as icg

    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    if len(topo.boundary_halfedges(F)):
        raise JoinError("a part is open (a hole of its own stays open)")
    vol, area = part_volumes(V, F)
    if (np.abs(vol) <= FLAT * area ** 1.5).any():
        raise JoinError("a part encloses no volume (a sheet closed on itself), which a union "
                        "would delete")
    Fo, flipped = outward(V, F, vol)
    try:
        VC, FC, J = icg.mesh_boolean(V, Fo, np.zeros((0, 3)), np.zeros((0, 3), np.int64),
                                     "union")
    except (RuntimeError, ValueError) as exc:
        raise JoinError(f"the union failed ({exc})") from exc
    VC, FC, J = np.asarray(VC, np.float64), np.asarray(FC, np.int64), np.asarray(J, np.int64)
    if not len(FC):
        raise JoinError("the union is empty")
    FC, J = _collapse_zero_edges(VC, FC, J)
    VC, FC, _ = topo.remove_unreferenced(VC, FC)
    FC, J = canonical_faces(FC, J)
    VC, FC, rows = split_touches(VC, FC)
    J = J[rows]
    vol, area = part_volumes(VC, FC)
    solid = np.abs(vol) > FLAT * area ** 1.5        # (a sliver of the rounding encloses nothing)
    if not solid.any():
        raise JoinError("the union encloses no volume")
    FC, J = FC[solid], J[solid]
    VC, FC, _ = topo.remove_unreferenced(VC, FC)
    rep = topo.topology_report(FC, len(VC))
    if not _closed_manifold(rep):
        raise JoinError(f"the union is not a closed manifold ({rep.boundary_edges} border, "
                        f"{rep.nonmanifold_edges} non-manifold edges, "
                        f"{rep.nonmanifold_vertices} non-manifold vertices: parts that touch "
                        f"along an edge or at a point)")
    a, b = self_crossing_pairs(VC, FC, TOUCH)
    flat = np.flatnonzero(topo.face_areas(VC, FC) <= 0)
    if len(a) or len(flat):
        VC, FC, J = mend_union(VC, FC, J, np.r_[a, b, flat])
    return Union(VC, FC, J, flipped)


def mend_union(V, F, J, bad):
    """The closed manifold union ``(V, F)`` with its faces ``bad`` (faces that cross or have no
    area) mended as MeshFix mends a mesh: ``(V', F', J')``, the vertices still on a face, in
    order and unchanged, then the new ones; ``J'`` the birth rows (a new face is born of a face
    it replaced).

    Where parts meet at a grazing angle, the exact arrangement rounded to doubles can fold the
    seam by a few faces; the loop around the fold spans it flat. Each pass removes the faces
    ``bad`` with a ring of faces around them (and the faces at a vertex the removal's border
    would pass twice, so each loop is simple), fills every loop by its minimum-weight
    triangulation (no new vertex where CGAL finds one, :func:`srcurvann.roi.fill.fill_hole`),
    and keeps the result when it is manifold, has no face of no area and its new faces cross
    nothing (one face index of the union, updated as faces go and come). Where a pass
    fails, the next one removes a ring more: around a loop CGAL cannot fill (three edges around
    a face's twin), around what crossed and what it crossed, or around everything removed.
    Raises :class:`JoinError` when ``MEND_PASSES`` passes fail, or a pass would remove more than
    ``MEND_SHARE`` of the faces (or ``MEND_MIN``) or a whole sheet that encloses a volume."""
    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    n, m = len(V), len(F)
    vf = topo.vertex_faces(F, n)
    index = FaceIndex(V, F)
    _, sheet = topo.face_components(F, n)
    vol, area = part_volumes(V, F, sheet)
    solid = np.unique(sheet[np.abs(vol) > FLAT * area ** 1.5])   # (a sliver may go whole)
    bad = np.unique(np.asarray(bad, np.int64))

    def ring(faces):                               # the faces sharing a vertex with ``faces``
        return topo.grow_faces(F, vf, faces, 1)[-1]

    bad = ring(bad)
    for _ in range(MEND_PASSES):
        dead = np.zeros(m, bool)
        dead[bad] = True
        dead[topo.unpinched(F, np.flatnonzero(~dead), MEND_PINCH)[1]] = True
        gone = np.flatnonzero(dead)
        if len(gone) > max(MEND_SHARE * m, MEND_MIN) or not np.isin(solid, sheet[~dead]).all():
            raise JoinError(f"the union crosses itself where parts meet at a grazing angle (the "
                            f"rounding to doubles), and mending it would remove {len(gone)} of "
                            f"its {m} faces")
        kept = np.flatnonzero(~dead)
        Fk = F[kept]
        try:
            loops = topo.halfedge_loops(topo.boundary_halfedges(Fk))
        except topo.LoopError:
            bad = ring(gone)
            continue
        vfk = topo.vertex_faces(Fk, n)
        P, T, born, stuck = [np.zeros((0, 3))], [np.zeros((0, 3), np.int64)], \
            [np.zeros(0, np.int64)], []            # (no loop: only slivers went whole)
        for lp in loops:
            try:
                Pn, Tn, _ = fill_hole(V, Fk, vfk, lp, density=2 ** 0.5, refine=False)
            except FillError:                      # (a loop of three around a face's twin)
                stuck.append(topo.gather_rows(*vf, lp))
                continue
            base = n + sum(len(x) for x in P) - 1
            T.append(np.where(Tn < 0, base + (-Tn), Tn))
            P.append(Pn)
            at = topo.gather_rows(*vf, lp[:1])
            born.append(np.full(len(Tn), J[at[dead[at]][0]]))
        if stuck:                                  # those loops take the faces around them
            bad = np.unique(np.concatenate([gone] + stuck))
            continue
        Vn = np.vstack([V] + P)
        Tn = np.concatenate(T)
        Fn = np.vstack([Fk, Tn])
        if not _closed_manifold(topo.topology_report(Fn, len(Vn))) \
                or (topo.face_areas(Vn, Tn) <= 0).any():
            bad = ring(gone)
            continue
        index.kill(gone)
        ids = np.arange(len(index.F), len(index.F) + len(Tn))
        index.add(Vn, np.vstack([index.F, Tn]), ids)
        a, b = crossing_pairs(Vn, index.F, ids, index, by_position=True, touch=TOUCH)
        index.kill(ids)
        index.revive(Vn, gone)
        if not len(a):
            Vn, Fn, _ = topo.remove_unreferenced(Vn, Fn)
            return Vn, Fn, np.r_[J[kept], np.concatenate(born)]
        bad = ring(np.r_[gone, b[b < m]])
    raise JoinError(f"the union crosses itself where parts meet at a grazing angle (the "
                    f"rounding to doubles), also after {MEND_PASSES} passes of removing what "
                    f"crosses and filling again")


def _closed_manifold(rep) -> bool:
    """Whether a :func:`srcurvann.mesh.topology.topology_report` is of a closed, manifold,
    consistently oriented surface."""
    return not (rep.boundary_edges or rep.nonmanifold_edges or rep.nonmanifold_vertices
                or rep.inconsistent_edges)


def _collapse_zero_edges(V, F, J):
    """Faces ``F`` with every edge of zero length collapsed (its two vertices, at one position
    after the rounding to doubles, made one) and the faces that then repeat a vertex dropped:
    ``(F', J')``, ``J`` the birth rows kept alongside. Where parts meet in a sliver, the exact
    arrangement's vertices can round to one point; the faces between them have no area, and
    nothing moves when they go. Vertices at one position that no edge joins (two sheets that
    touch) are left as they are."""
    E = topo.unique_edges(F)[0]
    zero = E[(V[E[:, 0]] == V[E[:, 1]]).all(1)]
    if not len(zero):
        return F, J
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = len(V)
    g = coo_matrix((np.ones(len(zero)), (zero[:, 0], zero[:, 1])), shape=(n, n))
    _, comp = connected_components(g, directed=False)
    least = np.full(comp.max() + 1, n, np.int64)
    np.minimum.at(least, comp, np.arange(n))
    F = least[comp][F]
    ok = (F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2])
    return F[ok], J[ok]


def canonical_faces(F, key):
    """Faces ``F`` ``(t,3)`` in one order whatever order they came in: each rotated (its winding
    kept) to start at its least vertex, the rows sorted by ``key`` ``(t,)`` and then by their
    vertices: ``(F', key')``. libigl's ``mesh_boolean`` returns the same vertices and the same
    faces run to run but not in the same order, and what follows (the split of touching solids,
    the outputs' bytes) depends on the order."""
    F = np.asarray(F, np.int64)
    key = np.asarray(key)
    r = np.argmin(F, 1)
    F = F[np.arange(len(F))[:, None], (r[:, None] + np.arange(3)) % 3]
    order = np.lexsort((F[:, 2], F[:, 1], F[:, 0], key))
    return F[order], key[order]


def part_touches(V, F, movable):
    """The union ``(V, F)`` with its sheets that touch at a vertex it made parted: each copy of
    such a vertex (``movable``, where another vertex shares its position) moved ``PART`` of its
    mean edge length towards the centroid of its own neighbours, into its own sheet. Where two
    solids meet at a point or along an edge, their union's surface touches itself there, and
    the split into one sheet per solid leaves copies at one position: a touch that a per-face
    intersection test counts. The gap is far below any edge and far above the rounding; what
    it might cross is checked after (:func:`srcurvann.repair.parts.join_sites`). ``(k,3)``."""
    _, inv, count = np.unique(V, axis=0, return_inverse=True, return_counts=True)
    move = np.flatnonzero(movable & (count[inv.reshape(-1)] > 1))
    if not len(move):
        return V
    E = topo.unique_edges(F)[0]
    rows, cols = np.r_[E[:, 0], E[:, 1]], np.r_[E[:, 1], E[:, 0]]
    at = np.isin(rows, move)
    rows, cols = rows[at], cols[at]
    pos = np.full(len(V), -1, np.int64)
    pos[move] = np.arange(len(move))
    r = pos[rows]
    deg = np.bincount(r, minlength=len(move))
    centroid = np.stack([np.bincount(r, V[cols, x], minlength=len(move)) for x in range(3)], 1)
    centroid /= np.maximum(deg, 1)[:, None]
    length = np.bincount(r, np.linalg.norm(V[cols] - V[rows], axis=1), minlength=len(move))
    d = centroid - V[move]
    size = np.linalg.norm(d, axis=1)
    step = PART * np.where(deg > 0, length / np.maximum(deg, 1), 0.0)
    out = V.copy()
    out[move] += d * (step / np.maximum(size, 1e-300))[:, None]
    return out


def thicken(V, F, thickness: float):
    """The open sheet ``(V, F)`` given a thickness: the closed solid of the sheet, a copy of it
    ``thickness`` behind it (against its faces' normals) and walls along every border loop.

    A part of a CAD model that encloses no volume (a decal, a sign, a blade modelled by one
    side) cannot be closed by filling its border: every fill lies on the sheet itself. A solid
    plate of the sheet's shape is what such a part stands for (Blender's Solidify; the
    thickness is the caller's choice). The sheet's own faces and vertices are kept as they are,
    as the plate's front; each vertex's copy lies ``thickness`` along minus its area-weighted
    normal. Holes in the sheet stay holes (walls run along their loops too).

    Parameters
    ----------
    V : (n,3) float array
    F : (m,3) int array, an oriented sheet with a border (every vertex on a face)
    thickness : float, > 0

    Returns
    -------
    P : (n,3) float array, the copies' positions (copy of vertex ``i`` is new vertex ``i``)
    W : (2m+2b,3) int array, the new faces: a vertex ``i < n`` of ``V``, ``n + i`` the copy of
        vertex ``i`` (the copy reversed, then two wall triangles per border half-edge)
    """
    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    n = len(V)
    N = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])      # (m,3) 2 x area
    vn = np.zeros((n, 3))
    for j in range(3):
        np.add.at(vn, F[:, j], N)
    size = np.linalg.norm(vn, axis=1)
    mean = N.sum(0)
    mean = mean / (np.linalg.norm(mean) or 1.0)
    vn = np.where(size[:, None] > 0, vn / np.maximum(size, 1e-300)[:, None], mean)
    P = V - thickness * vn
    B = topo.boundary_halfedges(F)                                    # (b,2) a -> b, in faces
    a, b = B[:, 0], B[:, 1]
    walls = np.concatenate([np.stack([b, a, n + a], 1), np.stack([b, n + a, n + b], 1)])
    return P, np.concatenate([(F + n)[:, ::-1], walls])


def _by_angle(V, F, hs, a: int, b: int):
    """The half-edges ``hs`` of the edge ``a - b`` (rows ``3f+j``) sorted by the angle of their
    face's third corner around the edge."""
    e = V[b] - V[a]
    e = e / (np.linalg.norm(e) or 1.0)
    third = V[F[hs // 3, (hs % 3 + 2) % 3]] - V[a]
    d = third - np.outer(third @ e, e)
    u = d[0] / (np.linalg.norm(d[0]) or 1.0)
    return hs[np.argsort(np.arctan2(d @ np.cross(e, u), d @ u), kind="stable")]


def _paired(ring, fwd):
    """Pairs ``(p, q)`` of the half-edges ``ring`` (sorted by angle around their edge), each
    ``a -> b`` half-edge ``p`` with a ``b -> a`` half-edge ``q`` just below it: neighbours
    matched and taken out in turn, as brackets are. Where the directions alternate this is
    every face with its neighbour below; where the rounding to doubles swapped two nearly
    coplanar faces it still pairs every face."""
    ring, fwd, out = list(ring), list(fwd), []
    while ring:
        k = len(ring)
        i = next(i for i in range(k) if fwd[i] and not fwd[i - 1])
        out.append((ring[i], ring[i - 1]))
        for j in sorted((i, (i - 1) % k), reverse=True):
            del ring[j], fwd[j]
    return out


def split_touches(V, F):
    """A closed, oriented surface where solids touch (along an edge: four or more faces on
    it; at a point: a vertex with several fans) made manifold, as the parts of a soup were
    before: each solid's sheet gets its own copies of the shared vertices (``(V', F')``,
    copies appended; the surface does not move).

    Around an edge ``a -> b`` the faces alternate between the two directions of the edge when
    sorted by angle, and each face's solid lies on its back side: a face with the edge
    ``a -> b`` is paired with its neighbour at the lower angle, as the sheet of one solid is
    continued (:func:`_paired`, which also pairs the faces of an edge where rounding swapped two).
    Vertices then split into one copy per fan of corners joined across paired edges. Where a
    solid touches itself along an edge, its sheets are one fan at the edge's ends, so no vertex
    split parts them: such an edge is cut at its midpoint, one midpoint per sheet
    (:func:`_cut_edge`; the copies share a position, as a split vertex's do). Edges with more
    faces in one direction than the other are left as they are (the caller's check sees them).
    Returns ``(V', F', rows)``, ``rows`` the row of ``F`` each face of ``F'`` is (a half of a
    cut face: its row).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    n, m = len(V), len(F)
    H = topo.halfedges(F)                                  # row 3f+j: F[f,j] -> F[f,j+1]
    und = topo.pair_keys(np.sort(H, 1), n)
    order = np.argsort(und, kind="stable")
    start = np.r_[0, np.flatnonzero(np.diff(und[order])) + 1]
    size = np.diff(np.r_[start, len(order)])
    twin = np.full(3 * m, -1, np.int64)
    two = start[size == 2]
    twin[order[two]], twin[order[two + 1]] = order[two + 1], order[two]
    for s, k in zip(start[size > 2].tolist(), size[size > 2].tolist()):
        hs = order[s:s + k]
        a, b = H[hs[0]]
        ring = _by_angle(V, F, hs, a, b)
        fwd = H[ring, 0] == a
        if 2 * fwd.sum() != k:
            continue
        for p, q in _paired(ring.tolist(), fwd.tolist()):
            twin[p], twin[q] = q, p
    has = np.flatnonzero(twin >= 0)                       # corner (f, j) ~ the twin's corner
    f, j = has // 3, has % 3                              # at the same vertex F[f, j]
    g, i = twin[has] // 3, twin[has] % 3
    A = coo_matrix((np.ones(len(has)), (3 * f + j, 3 * g + (i + 1) % 3)), shape=(3 * m, 3 * m))
    _, fan = connected_components(A, directed=False)
    V2, F2, _ = topo.split_fans(V, F, fan)
    rows = np.arange(m)
    for _ in range(CUT_PASSES):
        E, _, count = topo.unique_edges(F2)
        stuck = E[count > 2]
        before = len(F2)
        for a, b in stuck.tolist():
            V2, F2, rows = _cut_edge(V2, F2, rows, a, b)
        if len(F2) == before:                          # (nothing cut: none left, or none can be)
            break
    return V2, F2, rows


def _cut_edge(V, F, rows, a: int, b: int):
    """The edge ``a - b`` of four or more faces cut at its midpoint, one midpoint per pair of
    faces that :func:`_paired` matches (one sheet): each face on the edge becomes two, on its
    sheet's midpoint. ``(V', F', rows')``; the edge is left as it is where its faces do not
    alternate in direction."""
    H = topo.halfedges(F)
    hs = np.flatnonzero(((H[:, 0] == a) & (H[:, 1] == b)) | ((H[:, 0] == b) & (H[:, 1] == a)))
    ring = _by_angle(V, F, hs, a, b)
    fwd = H[ring, 0] == a
    if 2 * fwd.sum() != len(ring):
        return V, F, rows
    mid = 0.5 * (V[a] + V[b])
    keep = np.ones(len(F), bool)
    new_F, new_rows = [], []
    for k, pair in enumerate(_paired(ring.tolist(), fwd.tolist())):
        m = len(V) + k
        for h in pair:
            f, j = divmod(h, 3)
            p, q, c = F[f, j], F[f, (j + 1) % 3], F[f, (j + 2) % 3]
            new_F += [[p, m, c], [m, q, c]]
            new_rows += [rows[f], rows[f]]
            keep[f] = False
    n_mid = len(ring) // 2
    V = np.vstack([V, np.repeat(mid[None], n_mid, 0)])
    return V, np.vstack([F[keep], np.asarray(new_F, np.int64)]), np.r_[rows[keep], new_rows]

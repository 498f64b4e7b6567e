"""Coarse hole filling (Liepa 2003) through CGAL's Python bindings, one hole at a time on its own
neighbourhood, and the fan fill for what CGAL cannot close.

``liepa_fill`` triangulates each hole with the minimum-weight triangulation, refines it to the
density of the surrounding surface and fairs it (CGAL's ``triangulate_refine_and_fair_hole``,
its fairing solved in a fixed order: "Exactness").

**Local work.** CGAL reads only the hole and its surroundings: the triangulation reads the loop's
points, the refinement the edge lengths at the loop vertices, the fairing the cotangent
Laplacian of the loop vertices; all three live in the loop vertices' one ring of faces. So each
hole is filled on a small submesh, the faces within ``rings`` rings (default 2, one to spare) of
its loop, built in memory (``polygon_soup_to_polygon_mesh``; no text file of the mesh), and
the vertex-to-face index that finds those faces is built once per mesh. A mesh of a million faces
with a hundred holes then costs one linear pass plus a hundred small fills. Holes are filled
independently of each other: two holes within two rings of each other each see the other open
(a whole-mesh sequential fill let the later one see the earlier one's triangles).

**Exactness.** The original vertices are never rewritten (the output's first ``n`` rows are the
input), the new vertices are read at full precision from CGAL's vertex handles and the new faces
from the facet handles CGAL returns, in the surrounding surface's orientation. CGAL's own
fairing is not bit-reproducible from call to call: it numbers its unknowns by memory address,
so its solve sums in another order and the new positions move by about one ULP. So the fill
takes CGAL's triangulation and refinement (``triangulate_and_refine_hole``, which repeat to the
bit) and solves CGAL's fairing system itself in a fixed order (:func:`fair_vertices`: the same
equations and weights, within 1e-13 of CGAL's on the dev meshes' holes). New vertices are also
rounded to multiples of ``FILL_QUANTUM`` times the bounding-box diagonal (1.5e-8 of it), so that
a fill does not carry the last bits of the solver's arithmetic into the outputs' bytes.

**Hole selection.** ``holes`` names the loops to fill (indices into
:func:`srcurvann.mesh.topology.boundary_loops`, longest first); the rest stay open and are listed
in ``Fill.skipped`` with the reason given by the caller (``srcurvann.roi.holes`` chooses them
by size).

**Giant holes never hang.** CGAL's triangulation restricts its search to a 3D Delaunay
triangulation of the loop, which is fast (a 3,000-edge loop in 0.3 s), but falls back to the
cubic dynamic program when that fails, which on thousands of edges runs for hours. A loop with
more than ``guard_edges`` edges is therefore filled in a child process that is killed after
``time_limit_s``; such a hole stays open and is reported in ``skipped`` with the reason.

A hole CGAL cannot fill (its call fails or returns no face) is closed by a fan around the loop's
centroid instead and reported in ``Fill.warnings``.
"""
from __future__ import annotations

import multiprocessing as mp
from dataclasses import dataclass, field

import numpy as np

from srcurvann.core.heap import release_heap
from srcurvann.mesh import topology as topo
from srcurvann.roi.holes import vector_area

FILL_QUANTUM = 2.0 ** -26


@dataclass
class Fill:
    V: np.ndarray                  # (n + k, 3): the input vertices first, in order
    F: np.ndarray                  # (m', 3): the input faces first, then the new ones
    n_original: int                # input vertex count
    m_original: int                # input face count
    holes: list = field(default_factory=list)   # per filled hole: "loop_index", "loops",
    #                                             "faces", "vertices" (see liepa_fill)
    warnings: list = field(default_factory=list)
    skipped: list = field(default_factory=list)  # per hole left open: "loop_index", "edges",
    #                                              "reason"
    loops: list = field(default_factory=list)    # every boundary loop of the input

    @property
    def new_vertices(self):
        return np.arange(self.n_original, len(self.V))

    @property
    def new_faces(self):
        return np.arange(self.m_original, len(self.F))


class FillError(ValueError):
    """A hole that cannot be filled at all (the message says why)."""


def fan_fill(V, loop):
    """A fan of triangles around the loop's centroid: ``(new_vertex, faces)``. The loop runs
    along the hole's boundary half-edges, so the fan ``(a, b, c)`` with reversed orientation
    matches the surrounding winding."""
    c = V[loop].mean(0)
    k = len(V)
    a, b = loop, np.roll(loop, -1)
    return c, np.stack([b, a, np.full(len(loop), k)], 1)


def _cot_clamped(P, Q, R):
    """Cotangents ``(t,)`` of the angles at ``Q`` of the triangles ``(P, Q, R)`` ``(t,3)`` each,
    the cosine clamped to [-0.999, 0.999] (CGAL's ``cotangent_3_clamped``)."""
    a, b = R - Q, P - Q
    cos = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    cos = np.clip(np.nan_to_num(cos, nan=0.0), -0.999, 0.999)
    return cos / np.sqrt(1.0 - cos * cos)


def fair_vertices(V, F, free):
    """CGAL's fairing of ``free`` vertices (``Polygon_mesh_processing::fair`` at its defaults:
    tangent continuity 1, its secure cotangent weights with Voronoi areas), solved in a fixed
    order.

    Each free vertex ``v`` satisfies ``(M M x)_v = 0`` with the other vertices fixed, where
    ``M = W (D - A)``: ``A_vu`` the edge's clamped cotangents, each bounded below by 0, halved
    and summed over the edge's faces; ``D`` their row sums; ``W_v = 1 / (2 a_v)`` with ``a_v``
    the mixed Voronoi area (Meyer et al.). CGAL builds the same system but numbers its unknowns
    by memory address, so its solution moves by an ULP from call to call; this one does not.

    Parameters
    ----------
    V : (n,3) float array
    F : (m,3) int array, oriented triangles (borders allowed)
    free : (j,) int array, the vertices to move (CGAL's ``vertices_out`` of the refinement)

    Returns
    -------
    (j,3) float64 array: the free vertices' faired positions, in the order of ``free``; their
    positions in ``V`` where the system is singular or its solution not finite (CGAL then
    also leaves them).
    """
    import scipy.sparse as sp
    from scipy.sparse.linalg import spsolve

    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    free = np.asarray(free, np.int64)
    n = len(V)
    if len(free) == 0:
        return np.zeros((0, 3))
    P0, P1, P2 = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    # the half-weight of each directed edge (a -> b) of a face: its opposite angle's cotangent
    cots = [_cot_clamped(P1, P2, P0), _cot_clamped(P2, P0, P1), _cot_clamped(P0, P1, P2)]
    heads = [F[:, 0], F[:, 1], F[:, 2]]
    tails = [F[:, 1], F[:, 2], F[:, 0]]
    a = np.concatenate(heads)
    b = np.concatenate(tails)
    half = np.maximum(np.concatenate(cots), 0.0) / 2.0
    H = sp.csr_matrix((half, (a, b)), shape=(n, n))           # H[a, b]: edge a -> b's face
    has = sp.csr_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    # around target v, the half-edge u -> v: 0 when it borders no face, else both halves
    Wt = (H + H.T).multiply(has)                              # Wt[u, v] for u -> v
    Adj = Wt.T.tocsr()                                        # Adj[v, u] = w(u -> v)
    # mixed Voronoi areas: a third of a non-obtuse face's cotangent-weighted edges at each corner
    area = topo.face_areas(V, F)
    corners = [(P0, P1, P2), (P1, P2, P0), (P2, P0, P1)]
    dots = [np.einsum("ij,ij->i", Q - C, R - C) for C, Q, R in corners]
    obtuse_at = [d < 0 for d in dots]
    obtuse = obtuse_at[0] | obtuse_at[1] | obtuse_at[2]
    vor = np.zeros(n)
    for k, (C, Q, R) in enumerate(corners):
        cq = _cot_clamped(R, Q, C)                            # the angle at Q
        cr = _cot_clamped(C, R, Q)                            # the angle at R
        ok = (cq * np.einsum("ij,ij->i", R - C, R - C) +
              cr * np.einsum("ij,ij->i", Q - C, Q - C)) / 8.0
        val = np.where(obtuse, np.where(obtuse_at[k], area / 2.0, area / 4.0), ok)
        vor += np.bincount(F[:, k], val, minlength=n)
    with np.errstate(divide="ignore"):
        w = np.where(vor != 0, 1.0 / (2.0 * vor), 0.0)
    M = sp.diags(w) @ (sp.diags(np.asarray(Adj.sum(1)).ravel()) - Adj)
    M2 = (M @ M).tocsr()
    is_free = np.zeros(n, bool)
    is_free[free] = True
    fixed = np.flatnonzero(~is_free)
    rows = M2[free]
    A = rows[:, free].tocsc()
    B = -(rows[:, fixed] @ V[fixed])
    try:
        X = spsolve(A, B)
    except RuntimeError:                                      # singular
        return V[free].copy()
    X = np.asarray(X, np.float64).reshape(len(free), 3)
    return X if np.isfinite(X).all() else V[free].copy()


def _first_border_halfedge(P, loop):
    """The border half-edge of ``loop`` (ids as set by :func:`fill_local`) that CGAL created
    first: where a whole-mesh fill, walking the half-edges in order, starts this hole. The
    triangulation's ties and the refinement follow the start, so the local fill starts there
    too."""
    b = len(loop)
    want = {(int(loop[(i + 1) % b]), int(loop[i])) for i in range(b)}   # border: i+1 -> i
    for h in P.halfedges():
        if h.is_border() and (h.opposite().vertex().id(), h.vertex().id()) in want:
            return h
    return None


def fill_local(Vs, Fs, loop, density: float, refine: bool = True):
    """Fill one hole of a small mesh with CGAL (module notes).

    Parameters
    ----------
    Vs : (k,3) float array, Fs : (m,3) int array
        The submesh around the hole (edge-manifold, consistently oriented).
    loop : (b,) int array
        The hole's boundary loop in local ids, following the face orientation.
    density : float
        CGAL's ``density_control_factor``.
    refine : bool
        False: the minimum-weight triangulation alone (``triangulate_hole``: no new vertex, no
        fairing), the most conservative fill.

    Returns
    -------
    P_new : (j,3) float64 array, the new vertices (local ids ``k .. k+j-1``)
    F_new : (t,3) int64 array, the new faces in local ids
    Empty arrays when CGAL returned no face.
    """
    import CGAL.CGAL_Polygon_mesh_processing as pmp
    from CGAL.CGAL_Kernel import Point_3
    from CGAL.CGAL_Polyhedron_3 import Polyhedron_3

    Vs = np.asarray(Vs, dtype=np.float64)
    Fs = np.asarray(Fs, dtype=np.int64)
    P = Polyhedron_3()
    pmp.polygon_soup_to_polygon_mesh([Point_3(*p) for p in Vs.tolist()], Fs.tolist(), P)
    if P.size_of_vertices() != len(Vs) or P.size_of_facets() != len(Fs):
        raise FillError("CGAL could not read the hole's surroundings as a polyhedral surface "
                        "(non-manifold or inconsistently oriented input)")
    handles = list(P.vertices())                  # CGAL keeps the soup's vertex order
    for i, v in enumerate(handles):
        v.set_id(i)
    k = len(Vs)
    h = _first_border_halfedge(P, loop)
    if h is None:
        raise FillError("the hole's boundary is not a border of its surroundings")
    faces_out, verts_out = [], []
    if refine:                  # CGAL's refinement, then its fairing in a fixed order (module notes)
        pmp.triangulate_and_refine_hole(P, h, faces_out, verts_out, float(density))
    else:
        pmp.triangulate_hole(P, h, faces_out)
    for j, v in enumerate(verts_out):
        v.set_id(k + j)
    P_new = np.array([[v.point().x(), v.point().y(), v.point().z()] for v in verts_out],
                     dtype=np.float64).reshape(-1, 3)
    tris = []
    for f in faces_out:
        e = f.halfedge()
        tris.append((e.vertex().id(), e.next().vertex().id(), e.next().next().vertex().id()))
    F_new = np.array(tris, dtype=np.int64).reshape(-1, 3)
    if len(P_new):
        P_new = fair_vertices(np.vstack([Vs, P_new]), np.concatenate([Fs, F_new]),
                              np.arange(k, k + len(P_new)))
    return P_new, F_new


def _fill_child(conn, Vs, Fs, loop, density, refine):
    try:
        conn.send(("ok", fill_local(Vs, Fs, loop, density, refine=refine)))
    except Exception as exc:  # noqa: BLE001 - reported to the parent
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    conn.close()


def _fill_guarded(Vs, Fs, loop, density, time_limit_s: float, refine: bool = True):
    """:func:`fill_local` in a child process killed after ``time_limit_s``; ``None`` on
    timeout."""
    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe(duplex=False)
    p = ctx.Process(target=_fill_child, args=(child, Vs, Fs, loop, density, refine), daemon=True)
    p.start()
    child.close()
    try:
        if not parent.poll(time_limit_s):
            return None
        status, value = parent.recv()
    except EOFError:                               # the child died (a crash in CGAL)
        status, value = "error", "CGAL's fill crashed"
    finally:
        if p.is_alive():
            p.kill()
        p.join()
    if status == "error":
        raise FillError(value)
    return value


def fill_hole(V, F, vf, loop, *, density: float, rings: int = 2, guard_edges: int = 500,
              time_limit_s: float = 10.0, refine: bool = True):
    """Fill the hole bounded by ``loop`` (global ids) on its neighbourhood.

    Returns
    -------
    P_new : (j,3) new vertex positions; F_new : (t,3) new faces, with original vertices in
    global ids and new vertex ``i`` as ``-1 - i``; how : ``"cgal"``, ``"fan"`` or ``"timeout"``.
    """
    loop = np.asarray(loop, dtype=np.int64)
    faces = topo.vertex_ring_faces(F, vf, loop, rings)
    Vs, Fs, vid = topo.submesh(V, F, faces)
    loc = topo.local_ids(vid, loop)                  # (loop vertices keep their ids below)
    if topo.vertex_fans(Fs, len(Vs)).max() > 1:      # a pinch on the region's outer border
        Vs, Fs, src = topo.split_nonmanifold_vertices(Vs, Fs)
        vid = vid[src]
    k = len(Vs)
    how = "cgal"
    try:
        if len(loop) > guard_edges:
            res = _fill_guarded(Vs, Fs, loc, density, time_limit_s, refine)
            if res is None:
                return None, None, "timeout"
        else:
            res = fill_local(Vs, Fs, loc, density, refine=refine)
        P_new, F_new = res
    except (FillError, RuntimeError) as exc:
        P_new, F_new, how = np.zeros((0, 3)), np.zeros((0, 3), np.int64), f"fan ({exc})"
    if len(F_new) == 0:
        c, fan = fan_fill(Vs, loc)
        P_new, F_new = c[None], fan
        how = how if how != "cgal" else "fan"
    if len(loop) == 3 and len(F_new) == 1:
        tri = np.sort(F_new[0])
        if (np.sort(Fs, 1) == tri).all(1).any():
            raise FillError("a filled hole would repeat an input face: a hole bounded by three "
                            "edges of one triangle (a lone triangle, or a strip of one face) "
                            "leaves nothing to fill")
    is_new = F_new >= k
    out = np.where(is_new, -1 - (F_new - k), vid[np.minimum(F_new, k - 1)])
    return P_new, out, how


def liepa_fill(V, F, *, density: float = 2 ** 0.5, holes=None, skip_reasons=None,
               rings: int = 2, guard_edges: int = 500, time_limit_s: float = 10.0,
               loops=None) -> Fill:
    """Fill the holes of ``(V, F)`` (see module notes).

    Parameters
    ----------
    density : float
        CGAL's ``density_control_factor`` (its default, sqrt(2)); smaller values give coarser
        fills (the coarse level of the coarse-to-fine repair).
    holes : sequence of int, optional
        Indices (into ``loops``) of the holes to fill; default all.
    skip_reasons : dict, optional
        ``{loop index: reason}`` for the holes left open on purpose (copied into ``skipped``).
    rings : int
        Rings of faces around a loop that CGAL sees.
    guard_edges, time_limit_s : loops longer than ``guard_edges`` are filled in a child process
        killed after ``time_limit_s`` seconds (module notes).
    loops : list of arrays, optional
        ``topology.boundary_loops(F)``, when the caller already has them.

    Returns
    -------
    Fill, with ``holes[i] = {"loop_index", "loops": [loop], "faces": new face ids, "vertices":
    new vertex ids}`` in the order of ``holes`` (loop order by default).

    A hole that cannot be filled (bounded by the three edges of one triangle: its fill would
    repeat that face) is left open and listed in ``skipped`` with the reason; the others are
    filled.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    loops = topo.boundary_loops(F) if loops is None else loops
    n, m = len(V), len(F)
    which = list(range(len(loops))) if holes is None else [int(i) for i in holes]
    skip = dict(skip_reasons or {})
    skipped = [{"loop_index": i, "edges": int(len(loops[i])), "reason": skip.get(i, "not selected")}
               for i in range(len(loops)) if i not in set(which)]
    if not which:
        return Fill(V.copy(), F.copy(), n, m, [], [], skipped, loops)
    vf = topo.vertex_faces(F, n)
    q = FILL_QUANTUM * float(np.linalg.norm(np.ptp(V, 0)) or 1.0)
    newV, newF, holes_out, warnings = [], [], [], []
    nv, nf = n, m
    for i in which:
        lp = loops[i]
        try:
            P_new, F_loc, how = fill_hole(V, F, vf, lp, density=density, rings=rings,
                                          guard_edges=guard_edges, time_limit_s=time_limit_s)
        except FillError as exc:                        # nothing to fill: left open, locally
            skipped.append({"loop_index": i, "edges": int(len(lp)), "reason": f"{exc}; left open"})
            warnings.append(f"hole {i}: {exc}; left open")
            continue
        if how == "timeout":
            reason = (f"CGAL's triangulation of this {len(lp)}-edge hole ran over "
                      f"{time_limit_s:g} s; left open (raise repair.fill_time_limit_s, or close "
                      f"it with repair.max_hole_edges and another tool)")
            skipped.append({"loop_index": i, "edges": int(len(lp)), "reason": reason})
            warnings.append(f"hole {i}: {reason}")
            continue
        if how != "cgal":
            warnings.append(f"hole {i} with {len(lp)} boundary vertices: CGAL could not fill "
                            f"it, fan-filled" + (f": {how[5:-1]}" if how.startswith("fan (") else ""))
        P_new = np.round(P_new / q) * q
        F_glob = np.where(F_loc < 0, nv + (-1 - F_loc), F_loc)
        holes_out.append({"loop_index": i, "loops": [lp], "faces": np.arange(nf, nf + len(F_glob)),
                          "vertices": np.arange(nv, nv + len(P_new))})
        newV.append(P_new)
        newF.append(F_glob)
        nv += len(P_new)
        nf += len(F_glob)
    release_heap()                      # the holes' solves leave freed memory scattered
    V_out = np.vstack([V, *newV]) if newV else V.copy()
    F_out = np.concatenate([F, *newF]) if newF else F.copy()
    skipped.sort(key=lambda s: s["loop_index"])
    return Fill(V_out, F_out, n, m, holes_out, warnings, skipped, loops)


def polygon_triangulation(Q, spacing: float | None = None):
    """The constrained Delaunay triangulation of the simple polygon ``Q`` ``(b,2)`` (CGAL's
    ``Constrained_Delaunay_triangulation_2``), with, when ``spacing`` is given, the points of a
    triangular lattice of that spacing inside it (none closer than half a spacing to a polygon
    vertex), so that the triangles are about ``spacing`` wide rather than needles from side to
    side.

    Returns
    -------
    S : (j,2) the interior points added (ids ``b .. b+j-1``)
    T : (t,3) int64 vertex ids, each triangle counter-clockwise
    None when the polygon is not simple (its edges cross, or it repeats a point).
    """
    from CGAL.CGAL_Kernel import Point_2
    from CGAL.CGAL_Triangulation_2 import Constrained_Delaunay_triangulation_2

    Q = np.asarray(Q, np.float64)
    b = len(Q)
    S = np.zeros((0, 2))
    if spacing is not None and spacing > 0:
        lo, hi = Q.min(0), Q.max(0)
        ys = np.arange(lo[1] + spacing / 2, hi[1], spacing * 3 ** 0.5 / 2)
        xs = [np.arange(lo[0] + (k % 2) * spacing / 2, hi[0], spacing) for k in range(len(ys))]
        S = np.c_[np.concatenate(xs), np.repeat(ys, [len(x) for x in xs])] if len(ys) else S
        if len(S):
            from scipy.spatial import cKDTree

            S = S[_inside(Q, S)]
            S = S[cKDTree(Q).query(S)[0] > spacing / 2]
    pts = np.concatenate([Q, S])
    key = {(float(x), float(y)): i for i, (x, y) in enumerate(pts.tolist())}
    if len(key) != len(pts):
        return None
    t = Constrained_Delaunay_triangulation_2()
    vh = [t.insert(Point_2(x, y)) for x, y in Q.tolist()]
    for i in range(b):
        t.insert_constraint(vh[i], vh[(i + 1) % b])
    for x, y in S.tolist():
        t.insert(Point_2(x, y))
    if t.number_of_vertices() != len(pts):          # crossing edges got a point of their own
        return None
    tri = []
    for f in t.finite_faces():
        ids = []
        for j in range(3):
            p = f.vertex(j).point()
            ids.append(key.get((p.x(), p.y()), -1))
        tri.append(ids)
    T = np.array(tri, np.int64).reshape(-1, 3)
    if (T < 0).any():
        return None
    T = T[_inside(Q, pts[T].mean(1))]
    e1, e2 = pts[T[:, 1]] - pts[T[:, 0]], pts[T[:, 2]] - pts[T[:, 0]]
    cw = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    T[cw] = T[cw][:, ::-1]
    if len(T) != b - 2 + 2 * len(S):                # (Euler: a disk with j inner points)
        return None
    return S, T


def _inside(Q, X):
    """Whether the points ``X`` ``(k,2)`` lie inside the polygon ``Q`` (even-odd rule)."""
    a, b = Q, np.roll(Q, -1, 0)
    out = np.zeros(len(X), bool)
    for s in range(0, len(X), 1024):
        x, y = X[s:s + 1024, :1], X[s:s + 1024, 1:]
        up = (a[:, 1] <= y) != (b[:, 1] <= y)
        xc = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / np.where(
            b[:, 1] == a[:, 1], 1.0, b[:, 1] - a[:, 1])
        out[s:s + 1024] = ((up & (x < xc)).sum(1) % 2) == 1
    return out


def cap_frame(P):
    """The direction a cap of the loop ``P`` ``(b,3)`` faces, away from the surface it bounds,
    and two axes across it: ``(d, e1, e2)``, unit vectors, ``e1 x e2 = d``. ``d`` is minus the
    loop's vector area (which equals the surface's, by Stokes), so a height field's border caps
    downward, below its normals. None when the loop has no vector area (folded onto itself)."""
    P = np.asarray(P, np.float64)
    a = vector_area(P)
    size = float(np.ptp(P, 0).max()) if len(P) else 0.0
    if not np.isfinite(a).all() or not np.linalg.norm(a) > 1e-12 * size ** 2:
        return None                                 # a loop folded onto itself
    d = -a / float(np.linalg.norm(a))
    e1 = np.cross(d, [1.0, 0.0, 0.0] if abs(d[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    return d, e1, np.cross(d, e1)


def _spacing(P):
    return float(np.linalg.norm(np.roll(P, -1, 0) - P, axis=1).mean())


def _projected(P):
    """The loop ``P`` projected across :func:`cap_frame`'s direction and triangulated with inner
    points one mean loop edge apart: ``(d, e1, e2, S, T)`` as :func:`cap_frame` and
    :func:`polygon_triangulation` give them, or None."""
    frame = cap_frame(P)
    if frame is None:
        return None
    d, e1, e2 = frame
    got = polygon_triangulation(np.stack([P @ e1, P @ e2], 1), _spacing(P))
    return None if got is None else (d, e1, e2, *got)


def planar_cap(P):
    """A cap of the loop ``P`` ``(b,3)`` over its projection across :func:`cap_frame`'s
    direction ``d``: the projection triangulated with inner points about one loop edge apart
    (:func:`polygon_triangulation`), each lifted along ``d`` to the harmonic interpolation of
    the loop's heights (flat for a planar loop), and oriented as a fill of the loop (each loop
    edge ``i -> i+1`` run backwards). Returns ``(P_new, T)``: the new vertices (local ids
    ``b ..``) and the faces; None when the projection is not a simple polygon."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import spsolve

    P = np.asarray(P, np.float64)
    b = len(P)
    got = _projected(P)
    if got is None:
        return None
    d, e1, e2, S, T = got
    h = P @ d
    if len(S):
        E = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
        n = b + len(S)
        A = sp.coo_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n)).tocsr()
        A = ((A + A.T) > 0).astype(np.float64)
        L = sp.diags(np.asarray(A.sum(1)).ravel()) - A
        Lii, Lib = L[b:, b:], L[b:, :b]
        hs = spsolve(Lii.tocsc(), -Lib @ h)
        P_new = S[:, :1] * e1 + S[:, 1:] * e2 + np.asarray(hs).reshape(-1, 1) * d
    else:
        P_new = np.zeros((0, 3))
    return P_new, _as_fill(T, b)


def _as_fill(T, b: int):
    """``T`` turned, if needed, so that it runs the loop's edge ``0 -> 1`` backwards."""
    has = lambda u, v: ((T == u) & (np.roll(T, -1, 1) == v)).any()    # noqa: E731
    return T if has(1, 0) else T[:, ::-1]


def extruded_cap(P, level: float, max_levels: int = 32):
    """A cap of the loop ``P`` ``(b,3)`` that goes down to the plane ``x . d = level`` along
    :func:`cap_frame`'s direction ``d`` and closes there: walls from each loop edge to its
    projection, and the projection's triangulation as a floor (a scanned terrain or open shell
    made a solid, as a slicer would). ``level`` at or beyond the surface's extent along ``d``
    keeps the walls and the floor off the surface when the surface lies over the loop's
    projection. The walls are cut in rows about one loop edge high (at most ``max_levels``), and
    the floor has inner points as far apart (:func:`polygon_triangulation`), so no triangle is a
    needle.

    Returns
    -------
    B : (j,3) new vertices, local ids ``b .. b+j-1``
    T : (t,3) faces in local ids (the loop ``0 .. b-1``)
    None when the projection is not a simple polygon.
    """
    P = np.asarray(P, np.float64)
    b = len(P)
    got = _projected(P)
    if got is None:
        return None
    d, e1, e2, S, Tf = got
    h = _spacing(P)
    depth = level - P @ d                           # (b,) >= 0 below the surface
    k = int(np.clip(np.ceil(depth.max() / max(h, 1e-300)), 1, max_levels))
    rows = [P + (depth * (r / k))[:, None] * d for r in range(1, k + 1)]
    inner = S[:, :1] * e1 + S[:, 1:] * e2 + level * d
    B = np.concatenate(rows + [inner])
    i = np.arange(b)
    j = (i + 1) % b
    walls = []
    for r in range(k):                              # row r (the loop for r = 0) to row r + 1
        top, bot = r * b, (r + 1) * b
        walls += [np.stack([top + j, top + i, bot + i], 1), np.stack([top + j, bot + i, bot + j], 1)]
    Tf = _as_fill(Tf, b)
    floor = np.where(Tf < b, Tf + k * b, Tf - b + (k + 1) * b)   # (the last row, then inner)
    return B, np.concatenate(walls + [floor])


def whole_mesh_fill(V, F, density: float = 2 ** 0.5):
    """The reference coarse fill: CGAL's ``triangulate_refine_and_fair_hole`` on the whole mesh,
    every border filled in turn (each later hole sees the earlier ones' fills), as a user of CGAL
    would call it. Minutes on a scan (the Polyhedron of the whole mesh); :func:`liepa_fill` is
    the fast fill, this is what it is measured against.

    Returns
    -------
    V2 : (n+k,3) the input's vertices first, then the new ones
    F2 : (m',3) every face, the input's and the fills' (CGAL's order)
    """
    import CGAL.CGAL_Polygon_mesh_processing as pmp
    from CGAL.CGAL_Kernel import Point_3
    from CGAL.CGAL_Polyhedron_3 import Polyhedron_3

    V = np.asarray(V, np.float64)
    P = Polyhedron_3()
    pmp.polygon_soup_to_polygon_mesh([Point_3(*p) for p in V.tolist()],
                                     np.asarray(F, np.int64).tolist(), P)
    if P.size_of_vertices() != len(V):
        raise FillError("CGAL could not read the mesh as a polyhedral surface")
    for i, v in enumerate(P.vertices()):
        v.set_id(i)
    n = len(V)
    new = []
    while True:
        h = next((h for h in P.halfedges() if h.is_border()), None)
        if h is None:
            break
        faces_out, verts_out = [], []
        pmp.triangulate_refine_and_fair_hole(P, h, faces_out, verts_out, float(density))
        if not faces_out:
            raise FillError("CGAL could not fill a hole of the mesh")
        for v in verts_out:
            v.set_id(n + len(new))
            new.append([v.point().x(), v.point().y(), v.point().z()])
    tris = []
    for f in P.facets():
        e = f.halfedge()
        tris.append((e.vertex().id(), e.next().vertex().id(), e.next().next().vertex().id()))
    V2 = np.vstack([V, np.array(new, np.float64).reshape(-1, 3)])
    return V2, np.array(tris, np.int64).reshape(-1, 3)

"""The editable mesh of :mod:`srcurvann.repair.resolve`: faces die and are added, new vertices
are appended, and one face index (:class:`~srcurvann.repair.validate.FaceIndex`) follows every
change, so the resolution of crossing fills, the sheets' plates and the joins of parts
(:mod:`srcurvann.repair.parts`) share one surface and one index.
"""
from __future__ import annotations

import numpy as np

from srcurvann.mesh import topology as topo
from srcurvann.repair.validate import FaceIndex, crossing_pairs
from srcurvann.roi.fill import FillError, cap_frame, extruded_cap, fill_hole, planar_cap
from srcurvann.roi.holes import point_diameter

UNTANGLE_ITERS = 10      # smoothing half steps for a fill folded onto itself
COARSER = 0.8            # the second density a refill tries (the coarse-to-fine repair's)
PINCH_PASSES = 8          # rounds of taking the faces at a pinched vertex of a removal's border
CAP_MARGIN = 0.05         # an extruded cap's floor lies this share of the loop's diameter past
#                           the surface
PIECE = -2                # the owner of a piece of an input face cut by a join (no fill's)


class Surface:
    """The editable mesh: faces die and are added, new vertices are appended; ``index`` follows
    every change, ``owner`` names the hole (its first, for a merged site) of every fill face."""

    def __init__(self, V, F, m0: int, holes: list, quantum: float):
        self._V = np.asarray(V, np.float64).copy()   # (buffers that grow by doubling: a scan
        self._F = np.asarray(F, np.int64).copy()     # with many crossing holes copies nothing
        self.nV, self.nF = len(self._V), len(self._F)  # per fill)
        self.m0 = m0
        self.q = quantum
        self.index = FaceIndex(self.V, self.F)
        self._vf = None
        self._area = None
        self.n_vertices = len(self.V)
        self.n_indexed = len(self.F)              # faces the vertex-face index covers
        self.extra = {}                           # vertex -> faces added since
        self._owner = np.full(len(self.F), -1, np.int64)
        for hi, h in enumerate(holes):
            self._owner[np.asarray(h["faces"], np.int64)] = hi

    V = property(lambda self: self._V[:self.nV])
    F = property(lambda self: self._F[:self.nF])
    owner = property(lambda self: self._owner[:self.nF])

    @property
    def alive(self):
        return self.index.alive

    @property
    def vf(self):
        """The vertex-face index of the faces at the start (built when first needed: a mesh
        whose fills cross nothing never pays for it)."""
        if self._vf is None:
            self._vf = topo.vertex_faces(self.F[:self.n_indexed], self.n_vertices)
        return self._vf

    def faces_at(self, verts):
        """The live faces with a vertex in ``verts``: sorted ids."""
        verts = np.unique(np.asarray(verts, np.int64))
        got = [topo.gather_rows(*self.vf, verts[verts < self.n_vertices])]
        if self.extra:
            got += [np.asarray(self.extra[v], np.int64) for v in verts.tolist() if v in self.extra]
        f = np.unique(np.concatenate(got))
        return f[self.alive[f]]

    def add(self, P_new, F_glob, owner, snap: bool = True):
        """Append new vertices ``P_new`` (with ``snap``, rounded to the fill quantum) and faces
        ``F_glob`` (new vertex ``i`` as ``-1 - i``), owned by ``owner`` (a hole, ``PIECE``, or
        one per face): the new face ids."""
        nv = self.nV
        P_new = np.asarray(P_new, np.float64).reshape(-1, 3)
        if snap:
            P_new = np.round(P_new / self.q) * self.q
        F_glob = np.where(F_glob < 0, nv + (-1 - F_glob), F_glob)
        ids = np.arange(self.nF, self.nF + len(F_glob))
        self._V = _grown(self._V, nv + len(P_new))
        self._F = _grown(self._F, self.nF + len(F_glob))
        self._owner = _grown(self._owner, self.nF + len(F_glob))
        self._V[nv:nv + len(P_new)] = P_new
        self._F[self.nF:self.nF + len(F_glob)] = F_glob
        self._owner[self.nF:self.nF + len(F_glob)] = owner
        self.nV, self.nF = nv + len(P_new), self.nF + len(F_glob)
        for f, tri in zip(ids.tolist(), F_glob.tolist()):
            for v in tri:
                self.extra.setdefault(v, []).append(f)
        self.index.add(self.V, self.F)
        return ids

    def input_area(self) -> float:
        """The input faces' total area (computed once)."""
        if self._area is None:
            self._area = float(topo.face_areas(self.V, self.F[:self.m0]).sum())
        return self._area

    def crossing(self, faces, by_position: bool = False, touch: float = 0.0):
        return crossing_pairs(self.V, self.F, faces, self.index, by_position=by_position,
                              touch=touch)

    def fill(self, loop, density: float, refine: bool, time_limit_s: float, owner: int,
             rings: int = 2):
        """Fill ``loop`` on its live neighbourhood (Liepa's fill, or with ``refine`` False the
        triangulation alone): the new face ids, or None when CGAL cannot."""
        near = self.faces_at(loop)
        for _ in range(rings):
            near = self.faces_at(np.unique(self.F[near]))
        Vs, Fs, vid = topo.submesh(self.V, self.F, near)
        vfs = topo.vertex_faces(Fs, len(Vs))
        try:
            P_new, F_loc, how = fill_hole(Vs, Fs, vfs, topo.local_ids(vid, loop),
                                          density=density, rings=rings,
                                          time_limit_s=time_limit_s, refine=refine)
        except FillError:
            return None
        if how != "cgal" or F_loc is None:
            return None
        return self.add(P_new, np.where(F_loc < 0, F_loc, vid[np.maximum(F_loc, 0)]), owner)

    def cap(self, loop, owner: int, extrude: bool):
        """A cap of ``loop`` that crosses nothing: the one over its projection
        (:func:`srcurvann.roi.fill.planar_cap`), else, with ``extrude``, walls down to a floor
        beyond the surface (:func:`srcurvann.roi.fill.extruded_cap`, the floor ``CAP_MARGIN``
        of the loop's diameter past the last vertex). ``(face ids, how)`` or ``(None, None)``."""
        P = self.V[loop]
        b = len(loop)
        tries = [("a cap over the loop's projection", lambda: planar_cap(P))]
        if extrude:
            def walls():
                frame = cap_frame(P)
                if frame is None:
                    return None
                d = frame[0]
                used = np.unique(self.F[self.alive])
                level = float((self.V[used] @ d).max()) + CAP_MARGIN * point_diameter(P)
                return extruded_cap(P, level)
            tries.append(("walls down to a floor beyond the surface (an open border)", walls))
        for how, make in tries:
            got = make()
            if got is None:
                continue
            B, T = got
            ids = self.add(B, np.where(T < b, loop[np.minimum(T, b - 1)], -1 - (T - b)), owner)
            if not len(self.crossing(ids)[0]):
                return ids, how
            self.index.kill(ids)
        return None, None

    def untangle(self, faces, free=None, iters: int = UNTANGLE_ITERS):
        """Uniform Laplacian smoothing of the vertices ``free`` (default: those the fill
        ``faces`` added) over the fill, its loop fixed, ``iters`` half steps: a faired fill
        folded onto itself unfolds."""
        Fs = self.F[faces]
        free = np.unique(Fs[Fs >= self.n_vertices] if free is None else free)
        if not len(free):
            return
        E = np.concatenate([Fs[:, [0, 1]], Fs[:, [1, 2]], Fs[:, [2, 0]]])
        E = np.concatenate([E, E[:, ::-1]])
        E = E[np.isin(E[:, 0], free)]
        row = np.searchsorted(free, E[:, 0])
        deg = np.bincount(row, minlength=len(free)).astype(np.float64)
        for _ in range(iters):
            mean = np.zeros((len(free), 3))
            np.add.at(mean, row, self.V[E[:, 1]])
            self.V[free] = 0.5 * self.V[free] + 0.5 * mean / deg[:, None]
        self.index.add(self.V, self.F, faces)

    def fill_checked(self, loop, density, time_limit_s, owner):
        """A fill of ``loop`` that crosses nothing, the first of: Liepa's, Liepa's at the
        coarse density ``COARSER`` (fewer, larger faces: a faired fill that folds onto itself
        often does not at that density), the triangulation alone, the cap over its projection.
        ``(face ids, True)``; else the first one tried, left in place, and False (its crossings
        seed the next round)."""
        first = None
        tries = [lambda: self.fill(loop, density, True, time_limit_s, owner),
                 lambda: self.fill(loop, COARSER, True, time_limit_s, owner),
                 lambda: self.fill(loop, density, False, time_limit_s, owner),
                 lambda: self.cap(loop, owner, False)[0]]
        for make in tries:
            faces = make()
            if faces is None:
                continue
            a, b = self.crossing(faces)
            if len(a) and np.isin(b, faces).all():       # a fold of its own: smooth it out
                self.untangle(faces)
                a, b = self.crossing(faces)
            if not len(a):
                if first is not None:
                    self.index.kill(first)
                return faces, True
            if first is None:
                first = faces
            else:
                self.index.kill(faces)
        return (first if first is not None else np.zeros(0, np.int64)), False


def _grown(a, n: int):
    """``a`` with room for ``n`` rows (doubling), its rows kept."""
    if n <= len(a):
        return a
    out = np.zeros((max(n, 2 * len(a)),) + a.shape[1:], a.dtype)
    out[:len(a)] = a
    return out


def crossed_by_site(S: Surface, sites: list) -> list:
    """Per site, the live faces its live fill faces cross (one query for all sites)."""
    none = np.zeros(0, np.int64)
    fills = [np.concatenate(s["fills"]) if s["fills"] else none for s in sites]
    fills = [f[S.alive[f]] for f in fills]
    if not sites:
        return []
    of = np.repeat(np.arange(len(sites)), [len(f) for f in fills])
    flat = np.concatenate(fills)
    a, b = S.crossing(flat)
    if not len(a):
        return [none for _ in sites]
    order = np.argsort(flat, kind="stable")
    at = of[order[np.searchsorted(flat, a, sorter=order)]]
    return [b[at == i] for i in range(len(sites))]

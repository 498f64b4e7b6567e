"""Fills that cross the surface or themselves, resolved as MeshFix does (Attene 2010, "A
lightweight approach to repairing digitized polygon meshes") instead of left open.

A hole whose fill crosses (:func:`srcurvann.repair.validate.crossing_pairs`) is tried in turn:

1. Liepa's positions, when the fill was deformed; a fill that crosses only itself (a faired fill
   folded over) is smoothed (:meth:`_Surface.untangle`);
2. the minimum-weight triangulation of its loop alone (no new vertex), which keeps every input
   face; then a cap over the loop's projection, and for an open border (a loop bounding a
   quarter or more of the surface's area) walls down to a floor past the surface;
3. up to ``rounds`` rounds of removal: the fill goes, and with it the input faces it crosses
   (the faces around its loop when it crosses only fills); the hole, merged with what was
   removed, is filled again (:meth:`_Surface.fill_checked`) and checked again. Each later round
   adds ``ring`` rings of faces around everything removed so far, so a fill that keeps crossing
   eats further into what it crosses, until it fits or the removal reaches ``max_share`` of
   the input's area;
4. where every round failed and the fill crosses another part (a CAD soup's eyeball in its
   socket: no surface spanning the loop misses it), the removals are undone and the parts,
   closed by their first fills, are replaced by their boolean union (:func:`_join`,
   :mod:`srcurvann.repair.join`). Removal comes first: where it works it keeps the parts as
   they are. A part that encloses no volume (a sheet: a decal, a blade modelled by one side),
   which every fill lies on and which a union deletes, is first given a thickness
   (:func:`_thicken`, ``sheet_thickness``).

Removed input faces on another sheet (the fill went through a nearby part of the surface) open a
hole of their own there, filled in the same round. Holes whose removals touch are merged into one
*site*, and a site succeeds or fails as a whole: when its last round still crosses, its removed
input faces are put back and its holes stay open with the reason, so a failure loses nothing.
The original vertices never move; a vertex whose faces were all removed stays in the vertex
array (its row, and every attribute row, keeps its id) without faces.

Faces around a loop left open on purpose (``protected``: ``--keep-border``, the size limits, a
fill that ran over its time limit) are never removed, so such a loop is never merged into a fill.
A removal whose border would pass twice through a vertex (two fans meeting at a point) also
takes that vertex's remaining input faces, so every loop is simple. All the work is local to the
sites: one face index for the mesh (:class:`~srcurvann.repair.validate.FaceIndex`), updated as
faces go and come.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from srcurvann.mesh import topology as topo
from srcurvann.repair.join import FLAT, TOUCH, JoinError, part_volumes, thicken, union_parts
from srcurvann.repair.validate import FaceIndex, crossing_pairs
from srcurvann.roi.fill import (FILL_QUANTUM, FillError, cap_frame, extruded_cap, fill_hole,
                                planar_cap)
from srcurvann.roi.holes import point_diameter, vector_area

UNTANGLE_ITERS = 10      # smoothing half steps for a fill folded onto itself
COARSER = 0.8            # the second density a refill tries (the coarse-to-fine repair's)
PINCH_PASSES = 8          # rounds of taking the faces at a pinched vertex of a removal's border
CAP_MARGIN = 0.05         # an extruded cap's floor lies this share of the loop's diameter past
#                           the surface
BORDER_SHARE = 0.25       # a loop whose vector area is this share of the surface's area is a
#                           border (an open shell's, a terrain's): it may be capped by walls
PIECE = -2                # the owner of a piece of an input face cut by a join (no fill's)
JOIN_GROW = 4             # rounds of adding to a join the parts its parts run through


@dataclass
class Resolved:
    """What :func:`resolve_crossings` returns (positions in the frame it was given)."""
    V: np.ndarray                 # (n'',3): the input's vertices first, unchanged, then the new
    F: np.ndarray                 # (m'',3): the input faces kept, in order, then the new faces
    m_kept: int                   # how many of F's rows are input faces
    skipped: list                 # holes left open: loop_index, edges, reason
    removed_faces: int = 0        # input faces removed to resolve crossings
    removed_area: float = 0.0     # their area
    sites: list = field(default_factory=list)   # per resolved site: holes, rounds, removed faces
    changed: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # vertices of
    #                                                        the input faces removed
    filled: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))  # (m'',) the fills'
    #                      faces (not input faces, nor pieces of input faces a join cut)
    joined: dict = field(default_factory=dict)   # parts joined, input faces they replaced


class _Surface:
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


def _is_border(S: _Surface, loop) -> bool:
    """Whether ``loop`` bounds most of the surface's projected area: its vector area (the
    surface's, by Stokes) is at least ``BORDER_SHARE`` of the input's area. A hole in a closed
    object bounds a small share of it; an open shell's or a terrain's border most of it."""
    a = float(np.linalg.norm(vector_area(S.V[loop])))
    total = S.input_area()
    return bool(total > 0 and a >= BORDER_SHARE * total)


def _loops_of(S: _Surface, D):
    """The border loops of the dead faces ``D``: ``(loops, pinched vertices)``; where a vertex
    starts two border half-edges (a pinch) the loops are not traced."""
    RV = np.unique(S.F[D])
    B = topo.boundary_halfedges(S.F[S.faces_at(RV)])
    B = B[np.isin(B, RV).all(1)]
    starts, c = np.unique(B[:, 0], return_counts=True)
    if (c > 1).any():
        return [], starts[c > 1]
    try:
        return topo.halfedge_loops(B), np.zeros(0, np.int64)
    except topo.LoopError:
        return [], np.unique(B)


def _components(F, D):
    """Components of the faces ``D`` joined by shared vertices: a label per face of ``D``."""
    if not len(D):
        return np.zeros(0, np.int64)
    verts, inv = np.unique(F[D].reshape(-1), return_inverse=True)
    rows = np.repeat(np.arange(len(D)), 3)
    M = sp.coo_matrix((np.ones(len(rows)), (rows, inv.reshape(-1))),
                      shape=(len(D), len(verts))).tocsr()
    return connected_components(M @ M.T, directed=False)[1]


def _site(hi: int, hole) -> dict:
    return {"holes": {hi}, "fills": [np.asarray(hole["faces"], np.int64)],
            "loops": list(hole["loops"]), "removed": np.zeros(0, np.int64)}


def resolve_crossings(V, F, n_original: int, m_original: int, holes: list, records: list,
                      warnings: list, *,
                      fill_positions=None, protected=None, skipped=None, rounds: int = 4,
                      ring: int = 1, max_share: float = 0.05, density: float = 2 ** 0.5,
                      time_limit_s: float = 10.0, join: str = "parts",
                      join_max_faces: int = 200_000, sheet_thickness: float = 0.001):
    """Resolve every fill of ``holes`` that crosses the surface or itself (module notes).

    Parameters
    ----------
    V : (n,3) float array, the repaired positions (the input's ``n_original`` vertices, then
        the fills')
    F : (m,3) int array, the input's ``m_original`` faces first, then the fills'
    holes : list of dicts with ``faces``, ``vertices`` (ids into ``F`` and ``V``) and ``loops``
    records : one repair record per hole (``loop_index``, ``edges``, ``deformed``), updated
    warnings : list, appended to
    fill_positions : (n,3) array, optional: Liepa's positions of the fills' vertices, given back
        to a deformed fill that crosses before anything else is tried
    protected : (k,) int array, vertices of loops left open on purpose
    skipped : list of the holes left open before (copied into ``Resolved.skipped``)
    rounds, ring : rounds of removal, and the rings of faces each round after the first adds
        around what was removed
    max_share : a site removes at most this share of the input's area (beyond its first round)
    density, time_limit_s : the refill's CGAL density and its time limit for long loops
    join : when every round failed, ``"parts"``: a fill that crosses another part (an
        edge-connected component of its own), or whose removal reached one, joins the parts by
        a boolean union (:func:`_join`); ``"all"``: any such fill, its own part made one by the
        union; ``"none"``: never. Only for parts of at most ``join_max_faces`` faces in all
    sheet_thickness : when every round failed on a part that encloses no volume (a sheet whose
        fills lie on it), the sheet is given this thickness, a share of the bounding box's
        diagonal (:func:`_thicken`), and joined where it crosses another part; 0: never

    Returns
    -------
    Resolved
    """
    V = np.asarray(V, np.float64)
    skipped = list(skipped or [])
    if not holes:
        return Resolved(V, np.asarray(F, np.int64), m_original, skipped,
                        filled=np.arange(len(F)) >= m_original)
    S = _Surface(V, F, m_original, holes,
                 FILL_QUANTUM * float(np.linalg.norm(np.ptp(V, 0)) or 1.0))
    guard = np.zeros(len(V), bool)
    if protected is not None and len(protected):
        guard[np.asarray(protected, np.int64)] = True
    bad = []
    for hi, hole in enumerate(holes):
        rec, faces = records[hi], np.asarray(hole["faces"], np.int64)
        a, b = S.crossing(faces)
        if not len(a):
            continue
        if rec.get("deformed") and fill_positions is not None:
            vs = np.asarray(hole["vertices"], np.int64)
            S.V[vs] = fill_positions[vs]
            S.index.add(S.V, S.F, faces)
            a, b = S.crossing(faces)
            if not len(a):
                rec.update(deformed=False, reason="its deformed fill crossed the surface; "
                                                  "kept Liepa's fill")
                warnings.append(f"hole {hi}: coarse fill only: {rec['reason']}")
                continue
        rec["deformed"] = False
        if np.isin(b, faces).all():                # a fold of its own: smooth it out
            vs = np.asarray(hole["vertices"], np.int64)
            before = S.V[vs].copy()
            S.untangle(faces, vs)
            if not len(S.crossing(faces)[0]):
                rec.update(reason="its fill folded onto itself; smoothed out")
                warnings.append(f"hole {hi}: coarse fill only: {rec['reason']}")
                continue
            S.V[vs] = before
            S.index.add(S.V, S.F, faces)
        if len(hole["loops"]) == 1:                # the triangulation alone keeps every face
            S.index.kill(faces)
            flat = S.fill(hole["loops"][0], density, False, time_limit_s, hi)
            if flat is not None and not len(S.crossing(flat)[0]):
                rec.update(new_vertices=0, new_faces=len(flat),
                           reason="its fill crossed the surface; the minimum-weight "
                                  "triangulation alone")
                warnings.append(f"hole {hi}: {rec['reason']}")
                continue
            if flat is not None:
                S.index.kill(flat)
            lp = np.asarray(hole["loops"][0], np.int64)
            capped, how = S.cap(lp, hi, _is_border(S, lp))
            if capped is not None:
                rec.update(new_vertices=int((np.unique(S.F[capped]) >= len(V)).sum()),
                           new_faces=len(capped), reason=f"its fill crossed the surface; {how}")
                warnings.append(f"hole {hi}: {rec['reason']}")
                continue
            S.index.revive(S.V, faces)             # (back: its crossings seed the first round)
        bad.append(_site(hi, hole))
    done = []
    joined = {"parts": 0, "faces": 0, "groups": 0}
    cap = max_share * S.input_area()
    for r in range(1, rounds + 1):
        if not bad:
            break
        bad = _round(S, bad, done, holes, guard, ring, cap, density, time_limit_s, r)
    parts = None
    hits = _crossed_by_site(S, bad)
    for site, hit in zip(bad, hits):   # did its removal, or what its fill crosses, reach another part?
        reach = np.r_[site["removed"], hit[hit < m_original]]
        site["other"] = False
        if len(reach):
            if parts is None:
                parts = topo.face_components(S.F[:m_original])[1]
            first = np.concatenate([np.concatenate(holes[hi]["loops"]) for hi in site["holes"]])
            near = topo.gather_rows(*S.vf, first)          # (the input faces at its loops)
            own = parts[near[near < m_original]]
            site["other"] = bool(len(own)) and not np.isin(parts[reach], own).all()
    if bad and (join != "none" or sheet_thickness > 0):   # the last resorts
        _restore(S, bad, holes)
    if bad and sheet_thickness > 0:
        bad = _thicken(S, bad, records, warnings, guard,
                       thickness=sheet_thickness * float(np.linalg.norm(np.ptp(V, 0)) or 1.0))
    if join != "none" and bad:                     # the union of the parts
        bad = _join(S, bad, holes, records, warnings, joined, others_only=join == "parts",
                    max_faces=join_max_faces)
    for site in bad:                               # every round failed: put the input back
        other = site["other"]
        for f in site["fills"]:
            S.index.kill(f)
        back = site["removed"]
        S.index.revive(S.V, back[~S.alive[back]])
        for hi in sorted(site["holes"]):
            rec = records[hi]
            if hi in site.get("saved", ()):           # closed before its sheet was tried
                rec.clear()
                rec.update(site["saved"][hi])
                continue
            why = (f"its fill crosses the surface or itself, also after {rounds} rounds of "
                   f"removing what it crosses; left open")
            if site.get("join_error"):
                what = ("another part of the mesh, which could not be joined to it" if other
                        else "the surface, whose part a boolean union could not make one")
                why = (f"its fill crosses {what} ({site['join_error']}), also after {rounds} "
                       f"rounds of removing what it crosses; left open")
            elif other:
                why = (f"its fill crosses another part of the mesh (a component of its own that "
                       f"runs through this one), also after {rounds} rounds of removing what "
                       f"it crosses; left open")
                if join == "none":
                    why += " (join the parts first: repair.join_parts, or a boolean union)"
            rec.update(deformed=False, reason=why, open=True, new_vertices=0, new_faces=0)
            warnings.append(f"hole {hi}: {why}")
            skipped.append({"loop_index": rec["loop_index"], "edges": rec["edges"],
                            "reason": why})
    removed = np.flatnonzero(~S.alive[:m_original])
    area = float(topo.face_areas(S.V, S.F[removed]).sum()) if len(removed) else 0.0
    for site in done:
        first = min(site["holes"])
        fills = np.concatenate(site["fills"])
        nv = int((np.unique(S.F[fills]) >= len(V)).sum()) if len(fills) else 0
        for hi in sorted(site["holes"]):
            if records[hi].get("sheet"):
                continue
            why = (f"its fill crossed the surface; {len(site['removed'])} input faces around "
                   f"the crossing removed and the hole filled again (round {site['round']})")
            if hi != first:
                why += f", merged with hole {first}"
            records[hi].update(deformed=False, reason=why, resolved=True,
                               new_vertices=nv if hi == first else 0,
                               new_faces=len(fills) if hi == first else 0)
            warnings.append(f"hole {hi}: {why}")
    Vo, Fo, m_kept, filled = _compact(S, n_original, m_original)
    skipped.sort(key=lambda s: s["loop_index"])
    return Resolved(Vo, Fo, m_kept, skipped, int(len(removed)), area,
                    [{"holes": sorted(s["holes"]), "round": s["round"],
                      "removed_faces": int(len(s["removed"]))} for s in done],
                    np.unique(S.F[removed]), filled, joined)


def _thicken(S: _Surface, bad: list, records: list, warnings: list, guard, *,
             thickness: float) -> list:
    """Give the sheets that the sites ``bad`` fill or cross a thickness: the sites left.

    A part (an edge-connected component of the live faces, fills included) whose volume is
    below ``FLAT`` times its area^1.5 is a sheet: every fill of its border lies on the sheet
    itself (a decal, a sign, a blade modelled by one side), and a union of the solids would
    delete it. Where a site's fill lies on such a part or crosses it, the part's fills go and
    its input faces are made a plate (:func:`_plate`). A sheet with a loop left open on purpose
    (``guard``), or closed without its fills, is left as it is.

    Sites that share a sheet become one; a site whose fills then cross nothing is closed, the
    others stay (``sheets``: the holes on the sheets) for :func:`_join`, or failing that are
    put back as they were and left open. The records of other holes on those sheets are
    rewritten (``sheet``), and restored on failure. Work proportional to the mesh once (its
    components), then to the sheets."""
    live = np.flatnonzero(S.alive)
    _, lab = topo.face_components(S.F[live], S.nV)
    vol, area = part_volumes(S.V, S.F[live])
    comp = np.full(S.nF, -1, np.int64)
    comp[live] = lab
    sheet = np.zeros(int(lab.max()) + 1 if len(lab) else 0, bool)
    sheet[lab] = np.abs(vol) <= FLAT * area ** 1.5
    on = {}                                        # sheet part -> the sites on or across it
    for i, (site, hit) in enumerate(zip(bad, _crossed_by_site(S, bad))):
        fills = np.concatenate(site["fills"])
        for c in np.unique(comp[np.r_[fills, hit]]).tolist():
            if c >= 0 and sheet[c]:
                on.setdefault(c, []).append(i)
    plates, dropped = {}, {}
    in_bad = np.array(sorted(set().union(*(s["holes"] for s in bad))), np.int64)
    saved = {}
    order = np.argsort(lab, kind="stable")
    start = np.searchsorted(lab[order], np.arange(len(sheet) + 1))
    for c, sites in on.items():
        got = _plate(S, live[order[start[c]:start[c + 1]]], thickness, guard, in_bad)
        if got is None:
            continue
        ids, owners, gone_c, removed = got
        if removed is not None:
            dropped[c] = removed
        plates[c] = (ids, owners, sites, gone_c)
    if not plates:
        return bad
    L = np.array([(s[0], i) for _, _, s, _ in plates.values() for i in s])
    _, root = connected_components(sp.coo_matrix((np.ones(len(L)), (L[:, 0], L[:, 1])),
                                                 shape=(len(bad), len(bad))), directed=False)
    plate = (f"its part encloses no volume (a sheet, whose every fill lies on it); the sheet "
             f"given a thickness of {thickness:.3g} (a copy behind it, walls along its border)")
    drop = ("its part encloses no volume and folds onto itself (a plate's front and back "
            "glued, nothing between); the part removed ({} faces), as a union of the solids "
            "would")
    across = "its fill crossed a part that encloses no volume, {}"
    part_of = {}
    for c, (ids, owners, _, _) in plates.items():
        for hi in owners.tolist():
            part_of[hi] = c
            if hi not in in_bad:
                saved[hi] = dict(records[hi])
            why = drop.format(len(dropped[c])) if c in dropped else plate
            records[hi].update(deformed=False, reason=why, sheet=True, new_vertices=0,
                               new_faces=0)
        if len(ids) and len(owners):
            records[int(owners[0])].update(
                new_faces=len(ids), new_vertices=int((np.unique(S.F[ids]) >= S.n_vertices).sum()))
    merged = {}
    for i in np.unique(L).tolist():
        merged.setdefault(int(root[i]), []).append(i)
    sites, gone = [], set()
    for idx in merged.values():
        gone.update(idx)
        mine = [p for p in plates.values() if p[2][0] in idx]
        holes_s = set().union(*(bad[i]["holes"] for i in idx), *(p[1].tolist() for p in mine))
        fills = [f[S.alive[f]] for i in idx for f in bad[i]["fills"]] + [p[0] for p in mine]
        sites.append({"holes": holes_s, "fills": [f for f in fills if len(f)],
                      "loops": [lp for i in idx for lp in bad[i]["loops"]],
                      "removed": np.concatenate([p[3] for p in mine]),
                      "sheets": {h for p in mine for h in p[1].tolist()},
                      "saved": {h: saved[h] for h in holes_s if h in saved},
                      "other": any(bad[i].get("other") for i in idx)})
    left = [s for i, s in enumerate(bad) if i not in gone]
    for site, hit in zip(sites, _crossed_by_site(S, sites)):
        if len(hit):
            left.append(site)
            continue
        cs = {part_of[h] for h in site["holes"] if h in part_of}
        how = ("which was removed" if cs and cs <= set(dropped) else
               "which was given a thickness")
        for hi in sorted(site["holes"]):
            rec = records[hi]
            if hi not in part_of:
                rec.update(deformed=False, reason=across.format(how), resolved=True)
            rec["resolved"] = True
            warnings.append(f"hole {hi}: {rec['reason']}")
    return left


def _plate(S: _Surface, faces, thickness: float, guard, in_bad):
    """Make the sheet ``faces`` (one part) a plate in place: its fills go and its input faces
    (less those at a pinch of its border, :func:`_unpinched`) get a copy ``thickness`` behind
    them and walls along every loop (:func:`srcurvann.repair.join.thicken`; a hole in the sheet
    stays a hole through the plate). A plate that crosses its own sheet, where the sheet touches
    itself (a letter whose outline runs along itself), is made one by its own union
    (:func:`_replace_by_union`); where that fails the sheet folds onto itself (front and back
    glued, nothing between) and the part goes, as a union of the solids would delete it.

    Returns ``(plate faces, holes whose fills were on it, faces to put back should its site
    fail, the faces removed or None)``; None, with nothing changed, when the sheet has a loop
    in ``guard``, or no border once its fills are gone."""
    mine = S.owner[faces] >= 0
    T, fills = faces[~mine], faces[mine]
    T, pinched = _unpinched(S.F, T)
    if not len(T):
        return None
    Vs, Ts, vid = topo.submesh(S.V, S.F, T)
    B = topo.boundary_halfedges(Ts)
    if not len(B) or guard[vid[np.unique(B)]].any():
        return None
    P, W = thicken(Vs, Ts, thickness)
    owners = np.unique(S.owner[fills])
    n = len(Vs)
    S.index.kill(np.r_[fills, pinched])
    ids = S.add(P, np.where(W < n, vid[np.minimum(W, n - 1)], -1 - (W - n)),
                int(owners[0]) if len(owners) else PIECE, snap=False)
    back = np.r_[pinched, fills[~np.isin(S.owner[fills], in_bad)]]
    a, b = S.crossing(ids)
    if not len(a) or not (np.isin(b, ids) | np.isin(b, T)).any():
        return ids, owners, back, None
    first = S.nF
    try:
        got, _ = _replace_by_union(S, np.r_[T, ids], union_parts)
        return got[got >= first], owners, np.r_[back, T], None
    except JoinError:
        S.index.kill(np.r_[ids, T])
        return np.zeros(0, np.int64), owners, np.r_[back, T], np.r_[T, pinched]


def _unpinched(F, T):
    """The faces ``T`` (a sheet) less those at a vertex its border passes through twice (two
    fans meeting at a point, where a plate would have an edge of four faces), as many passes as
    it takes up to ``PINCH_PASSES``: ``(kept, taken)``, ids into ``F``."""
    taken = [np.zeros(0, np.int64)]
    for _ in range(PINCH_PASSES):
        if not len(T):
            break
        B = topo.boundary_halfedges(F[T])
        starts, c = np.unique(B[:, 0], return_counts=True)
        if not (c > 1).any():
            break
        at = np.isin(F[T], starts[c > 1]).any(1)
        taken.append(T[at])
        T = T[~at]
    return T, np.concatenate(taken)


def _crossed_by_site(S: _Surface, sites: list) -> list:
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


def _restore(S: _Surface, sites: list, holes: list):
    """Undo the sites' rounds: their refills go, their removed input faces and their holes'
    first fills come back (one change of the index for all)."""
    none = [np.zeros(0, np.int64)]
    S.index.kill(np.concatenate([f for s in sites for f in s["fills"]] + none))
    back = [s["removed"] for s in sites]
    for site in sites:
        site["removed"] = np.zeros(0, np.int64)
        site["fills"] = [np.asarray(holes[hi]["faces"], np.int64) for hi in sorted(site["holes"])]
        back += site["fills"]
    S.index.revive(S.V, np.unique(np.concatenate(back + none)))


def _join(S: _Surface, bad: list, holes: list, records: list, warnings: list, joined: dict, *,
          others_only: bool, max_faces: int) -> list:
    """Join the parts that the fills of the sites ``bad`` cross (:mod:`srcurvann.repair.join`):
    the sites left (``joined`` counts what was joined).

    A site whose fill crosses a face of another part (an edge-connected component of the live
    faces, fills included) or whose removal reached into one (``other``), or with
    ``others_only`` False any crossing site, is grouped with the
    parts it crosses and its own, and with every other site whose fill lies on one of them; a
    group of at most ``max_faces`` faces has its parts replaced by their union when it is valid and
    crosses nothing the parts did not cross already (its pieces of input faces are pieces of
    faces that crossed it). The union's faces that are an input face unchanged stay that face;
    the others are new, a fill's piece owned by its hole, an input face's a ``PIECE``. A group
    that cannot be joined is left as it was, its sites with ``join_error`` for the rounds of
    removal. Work proportional to the mesh once (its components), then to the groups."""
    m0 = S.m0
    live = np.flatnonzero(S.alive)
    _, lab = topo.face_components(S.F[live], S.nV)
    comp = np.full(S.nF, -1, np.int64)
    comp[live] = lab
    crossing = {}
    for i, bi in enumerate(_crossed_by_site(S, bad)):
        fills = np.concatenate(bad[i]["fills"])
        if len(bi) and (not others_only or bad[i]["other"] or (comp[bi] != comp[fills[0]]).any()):
            crossing[i] = np.unique(np.r_[comp[fills], comp[bi]])
    if not crossing:
        return bad
    n_parts = int(lab.max()) + 1
    links = [np.stack([np.full(len(p), p[0]), p], 1) for p in crossing.values()]  # part pairs
    grouped = np.zeros(n_parts, bool)
    seen = np.zeros(len(live), bool)
    for _ in range(JOIN_GROW):                     # and the parts those parts run through
        grouped[np.concatenate(links).reshape(-1)] = True
        more = grouped[lab] & ~seen
        if not more.any() or more.sum() > max_faces:
            break
        seen |= more
        a, b = S.crossing(live[more])
        other = comp[a] != comp[b]
        if not other.any():
            break
        links.append(np.stack([comp[a][other], comp[b][other]], 1))
    E = np.concatenate(links)
    grouped[E.reshape(-1)] = True
    _, root = connected_components(sp.coo_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])),
                                                 shape=(n_parts, n_parts)), directed=False)
    members = {}                                   # group root -> the sites on its parts
    for i, site in enumerate(bad):
        c = int(comp[site["fills"][0][0]])
        if i in crossing or grouped[c]:
            members.setdefault(int(root[c]), []).append(i)
    joined_sites = set()
    for r, sites in members.items():
        G = live[grouped[lab] & (root[lab] == r)]
        try:
            if len(G) > max_faces:
                raise JoinError(f"its parts have {len(G)} faces, more than "
                                f"repair.join_max_faces {max_faces}")
            faces, parts = _replace_by_union(S, G, union_parts)
        except JoinError as exc:
            for i in sites:
                bad[i]["join_error"] = str(exc)
                bad[i]["other"] |= len(crossing.get(i, ())) > 1
            continue
        joined_sites.update(sites)
        joined["parts"] += parts
        joined["groups"] += 1
        joined["faces"] += int((G < m0).sum()) - int((faces < m0).sum())
        for i in sites:
            for hi in sorted(bad[i]["holes"]):
                mine = faces[S.owner[faces] == hi]
                nv = int((np.unique(S.F[mine]) >= S.n_vertices).sum()) if len(mine) else 0
                why = (f"its fill crosses another part of the mesh (a component of its own that "
                       f"runs through this one); the {parts} parts joined by a boolean union")
                if hi in bad[i].get("sheets", ()):
                    why = (f"its part encloses no volume (a sheet); the sheet given a "
                           f"thickness and joined to the parts it crosses by a boolean union "
                           f"({parts} parts)")
                elif len(crossing.get(i, ())) < 2:
                    why = (f"its fill crosses the surface, also after the rounds of removing "
                           f"what it crosses; its part made one by a boolean union ({parts} "
                           f"parts)")
                records[hi].update(deformed=False, reason=why, joined=True, new_vertices=nv,
                                   new_faces=len(mine))
                warnings.append(f"hole {hi}: {why}")
    return [s for i, s in enumerate(bad) if i not in joined_sites]


def _replace_by_union(S: _Surface, G, union):
    """Replace the live faces ``G`` (closed parts) by ``union(V, F)``
    (:func:`srcurvann.repair.join.union_parts`) in place: ``(the group's faces now, parts)``;
    raises :class:`~srcurvann.repair.join.JoinError`, leaving ``S`` as it was, when the union
    is refused or crosses what ``G`` did not."""
    m0 = S.m0
    Vs, Fs, vid = topo.submesh(S.V, S.F, G)
    parts = topo.face_components(Fs, len(Vs))[0]
    U = union(Vs, Fs)
    src = _sheet_vertices(Vs, Fs, U)
    _, inv, count = np.unique(U.V, axis=0, return_inverse=True, return_counts=True)
    if ((src < 0) & (count[inv.reshape(-1)] > 1)).any():
        raise JoinError("the parts touch along an edge or at a point, which the union keeps as "
                        "two sheets that touch")
    old = src >= 0
    glob = np.where(old, vid[np.maximum(src, 0)], -1 - (np.cumsum(~old) - 1))
    Fg = glob[U.F]
    birth = G[U.birth]
    same = (birth < m0) & ~U.flipped[U.birth] & _same_cycle(Fg, S.F[birth])
    a0, b0 = S.crossing(G)                         # what the parts crossed outside the group
    outside = ~np.isin(b0, G)
    before = topo.pair_keys(np.stack([a0[outside], b0[outside]], 1), S.nF)
    S.index.kill(G)
    keep = birth[same]
    S.index.revive(S.V, keep)
    owner = np.where(birth[~same] < m0, PIECE, S.owner[birth[~same]])
    ids = S.add(U.V[~old], Fg[~same], owner, snap=False) if (~same).any() \
        else np.zeros(0, np.int64)
    a, b = S.crossing(ids, by_position=True, touch=TOUCH)
    grp = np.r_[keep, ids]
    inside = np.isin(b, grp)
    born = birth[~same][a - ids[0]] if len(a) else a        # (ids are consecutive)
    bad = inside | ~np.isin(topo.pair_keys(np.stack([born, b], 1), S.nF), before)
    kept_out = np.isin(a0[outside], keep)
    now = len(np.unique(a0[outside][kept_out])) + len(np.unique(a[~inside]))
    if bad.any() or now > len(np.unique(a0[outside])):
        S.index.kill(grp)
        S.index.revive(S.V, G)
        if bad.any():
            raise JoinError(f"the union crosses {int(bad.sum())} faces of the mesh the parts "
                            f"did not")
        raise JoinError("the union would cut the faces that cross other parts into more such "
                        "faces")
    return np.r_[keep, ids], int(parts)


def _sheet_vertices(Vs, Fs, U):
    """Per vertex of the union ``U`` of ``(Vs, Fs)``, the vertex of ``Vs`` it is, or -1 (a new
    vertex): the vertex at its position of the faces its corners are pieces of, so that each
    sheet of a split pinch or edge keeps its own copy; a vertex claimed twice is new the second
    time (a sheet the union made manifold by a copy)."""
    corner = U.F.reshape(-1)
    P = U.V[corner]                                        # (3t,3) corner positions
    B = Fs[np.repeat(U.birth, 3)]                          # (3t,3) the birth face's vertices
    eq = (Vs[B] == P[:, None, :]).all(2)                   # (3t,3)
    cand = np.where(eq.any(1), B[np.arange(len(B)), eq.argmax(1)], np.iinfo(np.int64).max)
    src = np.full(len(U.V), np.iinfo(np.int64).max, np.int64)
    np.minimum.at(src, corner, cand)
    src[src == np.iinfo(np.int64).max] = -1
    ids, first = np.unique(src, return_index=True)
    dup = np.ones(len(src), bool)
    dup[first] = False
    src[dup & (src >= 0)] = -1
    return src


def _same_cycle(A, B):
    """Per row, whether the triangles ``A`` and ``B`` (k,3) are the same oriented triangle."""
    return ((A == B).all(1) | (A == np.roll(B, 1, 1)).all(1) | (A == np.roll(B, 2, 1)).all(1))


def _pull_in(S: _Surface, bad: list, done: list, holes: list):
    """Sites whose fills a crossing fill of ``bad`` goes through join ``bad`` (so the two are
    removed and merged together); returns each bad site's crossing pairs."""
    pairs = {}
    queue = list(range(len(bad)))
    while queue:
        i = queue.pop()
        fills = np.concatenate(bad[i]["fills"]) if bad[i]["fills"] else np.zeros(0, np.int64)
        a, b = S.crossing(fills[S.alive[fills]])
        pairs[i] = (a, b)
        mine = set().union(*(s["holes"] for s in bad))
        for o in np.unique(S.owner[b[b >= S.m0]]).tolist():
            if o < 0 or o in mine:
                continue
            hit = [s for s in done if o in s["holes"]]
            if hit:
                done.remove(hit[0])
                bad.append(hit[0])
            else:
                bad.append(_site(o, holes[o]))
            mine |= bad[-1]["holes"]
            queue.append(len(bad) - 1)
    return pairs


def _round(S: _Surface, bad: list, done: list, holes: list, guard, ring: int, cap: float,
           density: float, time_limit_s: float, r: int) -> list:
    """One round of removal and refill over the sites ``bad``: returns the sites that still
    cross (resolved ones go to ``done``). The first round removes the input faces a fill
    crosses (or, where it crosses only fills, those around its loops); each later one adds
    ``ring`` rings around everything removed so far, up to ``cap`` of the input's area per site."""
    m0 = S.m0
    pairs = _pull_in(S, bad, done, holes)
    tag_faces, tag_holes, holes_of, failed = [], [], {}, []
    for i, site in enumerate(bad):
        b = pairs[i][1]
        fills = np.concatenate(site["fills"]) if site["fills"] else np.zeros(0, np.int64)
        loops = np.concatenate(site["loops"]) if site["loops"] else np.zeros(0, np.int64)
        seeds = b[b < m0]                          # the input faces it crosses
        if not len(seeds):                         # it crosses itself or another fill
            seeds = S.faces_at(loops)
        grown = np.r_[site["removed"], seeds]
        for _ in range(ring if r > 1 else 0):
            grown = np.r_[grown, S.faces_at(np.unique(S.F[grown]))]
        grown = np.unique(grown[grown < m0])
        grown = grown[~guard[S.F[grown]].any(1)]
        if r > 1 and topo.face_areas(S.V, S.F[grown]).sum() > cap:   # too much of the input
            failed.append(site)
            continue
        key = min(site["holes"])
        holes_of[key] = site["holes"]
        tag_faces += [fills, grown]
        tag_holes.append(np.full(len(fills) + len(grown), key))
    if not tag_faces:
        return failed
    D = np.concatenate(tag_faces)
    tags = np.concatenate(tag_holes)
    S.index.kill(D)
    loops, pinch = _loops_of(S, D)
    for _ in range(PINCH_PASSES):                 # a pinched border takes the vertex's faces
        if not len(pinch):
            break
        more = S.faces_at(pinch)
        more = more[more < m0]
        more = more[~guard[S.F[more]].any(1)]
        if not len(more):
            break
        S.index.kill(more)
        D, tags = np.r_[D, more], np.r_[tags, np.full(len(more), -1)]
        loops, pinch = _loops_of(S, D)
    label = _components(S.F, D)
    parent = np.arange(int(label.max()) + 1 if len(label) else 0)

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    first_of = {}
    for lab, t in zip(label.tolist(), tags.tolist()):   # one site per hole, whatever it reaches
        if t < 0:
            continue
        if t in first_of:
            parent[find(lab)] = find(first_of[t])
        else:
            first_of[t] = lab
    root = np.array([find(x) for x in range(len(parent))], np.int64)[label]
    sites = {}
    for lab in np.unique(root).tolist():
        mine = root == lab
        keys = np.unique(tags[mine & (tags >= 0)]).tolist()
        removed = D[mine]
        sites[lab] = {"holes": set().union(*(holes_of[k] for k in keys)),
                      "removed": np.unique(removed[removed < m0]), "fills": [], "loops": []}
    verts, first = np.unique(S.F[D].reshape(-1), return_index=True)   # vertex -> its site
    for lp in loops:
        j = np.searchsorted(verts, lp[0])
        if j < len(verts) and verts[j] == lp[0]:
            sites[int(root[first[j] // 3])]["loops"].append(lp)
    still = []
    for s in sites.values():
        if not s["holes"]:                         # (a pinch's faces alone: joins its site)
            continue
        ok = bool(s["loops"]) and not len(pinch)
        for lp in s["loops"]:
            faces, fine = S.fill_checked(lp, density, time_limit_s, min(s["holes"]))
            ok &= fine
            s["fills"].append(faces)
        if ok:
            s["round"] = r
            done.append(s)
        else:
            still.append(s)
    return still + failed


def _compact(S: _Surface, n0: int, m0: int):
    """The live faces (input faces first, in order) and the vertices they use, the input's
    ``n0`` vertices always kept at their ids: ``(V, F, input faces kept, filled)``, filled the
    mask of the fills' faces."""
    alive = S.alive
    F = np.concatenate([S.F[:m0][alive[:m0]], S.F[m0:][alive[m0:]]])
    filled = np.concatenate([np.zeros(int(alive[:m0].sum()), bool),
                             S.owner[m0:][alive[m0:]] != PIECE])
    keep = np.zeros(len(S.V), bool)
    keep[:n0] = True
    keep[F.reshape(-1)] = True
    new_id = np.cumsum(keep) - 1
    return S.V[keep], new_id[F], int(alive[:m0].sum()), filled

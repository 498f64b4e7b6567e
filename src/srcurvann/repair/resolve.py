"""Fills that cross the surface or themselves, resolved as MeshFix does (Attene 2010, "A
lightweight approach to repairing digitized polygon meshes") instead of left open.

A hole whose fill crosses (:func:`srcurvann.repair.validate.crossing_pairs`) is tried in turn:

1. Liepa's positions, when the fill was deformed; a fill that crosses only itself (a faired fill
   folded over) is smoothed (:meth:`Surface.untangle`);
2. the minimum-weight triangulation of its loop alone (no new vertex), which keeps every input
   face; then a cap over the loop's projection, and for an open border (a loop bounding a
   quarter or more of the surface's area) walls down to a floor past the surface;
3. up to ``rounds`` rounds of removal: the fill goes, and with it the input faces it crosses
   (the faces around its loop when it crosses only fills); the hole, merged with what was
   removed, is filled again (:meth:`Surface.fill_checked`) and checked again. Each later round
   adds ``ring`` rings of faces around everything removed so far, so a fill that keeps crossing
   eats further into what it crosses, until it fits or the removal reaches ``max_share`` of
   the input's area;
4. where every round failed and the fill crosses another part (a CAD soup's eyeball in its
   socket: no surface spanning the loop misses it), the removals are undone and the parts,
   closed by their first fills, are replaced by their boolean union (:func:`~srcurvann.repair.parts.join_sites`,
   :mod:`srcurvann.repair.join`). Removal comes first: where it works it keeps the parts as
   they are. A part that encloses no volume (a sheet: a decal, a blade modelled by one side),
   which every fill lies on and which a union deletes, is first given a thickness
   (:func:`~srcurvann.repair.parts.thicken_sheets`, ``sheet_thickness``).

Removed input faces on another sheet (the fill went through a nearby part of the surface) open a
hole of their own there, filled in the same round. Holes whose removals touch are merged into one
*site*, and a site succeeds or fails as a whole: when its last round still crosses, its removed
input faces are put back, so a failure loses nothing. Its holes are then tried one at a time
(:func:`_alone`: a hole's first fill, its triangulation, a cap), since a hole merged only
because its fill met another hole's may fit once that fill is gone; the rest stay open with
the reason.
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
from srcurvann.repair.parts import join_sites, thicken_sheets
from srcurvann.repair.surface import PIECE, PINCH_PASSES, Surface, crossed_by_site
from srcurvann.roi.fill import FILL_QUANTUM
from srcurvann.roi.holes import vector_area

BORDER_SHARE = 0.25       # a loop whose vector area is this share of the surface's area is a
#                           border (an open shell's, a terrain's): it may be capped by walls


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


def _is_border(S: Surface, loop) -> bool:
    """Whether ``loop`` bounds most of the surface's projected area: its vector area (the
    surface's, by Stokes) is at least ``BORDER_SHARE`` of the input's area. A hole in a closed
    object bounds a small share of it; an open shell's or a terrain's border most of it."""
    a = float(np.linalg.norm(vector_area(S.V[loop])))
    total = S.input_area()
    return bool(total > 0 and a >= BORDER_SHARE * total)


def _loops_of(S: Surface, D):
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
        a boolean union (:func:`~srcurvann.repair.parts.join_sites`); ``"all"``: any such fill, its own part made one by the
        union; ``"none"``: never. Only for parts of at most ``join_max_faces`` faces in all
    sheet_thickness : when every round failed on a part that encloses no volume (a sheet whose
        fills lie on it), the sheet is given this thickness, a share of the bounding box's
        diagonal (:func:`~srcurvann.repair.parts.thicken_sheets`), and joined where it crosses another part; 0: never

    Returns
    -------
    Resolved
    """
    V = np.asarray(V, np.float64)
    skipped = list(skipped or [])
    if not holes:
        return Resolved(V, np.asarray(F, np.int64), m_original, skipped,
                        filled=np.arange(len(F)) >= m_original)
    S = Surface(V, F, m_original, holes,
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
    hits = crossed_by_site(S, bad)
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
        bad = thicken_sheets(S, bad, records, warnings, guard,
                       thickness=sheet_thickness * float(np.linalg.norm(np.ptp(V, 0)) or 1.0))
        bad = _settled(S, bad, records, warnings,
                       "a sheet it crossed was given a thickness or removed")
    if join != "none" and bad:                     # the union of the parts
        bad = join_sites(S, bad, holes, records, warnings, joined, others_only=join == "parts",
                    max_faces=join_max_faces)
        bad = _settled(S, bad, records, warnings, "a part it crossed was joined to another")
    for site in bad:                               # every round failed: put the input back
        for f in site["fills"]:
            S.index.kill(f)
        back = site["removed"]
        S.index.revive(S.V, back[~S.alive[back]])
    alone = _alone(S, bad, holes, records, warnings, density, time_limit_s)
    for site in bad:
        other = site["other"]
        for hi in sorted(site["holes"]):
            rec = records[hi]
            if hi in site.get("saved", ()):           # closed before its sheet was tried
                rec.clear()
                rec.update(site["saved"][hi])
                continue
            if hi in alone:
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


def _alone(S: Surface, bad: list, holes: list, records: list, warnings: list,
           density: float, time_limit_s: float) -> set:
    """The holes of the failed sites ``bad`` (their input put back) closed one at a time: each
    hole's first fill, else its triangulation alone, else a cap over its loop's projection,
    kept where it crosses nothing live. A site fails as a whole when one of its fills keeps
    crossing, but a hole merged into it only because its fill touched that fill (or what that
    fill's removal reached) may fit once the other is gone. Returns the holes closed."""
    closed = set()
    for site in bad:
        for hi in sorted(site["holes"]):
            if hi in site.get("saved", ()) or len(holes[hi]["loops"]) != 1:
                continue
            rec, lp = records[hi], np.asarray(holes[hi]["loops"][0], np.int64)
            if not _open_loop(S, lp):
                continue
            faces = np.asarray(holes[hi]["faces"], np.int64)
            S.index.revive(S.V, faces)
            how, new = "its first fill", None
            if len(S.crossing(faces)[0]):
                S.index.kill(faces)
                how, new = "the minimum-weight triangulation alone", \
                    S.fill(lp, density, False, time_limit_s, hi)
                if new is not None and len(S.crossing(new)[0]):
                    S.index.kill(new)
                    new = None
                if new is None:
                    new, how = S.cap(lp, hi, False)
                if new is None:
                    continue
                faces = new
            why = (f"its fill crossed the surface and its site's rounds failed; closed alone "
                   f"by {how} once the site's other fills were gone")
            nv = len(holes[hi]["vertices"]) if new is None else \
                int((np.unique(S.F[faces]) >= S.n_vertices).sum())
            rec.update(deformed=False, reason=why, resolved=True, new_faces=int(len(faces)),
                       new_vertices=int(nv))
            warnings.append(f"hole {hi}: {why}")
            closed.add(hi)
    return closed


def _open_loop(S: Surface, loop) -> bool:
    """Whether ``loop`` is a border of the live faces (each of its edges on one live face)."""
    n = len(S.V)
    edges = topo.pair_keys(np.sort(topo.halfedges(S.F[S.faces_at(loop)]), 1), n)
    ring = topo.pair_keys(np.sort(np.stack([loop, np.roll(loop, -1)], 1), 1), n)
    u, count = np.unique(edges, return_counts=True)
    at = np.searchsorted(u, ring).clip(0, max(len(u) - 1, 0))
    return bool(len(u)) and bool(((u[at] == ring) & (count[at] == 1)).all())


def _settled(S: Surface, bad: list, records: list, warnings: list, what: str) -> list:
    """The sites of ``bad`` that still cross. A site whose fills are all live and cross nothing
    any more (``what`` happened, for another site, to what they crossed) is closed by them as
    they are, with the reason."""
    left = []
    for site, hit in zip(bad, crossed_by_site(S, bad)):
        fills = np.concatenate(site["fills"] + [np.zeros(0, np.int64)])
        if len(hit) or not len(fills) or not S.alive[fills].all() or site.get("sheets"):
            left.append(site)
            continue
        for hi in sorted(site["holes"]):
            why = f"its fill crossed the surface; {what}, and it crosses nothing now"
            records[hi].update(deformed=False, reason=why, resolved=True)
            warnings.append(f"hole {hi}: {why}")
    return left


def _restore(S: Surface, sites: list, holes: list):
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


def _pull_in(S: Surface, bad: list, done: list, holes: list):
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


def _round(S: Surface, bad: list, done: list, holes: list, guard, ring: int, cap: float,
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


def _compact(S: Surface, n0: int, m0: int):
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

"""The last resorts of :func:`srcurvann.repair.resolve.resolve_crossings` where every round of
removal failed, on its :class:`~srcurvann.repair.surface.Surface`: sheets given a thickness
(:func:`thicken_sheets`) and parts joined by a boolean union (:func:`join_sites`), the geometry of
both in :mod:`srcurvann.repair.join`.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from srcurvann.mesh import topology as topo
from srcurvann.repair.join import (FLAT, TOUCH, JoinError, part_touches, part_volumes, thicken,
                                   union_parts)
from srcurvann.repair.surface import PIECE, PINCH_PASSES, Surface, crossed_by_site

JOIN_GROW = 16            # rounds of adding to a join the parts its parts run through


def thicken_sheets(S: Surface, bad: list, records: list, warnings: list, guard, *,
             thickness: float) -> list:
    """Give the sheets that the sites ``bad`` fill or cross a thickness: the sites left.

    A part (an edge-connected component of the live faces, fills included) whose volume is
    below ``FLAT`` times its area^1.5 is a sheet: every fill of its border lies on the sheet
    itself (a decal, a sign, a blade modelled by one side), and a union of the solids would
    delete it. Where a site's fill lies on such a part or crosses it, the part's fills go and
    its input faces are made a plate (:func:`_plate`). A sheet with a loop left open on purpose
    (``guard``), or closed without its fills, is left as it is.

    Sites that share a sheet become one; a site whose fills then cross nothing is closed, the
    others stay (``sheets``: the holes on the sheets) for :func:`join_sites`, or failing that are
    put back as they were and left open. The records of other holes on those sheets are
    rewritten (``sheet``), and restored on failure. Work proportional to the mesh once (its
    components), then to the sheets."""
    live = np.flatnonzero(S.alive)
    _, lab = topo.face_components(S.F[live], S.nV)
    vol, area = part_volumes(S.V, S.F[live], lab)
    comp = np.full(S.nF, -1, np.int64)
    comp[live] = lab
    sheet = np.zeros(int(lab.max()) + 1 if len(lab) else 0, bool)
    sheet[lab] = np.abs(vol) <= FLAT * area ** 1.5
    on = {}                                        # sheet part -> the sites on or across it
    for i, (site, hit) in enumerate(zip(bad, crossed_by_site(S, bad))):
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
    for site, hit in zip(sites, crossed_by_site(S, sites)):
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


def _plate(S: Surface, faces, thickness: float, guard, in_bad):
    """Make the sheet ``faces`` (one part) a plate in place: its fills go and its input faces
    (less those at a pinch of its border, :func:`srcurvann.mesh.topology.unpinched`) get a copy ``thickness`` behind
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
    T, pinched = topo.unpinched(S.F, T, PINCH_PASSES)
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


def join_sites(S: Surface, bad: list, holes: list, records: list, warnings: list, joined: dict, *,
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
    for i, bi in enumerate(crossed_by_site(S, bad)):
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
        G = _solids(S, live[grouped[lab] & (root[lab] == r)],
                    {int(comp[bad[i]["fills"][0][0]]) for i in sites}, comp)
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


def _solids(S: Surface, G, own: set, comp):
    """The faces ``G`` of a join group less its closed parts that enclose no volume (below
    ``FLAT`` times their area^1.5: a plate's two sides on one another, a closed decal) but for
    the parts ``own`` (the sites' own, ``comp`` labels the faces): a union of the solids would
    delete such a part, so it stays as it is, beside the union, and crosses only what it
    crossed before (:func:`_replace_by_union` checks)."""
    vol, area = part_volumes(S.V, S.F[G], comp[G])
    flat = (np.abs(vol) <= FLAT * area ** 1.5) & ~np.isin(comp[G], list(own))
    return G[~flat]


def _replace_by_union(S: Surface, G, union):
    """Replace the live faces ``G`` (closed parts) by ``union(V, F)``
    (:func:`srcurvann.repair.join.union_parts`) in place: ``(the group's faces now, parts)``;
    raises :class:`~srcurvann.repair.join.JoinError`, leaving ``S`` as it was, when the union
    is refused or crosses what ``G`` did not."""
    m0 = S.m0
    Vs, Fs, vid = topo.submesh(S.V, S.F, G)
    parts = topo.face_components(Fs, len(Vs))[0]
    U = union(Vs, Fs)
    src = _sheet_vertices(Vs, Fs, U)
    U.V = part_touches(U.V, U.F, src < 0)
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
    key_n = S.nF                                   # (face ids below it: the keys' base)
    before = topo.pair_keys(np.stack([a0[outside], b0[outside]], 1), key_n)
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
    bad = inside | ~np.isin(topo.pair_keys(np.stack([born, b], 1), key_n), before)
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

"""A self-check of an image source that needs no ground truth: the *probe*.

Next to each hole the surface is known. A probe cuts a hole of the same size out of it, fills it
with Liepa exactly as the repair fills the real one, repairs it with the image source (the same
passes and settings, coarse to fine included) and measures the result against the surface it
removed. The probe's error over Liepa's is the source's track record *on this surface, at this
hole size*, which is what decides whether its correction of the real hole can be trusted: on a
smooth scan Liepa already fills well, a prior that sharpens what it sees makes every hole worse,
and its probes say so (``docs/results.md``).

**Where.** The hole's radius ``r`` is that of a disk of its fill's area, around the centroid of
its new vertices. Probe seeds are original vertices at ``distance`` times ``r`` from that
centroid (within ``r / 2``), reached by growing rings of faces from the hole over the fill; the
first is the one of lowest vertex id, the next ones farthest from those chosen (so the choice is
deterministic and spreads round the hole). At 2.5 r the probe's own region of interest (about
1.4 r around it, at ``repair.context`` 1) ends about where the real hole begins.

**What.** A probe removes as many original vertices as the real hole's fill has new ones, grown
ring by ring from its seed (:func:`srcurvann.mesh.grow.grow_holes`, as the benchmark's holes
are), on the faces within the probe's reach: its own rings, the ROI's ``max_rings`` and the
curvature's two, so that everything the repair reads of the probe lies inside the cut. A probe
that would touch the real hole's fill or its loop, split the cut, or leave a hole that is not one
simple loop is dropped and the next seed tried.

**Error.** Points on the removed faces (their vertices and centroids), distance to the probe's
new faces: the benchmark's hole error (``evaluate.metrics.hole_distance``) restricted to one
hole. The ratio is that error after the source's repair over the error of Liepa's fill.

Everything is local to the hole: the cut is gathered from the fill's vertex-to-face index, so a
probe costs the same in a 10 k- and a 10 M-face mesh (its fills and repairs are about one more
repair of the hole per candidate source).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srcurvann.mesh import topology as topo
from srcurvann.mesh.grow import grow_holes
from srcurvann.repair.hole import repair_hole
from srcurvann.repair.settings import POOLS, RepairSettings
from srcurvann.roi.context import hole_context, why_keep_coarse
from srcurvann.roi.fill import liepa_fill


@dataclass
class Probe:
    fine: object               # HoleContext of the probe's fine fill (srcurvann.roi.context)
    coarse: object | None      # HoleContext of its coarse fill (coarse to fine), else None
    truth: np.ndarray          # (k,3) points on the removed surface
    liepa_error: float         # their mean distance to Liepa's fill of the probe
    gt: tuple = ()             # (Vs, Fs, kept, removed): the cut before the probe, the cut's
                               # vertex of each vertex left, the faces removed (Oracle's input)


def _radius(V, F, faces) -> float:
    """The radius of a disk of the faces' area."""
    return float(np.sqrt(topo.face_areas(V, F[faces]).sum() / np.pi))


def probe_seeds(fill, vf, hole: dict, *, distance: float, count: int, match: float = 1.0,
                max_rings: int = 64):
    """Up to ``count`` original vertices at about ``distance`` hole radii from the hole (module
    notes), or an empty array. ``match`` < 1 keeps that share of the candidates whose
    surroundings' curvature (|mean curvature|, averaged over the one ring) is closest, on a log
    scale, to that of the hole's surroundings (the original vertices next to its loop), so that
    a hole on a tip is probed on tips and one on a flat on flats. Work proportional to the rings
    grown."""
    from srcurvann.images.curvature import mean_curvature

    F, V = fill.F, fill.V
    faces = np.asarray(hole["faces"], np.int64)
    if len(hole["vertices"]) == 0 or len(faces) == 0:
        return np.zeros(0, np.int64)
    r = _radius(V, F, faces)
    c = V[np.asarray(hole["vertices"], np.int64)].mean(0)
    cur = np.unique(faces)
    for _ in range(max_rings):
        cur = np.unique(topo.gather_rows(*vf, np.unique(F[cur])))
        verts = np.unique(F[cur])
        d = np.linalg.norm(V[verts] - c, axis=1)
        if d.max() >= (distance + 0.5) * r:
            break
    ok = (np.abs(d - distance * r) <= 0.5 * r) & (verts < fill.n_original)
    cand = verts[ok]
    if len(cand) == 0:
        return np.zeros(0, np.int64)
    first = int(cand.min())
    if match < 1.0:
        Vs, Fs, vid = topo.submesh(V, F, cur)          # vid == verts
        A = topo.vertex_adjacency(Fs, len(Vs))
        H = np.abs(mean_curvature(Vs, Fs))
        Hs = (A @ H + H) / (np.asarray(A.sum(1)).ravel() + 1.0)
        loop = np.isin(vid, np.concatenate([np.asarray(lp, np.int64) for lp in hole["loops"]]))
        near = ((A @ loop.astype(np.float64)) > 0) & ~loop & (vid < fill.n_original)
        if near.any():
            eps = 1e-3 * float(np.median(Hs)) + 1e-12
            score = np.abs(np.log(Hs[ok] + eps) - np.log(float(np.median(Hs[near])) + eps))
            keep = max(int(np.ceil(match * len(cand))), min(len(cand), 4 * count))
            order = np.lexsort((cand, score))[:keep]
            cand = cand[order]
            first = int(cand[0])
    chosen = [first]
    dmin = np.linalg.norm(V[cand] - V[first], axis=1)
    while len(chosen) < min(count, len(cand)):
        k = int(np.argmax(dmin))
        if dmin[k] <= 0:
            break
        chosen.append(int(cand[k]))
        dmin = np.minimum(dmin, np.linalg.norm(V[cand] - V[cand[k]], axis=1))
    return np.asarray(chosen, np.int64)


def _cut(fill, vf, seed: int, size: int, reach: int):
    """The faces within reach of a probe grown from ``seed`` to ``size`` vertices: grow rings
    until they hold ``size`` vertices, then ``reach`` rings more."""
    cur = topo.vertex_ring_faces(fill.F, vf, [seed])
    for _ in range(256):
        if len(np.unique(fill.F[cur])) >= 2 * size:
            break
        nxt = np.unique(topo.gather_rows(*vf, np.unique(fill.F[cur])))
        if len(nxt) == len(cur):
            break
        cur = nxt
    return topo.grow_faces(fill.F, vf, cur, reach)[-1]


def make_probe(fill, vf, hole: dict, seed: int, *, coarse_density, rings: int,
               fill_kw: dict):
    """One probe of ``hole`` grown from the original vertex ``seed`` (module notes): its fills'
    contexts and truth, or ``(None, reason)``."""
    size = max(int(len(hole["vertices"])), 1)
    faces = _cut(fill, vf, seed, size, rings + 3)
    Vs, Fs, vid = topo.submesh(fill.V, fill.F, faces)
    A = topo.vertex_adjacency(Fs, len(Vs))
    s_loc = int(np.searchsorted(vid, seed))
    gone = grow_holes(Vs, A, np.array([s_loc]), size) >= 0
    loop_v = np.concatenate([np.zeros(0, np.int64),
                             *[np.asarray(lp, np.int64) for lp in hole["loops"]]])
    border = np.zeros(len(Vs), dtype=bool)
    bl = topo.boundary_halfedges(Fs)
    border[np.unique(bl)] = True
    if (vid[gone] >= fill.n_original).any() or np.isin(vid[gone], loop_v).any():
        return None, "probe reaches a hole's fill or this hole's loop"
    ring = (A @ gone.astype(np.float64)) > 0
    if (border & (gone | ring)).any():
        return None, "probe reaches the edge of its cut"
    drop = gone[Fs].any(1)
    V2, F2, kept = topo.remove_unreferenced(Vs, Fs[~drop])
    if topo.face_components(F2)[0] != 1:
        return None, "probe splits its cut"
    try:
        loops = topo.boundary_loops(F2)
    except topo.LoopError as exc:
        return None, f"probe loop: {exc}"
    on_border = np.zeros(len(V2), dtype=bool)
    on_border[np.flatnonzero(border[kept])] = True
    inner = [i for i, lp in enumerate(loops) if not on_border[lp].any()]
    if len(inner) != 1:
        return None, f"probe leaves {len(inner)} inner loops"
    truth = np.vstack([Vs[gone], Vs[Fs[drop]].mean(1)])
    ctxs = []
    for density in ([None] if coarse_density is None else [coarse_density, None]):
        kw = {} if density is None else {"density": density}
        pf = liepa_fill(V2, F2, holes=inner, loops=loops, **fill_kw, **kw)
        if not pf.holes or why_keep_coarse(pf.holes[0], len(pf.V), 1.0) is not None:
            if density is not None:           # no coarse pass, as for a real hole
                ctxs.append(None)
                continue
            return None, "probe not filled"
        pvf = topo.vertex_faces(pf.F, len(pf.V))
        ctxs.append(hole_context(pf, pf.V, pf.holes[0], pvf, rings))
    fine = ctxs[-1]
    coarse = ctxs[0] if coarse_density is not None else None
    err = probe_error(fine, fine.V[fine.free], truth)
    if not err > 0:
        return None, "Liepa fills the probe exactly"
    return Probe(fine, coarse, truth, err, (Vs, Fs, kept, np.flatnonzero(drop))), None


def probe_error(ctx, free_positions, truth) -> float:
    """Mean distance of ``truth`` to the probe's new faces with its new vertices at
    ``free_positions``."""
    import trimesh

    V = ctx.V.copy()
    V[ctx.free] = free_positions
    m = trimesh.Trimesh(V, ctx.F[ctx.hole_faces], process=False)
    _, d, _ = trimesh.proximity.closest_point(m, truth)
    return float(np.mean(d))


def probe_hole(fill, vf, hole: dict, sources: dict, s: RepairSettings, *, tries: int = 4) -> dict:
    """Probe ratios of every source in ``sources`` (name -> image source) for one hole: up to
    ``s.probe`` probes at ``s.probe_distance`` hole radii, repaired with the settings ``s``
    (coarse to fine too); ``tries`` more seeds are tried when a probe cannot be made.

    Returns
    -------
    dict with ``ratios`` (name -> list of error / Liepa's error, one per probe; empty lists
    when no probe could be made), ``probes`` (per probe: Liepa's error ``liepa``, the number of
    truth points ``points`` and the hole radius ``radius``, for other ways of pooling them) and
    ``reason`` when there is none.
    """
    ratios = {k: [] for k in sources}
    info = []
    radius = _radius(fill.V, fill.F, np.asarray(hole["faces"], np.int64))
    why = ["no original vertex at the probe distance"]
    made = 0
    for p in probes_of(fill, vf, hole, s, count=s.probe, tries=tries, why=why):
        made += 1
        info.append({"liepa": p.liepa_error, "points": len(p.truth), "radius": radius})
        for name, src in sources.items():
            pos = repair_hole(p.fine, p.coarse, src, {"deformed": False}, s)
            err = p.liepa_error if pos is None else probe_error(p.fine, pos, p.truth)
            ratios[name].append(err / p.liepa_error)
    out = {"ratios": ratios, "probes": info}
    return out if made else {**out, "reason": why[0]}


def probes_of(fill, vf, hole: dict, s: RepairSettings, *, count: int, tries: int = 4,
              why: list | None = None):
    """Up to ``count`` probes of ``hole`` (:func:`make_probe` at the seeds of
    :func:`probe_seeds`, ``tries`` more seeds for the ones that cannot be made), one at a time;
    ``why[0]`` is set to the last seed's reason for no probe."""
    seeds = probe_seeds(fill, vf, hole, distance=s.probe_distance, count=count + tries,
                        match=s.probe_match)
    made = 0
    for seed in seeds:
        if made == count:
            return
        p, reason = make_probe(fill, vf, hole, int(seed), coarse_density=s.coarse_density,
                               rings=s.rings, fill_kw={"time_limit_s": s.fill_time_limit_s})
        if p is None:
            if why is not None:
                why[0] = reason
            continue
        made += 1
        yield p


def probed_holes(holes: list, k: int) -> list:
    """Indices of up to ``k`` of ``holes`` spread over their sizes, largest fill first."""
    order = np.argsort([-len(h["vertices"]) for h in holes], kind="stable")
    return [int(order[i]) for i in spread(len(order), k)]


def spread(n: int, k: int) -> np.ndarray:
    """``k`` indices spread evenly over ``range(n)`` (all of them when ``k >= n``)."""
    if k >= n:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, k)).astype(np.int64))


def pool_ratios(ratios, liepa, points, how: str = "total") -> float | None:
    """One figure for several probes' ratios to Liepa (None for none).

    ``total``: the probes' total error over Liepa's total, each probe's error the mean over its
    ``points`` truth points, i.e. ``sum(n e) / sum(n e_liepa)``: the benchmark's hole error
    (the mean over every removed point of a mesh) applied to the probes. A large probe counts
    as much as its points, and one whose Liepa fill is nearly exact (a flat of a CAD part) as
    little as its error, so a ratio of 10^4 on a planar probe does not decide the mesh.
    ``median``: the median ratio (every probe counts the same)."""
    if len(ratios) == 0:
        return None
    r = np.asarray(ratios, np.float64)
    if how == "median":
        return float(np.median(r))
    if how != "total":
        raise ValueError(f"unknown probe pooling '{how}' (expected one of {POOLS})")
    w = np.asarray(liepa, np.float64) * np.asarray(points, np.float64)
    return float((w * r).sum() / w.sum())


def probe_mesh(fill, vf, holes: list, sources: dict, s: RepairSettings) -> dict:
    """Pooled probe ratios of ``sources`` over up to ``s.probe_holes`` of ``holes`` (spread over
    them from the largest fill to the smallest): the probe gate's statistic (module notes),
    pooled by ``s.probe_pool`` (:func:`pool_ratios`).

    Returns
    -------
    dict with ``ratios`` (name -> the pooled ratio over every probe, or None when there was none),
    ``probes`` (how many), ``holes`` (the probed holes' indices into ``holes``), ``each``
    (per probe: the probed hole, Liepa's error, truth points, hole radius and every source's
    ratio), and ``liepa`` and ``radius2`` (:func:`pooled_scale`: what the gate's margin is
    measured against: :func:`srcurvann.repair.gate.gate_threshold`).
    """
    picked = probed_holes(holes, s.probe_holes)
    each = []
    for i in picked:
        r = probe_hole(fill, vf, holes[i], sources, s)
        each += [{"hole": i, **d, "ratios": {k: v[j] for k, v in r["ratios"].items()}}
                 for j, d in enumerate(r["probes"])]
    liepa, points = [e["liepa"] for e in each], [e["points"] for e in each]
    return {"ratios": {k: pool_ratios([e["ratios"][k] for e in each], liepa, points, s.probe_pool)
                       for k in sources},
            "probes": len(each), "holes": picked, "each": each, **pooled_scale(each)}


def pooled_scale(each) -> dict:
    """Liepa's mean error over the probes' truth points, ``liepa``, and the points-weighted mean
    squared radius of the probed holes, ``radius2`` (both None for no probe): what the gate's
    margin is measured against (:func:`srcurvann.repair.gate.gate_threshold`)."""
    if not each:
        return {"liepa": None, "radius2": None}
    w = np.asarray([e["points"] for e in each], np.float64)
    return {"liepa": float(np.dot(w, [e["liepa"] for e in each]) / w.sum()),
            "radius2": float(np.dot(w, [e["radius"] ** 2 for e in each]) / w.sum())}

"""SR-CurvANN repair of one mesh: coarse fill, curvature image per hole, inpainting, deformation.

Per mesh (paper, "Mesh repair"):

1. normalize (bounding-box center and diagonal, as the training meshes were), find the boundary
   loops once, choose the holes to fill (:mod:`srcurvann.repair.holes`: size limits, the open
   border of a scan) and coarse-fill them (:func:`fill.liepa_fill`, each on its neighbourhood);
2. per hole, its *context*: the faces within ``max_rings + 2`` rings of its new faces, cut once
   from a vertex-to-face index of the fill (:func:`hole_context`); everything below reads the
   context alone, so a hole costs the same in a 10 k-face and a 10 M-face mesh;
3. the region of interest (ROI): the new faces plus rings of original faces, grown until the
   original part's area is ``context`` times the hole's (at most ``max_rings`` rings, at least
   one), shrunk again if the union is not a topological disk;
4. the ROI is parametrized and rendered exactly as the patches stage does (mean curvature of the
   current filled mesh, same colormap and image size: the curvature of a ROI vertex reads its one
   ring, and a boundary vertex's its neighbours', so the context's two extra rings make it the
   whole mesh's value); the hole mask is every face touching a new vertex or the hole's boundary
   loop (the loop's curvature is biased by the coarse fill, so it is inpainted too);
5. the image source completes the image (an RGB rainbow image, or for scalar sources the
   float colormap parameter ``t`` itself, which skips the 8-bit round trip); the curvature at
   each new and loop vertex is decoded from it at the vertex's image position (colors decoded
   per pixel to ``t``, then bilinearly interpolated). ``target`` says how that becomes the
   deformation's target: ``absolute`` (default) takes the decoded value itself (the paper's
   reading); ``residual`` adds to the current curvature the *change* the source made, decoded
   image minus decoded rendering at the same position, so the rendering's own errors (pixel
   sampling, quantization) cancel and a source that changes nothing (the ``identity``) moves
   nothing;
6. deformation (:mod:`deform`, ``deform = paper | fairing``) moves the new vertices only; then
   the band of new vertices next to the original surface is smoothed;
7. coordinates go back to the input frame, and the original vertices are copied from the input
   exactly, so they never move.

Holes are repaired independently: each one's context holds the other holes' coarse fills as
they are (a whole-mesh sequential repair let a later hole see an earlier one deformed), so the
result does not depend on the order of the holes.

Coarse to fine (``coarse_density``) carries the coarse pass over as a *displacement*: the deformed
minus the undeformed coarse fill of the same hole, interpolated at the fine fill's new vertices
(closest point on that hole's coarse fill, barycentric) and added to Liepa's fine fill
(:func:`transfer`), so a coarse pass that changes nothing leaves the fine pass starting from
Liepa's fine fill.

A hole that cannot be handled (the ROI is no disk even with one ring, the loop is not simple, or
it has more than ``max_hole_fraction`` of the mesh's vertices on its boundary) keeps its coarse
fill and is reported in ``warnings``; a hole left open on purpose, or whose fill ran over its
time limit, is in ``skipped``.

An *image source* gives the completed image of a ROI: :class:`ImageInpainting` wraps any
:class:`srcurvann.inpaint.Inpainter` (``identity`` among them, the neutral element: its target is
the fill's own curvature); :class:`Oracle` renders the ground truth instead (for the benchmark's
ceiling).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from srcurvann.images.colormap import color_to_t, unsquash
from srcurvann.images.curvature import mean_curvature
from srcurvann.images.parametrize import parametrize
from srcurvann.images.render import render_curvature
from srcurvann.images.segment import why_not_disk
from srcurvann.mesh import topology as topo
from srcurvann.mesh.normalize import normalize
from srcurvann.repair import deform as dfm
from srcurvann.repair.fill import liepa_fill
from srcurvann.repair.holes import hole_table, point_diameter, select_holes

# rings of faces a hole's context holds beyond the ROI's largest growth: the mean curvature of a
# vertex reads its one ring, and a boundary vertex's reads its neighbours' (curvature.py), so two
# more rings make every ROI vertex's curvature exactly the whole mesh's
CURVATURE_RINGS = 2


@dataclass
class HoleContext:
    """One filled hole and its surroundings, cut from a fill: everything its repair reads, in
    local ids (``vid``/``fid`` give the fill's global ids, both sorted)."""
    V: np.ndarray              # (k,3) positions
    F: np.ndarray              # (t,3) local faces
    vid: np.ndarray            # (k,) global vertex ids
    fid: np.ndarray            # (t,) global face ids
    hole_faces: np.ndarray     # local ids of the hole's new faces
    free: np.ndarray           # local ids of the hole's new vertices
    loop: np.ndarray           # local ids of the hole's boundary loop vertices
    loops: list                # the hole's boundary loops (global ids)
    m_original: int            # global faces below this id are original surface


@dataclass
class ROI:
    faces: np.ndarray          # ROI faces (ids in the filled mesh)
    vid: np.ndarray            # ROI vertices (global ids), local i is global vid[i]
    V: np.ndarray
    F: np.ndarray              # local faces
    free: np.ndarray           # local ids of this hole's new vertices
    ring: np.ndarray           # local ids of the hole's boundary loop vertices
    start: int                 # local id of the boundary vertex placed first on the circle
    rings: int
    m_original: int = 0        # faces below this id are original surface
    loops: list = field(default_factory=list)   # the hole's boundary loops (global ids)
    ctx: HoleContext | None = None              # the context it was cut from
    ctx_ids: np.ndarray | None = None           # local i is the context's vertex ctx_ids[i]


@dataclass
class RoiImage:
    rgb: np.ndarray
    mask: np.ndarray           # bool, True = to inpaint
    valid: np.ndarray
    uv: np.ndarray             # (n_local, 2) pixel coordinates
    roi: ROI
    t: np.ndarray | None = None    # (H, W) float colormap parameter of the rendering


class ImageInpainting:
    """Image source: an :class:`~srcurvann.inpaint.Inpainter` on the ROI's image; scalar
    inpainters get the rendered ``t`` image and return ``t``, the others RGB."""

    def __init__(self, inpainter):
        self.inpainter = inpainter
        self.name = getattr(inpainter, "name", "?")
        self.probe_ok = self.name != "identity"          # nothing to gate (repair_mesh's probe)
        self.last = None

    def __call__(self, img: RoiImage):
        inp = self.inpainter
        if hasattr(inp, "for_hole"):                     # an ensemble routing by hole size
            roi = img.roi                                # (the frame's diagonal is 1)
            inp = inp.for_hole(sum(len(lp) for lp in roi.loops), point_diameter(roi.V[roi.ring]))
        if getattr(inp, "scalar", False) and img.t is not None:
            out = inp.complete_t(img.t, img.mask, img.valid)
        else:
            out = inp(img.rgb, img.mask, img.valid)
        last = getattr(inp, "last", None)                # an ensemble's gate, for the record
        self.last = last[0] if last else None
        return out


class Scaled:
    """An image source whose correction is scaled by ``gain``: ``t + gain (p - t)``, with ``p``
    the source's completion and ``t`` the rendering (an RGB completion is decoded to ``t``
    first, against the decoded rendering). ``gain = 0`` is the identity source and never calls
    the source; ``gain = 1`` returns the source's own image."""

    def __init__(self, source, gain: float):
        self.source, self.gain = source, float(gain)
        self.name = f"{getattr(source, 'name', '?')}x{self.gain:g}"
        self.last = None

    def __call__(self, img: RoiImage):
        if self.gain == 0.0:
            return img.t if img.t is not None else img.rgb
        out = self.source(img)
        self.last = getattr(self.source, "last", None)
        if self.gain == 1.0:
            return out
        out = np.asarray(out)
        if out.ndim == 3:
            out, ref = color_to_t(out), color_to_t(img.rgb)
        else:
            ref = img.t
        return ref + self.gain * (out - ref)


def hole_context(fill, Vc, hole: dict, vf, rings: int) -> HoleContext:
    """The faces of ``fill`` within ``rings`` rings of ``hole``'s new faces, at positions ``Vc``;
    ``vf`` is :func:`~srcurvann.mesh.topology.vertex_faces` of ``fill.F`` (built once per fill).
    Work proportional to the context, never to the mesh."""
    fid = topo.grow_faces(fill.F, vf, hole["faces"], rings)[-1]
    Vs, Fs, vid = topo.submesh(Vc, fill.F, fid)
    loop_v = np.unique(np.concatenate([np.asarray(lp) for lp in hole["loops"]])) \
        if hole["loops"] else np.zeros(0, np.int64)
    free, loop = topo.local_ids(vid, hole["vertices"]), topo.local_ids(vid, loop_v)
    return HoleContext(V=Vs, F=Fs, vid=vid, fid=fid,
                       hole_faces=np.searchsorted(fid, np.asarray(hole["faces"], np.int64)),
                       free=free[free >= 0], loop=loop[loop >= 0], loops=list(hole["loops"]),
                       m_original=fill.m_original)


def hole_roi(ctx: HoleContext, *, context: float, max_rings: int):
    """The region of interest of one filled hole (see module notes), or ``(None, reason)``:
    the hole's faces plus rings of faces, grown until the original part's area is ``context``
    times the hole's (at most ``max_rings`` rings), shrunk ring by ring while not a disk."""
    area = topo.face_areas(ctx.V, ctx.F)
    vf = topo.vertex_faces(ctx.F, len(ctx.V))
    cur = np.unique(ctx.hole_faces)
    hole_area = float(area[cur].sum())
    levels = [cur]
    for _ in range(max_rings):
        cur = np.unique(topo.gather_rows(*vf, np.unique(ctx.F[cur])))
        levels.append(cur)
        if float(area[cur].sum()) - hole_area >= context * hole_area:
            break
    why = "no ring"
    for rings in range(len(levels) - 1, 0, -1):
        faces = levels[rings]
        Vs, Fs, cid = topo.submesh(ctx.V, ctx.F, faces)
        why = why_not_disk(Fs)
        if why is None:
            free, ring = topo.local_ids(cid, ctx.free), topo.local_ids(cid, ctx.loop)
            gv = ctx.vid[cid]
            outer = topo.boundary_loops(Fs)[0]
            start = int(outer[np.argmin(gv[outer])])
            return ROI(ctx.fid[faces], gv, Vs, Fs, free[free >= 0], ring[ring >= 0], start, rings,
                       m_original=ctx.m_original, loops=ctx.loops, ctx=ctx, ctx_ids=cid), None
    return None, f"region of interest is not a disk ({why})"


def render_roi(roi: ROI, H_local, *, image_size: int, margin: int, param: str, transform: str,
               scale: float) -> RoiImage:
    p = parametrize(roi.V, roi.F, method=param, size=image_size, margin=margin,
                    boundary_start=roi.start)
    r = render_curvature(p.uv, roi.F, H_local, image_size, transform=transform, scale=scale)
    unknown = np.zeros(len(roi.V), dtype=bool)
    unknown[roi.free] = True
    unknown[roi.ring] = True
    hole_faces = np.flatnonzero(unknown[roi.F].any(1))
    gone = np.zeros(len(roi.F) + 1, dtype=bool)
    gone[hole_faces] = True
    return RoiImage(rgb=r.rgb, mask=gone[r.face], valid=r.valid > 0, uv=p.uv, roi=roi, t=r.t)


def sample_curvature(image, uv, *, transform: str, scale: float):
    """Decode a completed image to curvature at image positions ``uv`` (column, row): an RGB
    rainbow image ``(H, W, 3)`` or a float ``t`` image ``(H, W)``."""
    from scipy.ndimage import map_coordinates

    image = np.asarray(image)
    t = color_to_t(image) if image.ndim == 3 else image.astype(np.float64)
    coords = np.stack([uv[:, 1] - 0.5, uv[:, 0] - 0.5])
    ts = map_coordinates(t, coords, order=1, mode="nearest")
    return -unsquash(ts, transform=transform, scale=scale)


@dataclass
class RepairResult:
    V: np.ndarray
    F: np.ndarray
    n_original: int
    holes: list                # per filled hole: its record (see repair_mesh)
    warnings: list
    seconds: dict
    skipped: list = field(default_factory=list)     # holes left open: loop_index, edges, reason
    table: list = field(default_factory=list)       # every hole's size (repair.holes.hole_table)
    probe: dict | None = None                       # the probe gate's record (probe_gain)


TARGETS = ("residual", "absolute")


def target_curvature(done, img: RoiImage, *, target: str, transform: str, scale: float):
    """Per-vertex target mean curvature of a ROI from a completed image ``done`` (RGB or ``t``;
    module notes, step 4); ``residual`` adds the change to the ROI's own current curvature."""
    Hs = sample_curvature(done, img.uv, transform=transform, scale=scale)
    if target == "absolute":
        return Hs
    ref = img.rgb if np.asarray(done).ndim == 3 else img.t
    H_roi = mean_curvature(img.roi.V, img.roi.F)
    return H_roi + (Hs - sample_curvature(ref, img.uv, transform=transform, scale=scale))


def roi_image(roi, Vc, F, *, image_size, margin, param, transform, scale, H=None) -> RoiImage:
    """The curvature image of one region of interest of the current fill ``(Vc, F)``: exactly
    what a repair shows its image source (the roi_pairs stage renders its inputs with it).
    ``H``: the fill's per-vertex mean curvature, when the caller already has it; else it is
    computed on the ROI's context alone (the same values: module notes)."""
    if H is not None:
        H_roi = np.asarray(H)[roi.vid]
    else:
        ctx = roi.ctx
        H_roi = mean_curvature(np.asarray(Vc)[ctx.vid], ctx.F)[roi.ctx_ids]
    return render_roi(roi, H_roi, image_size=image_size, margin=margin, param=param,
                      transform=transform, scale=scale)


def _deform_roi(roi, img, source, rec, *, deform, transform, scale, color_threshold, max_iters,
                step, fair_iters, damping, normal_only, target, fair_accept):
    """Inpaint one rendered region of interest and deform it; returns its new local positions."""
    done = source(img)
    if getattr(source, "last", None):
        rec["gate"] = source.last
    rows = np.concatenate([roi.free, roi.ring])
    Hs = target_curvature(done, img, target=target, transform=transform, scale=scale)
    if deform == "fairing":
        rec["iterations"] = fair_iters
        return dfm.fair_to_curvature(roi.V, roi.F, roi.free, rows, Hs[rows], iters=fair_iters,
                                     damping=damping, normal_only=normal_only,
                                     residual=target == "residual", accept=fair_accept)
    Vr, its, counts = dfm.paper_deform(roi.V, roi.F, roi.free, Hs[roi.free], transform=transform,
                                       scale=scale, color_threshold=color_threshold,
                                       max_iters=max_iters, step=step)
    rec["iterations"], rec["controls"] = its, counts
    return Vr


def why_keep_coarse(hole: dict, n: int, max_hole_fraction: float, min_new_vertices: int = 0):
    """Why a filled hole keeps its coarse fill before any ROI is cut (several loops, too large,
    nothing to move, fewer new vertices than ``min_new_vertices``), or None."""
    n_b = sum(len(lp) for lp in hole["loops"])
    if len(hole["loops"]) != 1:
        return f"{len(hole['loops'])} boundary loops"
    if n_b > max_hole_fraction * n:
        return (f"{n_b} boundary vertices, more than repair.max_hole_fraction="
                f"{max_hole_fraction} of {n}")
    if len(hole["vertices"]) == 0:
        return "no new vertex to move"
    if len(hole["vertices"]) < min_new_vertices:
        return (f"{len(hole['vertices'])} new vertices, fewer than "
                f"repair.min_new_vertices={min_new_vertices}")
    return None


def _record(hi: int, hole: dict) -> dict:
    return {"hole": hi, "loop_index": int(hole.get("loop_index", hi)),
            "edges": int(sum(len(lp) for lp in hole["loops"])),
            "new_vertices": int(len(hole["vertices"])), "new_faces": int(len(hole["faces"])),
            "deformed": False}


def hole_rois(fill, Vc, n, *, context, max_rings, max_hole_fraction):
    """Every hole of ``fill`` with its region of interest on the positions ``Vc``: yields
    ``(record, roi)`` with ``roi`` None and ``record["reason"]`` set for a hole that keeps its
    coarse fill (several loops, too large, nothing to move, no disk). Each ROI is cut from its
    hole's context (:func:`hole_context`), so the cost per hole is local."""
    vf = topo.vertex_faces(fill.F, len(fill.V))
    for hi, hole in enumerate(fill.holes):
        rec = _record(hi, hole)
        why = why_keep_coarse(hole, n, max_hole_fraction)
        roi = None
        if why is None:
            ctx = hole_context(fill, Vc, hole, vf, max_rings + CURVATURE_RINGS)
            roi, why = hole_roi(ctx, context=context, max_rings=max_rings)
        if roi is None:
            rec["reason"] = why
        yield rec, roi


def deform_hole(ctx: HoleContext, source, rec: dict, *, deform, image_size, margin, param,
                transform, scale, context, max_rings, color_threshold, max_iters, step,
                fair_iters, damping, normal_only, band_smooth_iters, target, fair_accept):
    """Render, inpaint and deform one hole on its context (one pass).

    Returns
    -------
    V : (k,3) the context's positions with the hole's new vertices moved, or None when the hole
        keeps its positions (``rec["reason"]`` says why).
    """
    roi, why = hole_roi(ctx, context=context, max_rings=max_rings)
    if roi is None:
        rec["reason"] = why
        return None
    try:
        H = mean_curvature(ctx.V, ctx.F)[roi.ctx_ids]
        img = render_roi(roi, H, image_size=image_size, margin=margin, param=param,
                         transform=transform, scale=scale)
        Vr = _deform_roi(roi, img, source, rec, deform=deform, transform=transform, scale=scale,
                         color_threshold=color_threshold, max_iters=max_iters, step=step,
                         fair_iters=fair_iters, damping=damping, normal_only=normal_only,
                         target=target, fair_accept=fair_accept)
    except (ValueError, np.linalg.LinAlgError, RuntimeError) as exc:
        rec["reason"] = f"{type(exc).__name__}: {exc}; kept the coarse fill"
        return None
    hole_size = float(np.ptp(roi.V, 0).max())
    moved = np.linalg.norm(Vr[roi.free] - roi.V[roi.free], axis=1)
    if not np.isfinite(Vr).all() or moved.max() > hole_size:
        rec["reason"] = (f"deformation diverged (moved {moved.max():.3g}, region size "
                         f"{hole_size:.3g}); kept the coarse fill")
        return None
    is_free = np.zeros(len(roi.V), dtype=bool)
    is_free[roi.free] = True
    A = topo.vertex_adjacency(roi.F, len(roi.V))
    near = (A @ (~is_free).astype(np.float64)) > 0
    Vr = dfm.smooth_band(Vr, roi.F, np.flatnonzero(is_free & near), iters=band_smooth_iters)
    rec.update(deformed=True, rings=roi.rings, roi_faces=int(len(roi.F)),
               max_move=float(np.linalg.norm(Vr[roi.free] - roi.V[roi.free], axis=1).max()))
    V = ctx.V.copy()
    V[roi.ctx_ids[roi.free]] = Vr[roi.free]
    return V


def transfer_displacement(Vc, Fc, D, points):
    """The displacement ``D`` (per vertex of the triangles ``(Vc, Fc)``) interpolated at
    ``points``: barycentric on the closest triangle (:func:`transfer`)."""
    import trimesh

    if len(Fc) == 0 or len(points) == 0 or not np.any(D):
        return np.zeros((len(points), 3))
    m = trimesh.Trimesh(Vc, Fc, process=False)
    q, _, tri = trimesh.proximity.closest_point(m, points)
    bary = np.clip(trimesh.triangles.points_to_barycentric(Vc[Fc[tri]], q), 0.0, 1.0)
    bary /= bary.sum(1, keepdims=True)
    return np.einsum("kj,kjc->kc", bary, D[Fc[tri]])


def _carry_coarse(coarse: HoleContext, Vk, fine: HoleContext):
    """The fine context's positions plus the coarse pass's displacement (:func:`transfer`)."""
    D = np.asarray(Vk, np.float64) - coarse.V
    V = fine.V.copy()
    V[fine.free] += transfer_displacement(coarse.V, coarse.F[coarse.hole_faces], D, V[fine.free])
    return V


def transfer(coarse, Vk, fine):
    """Initial positions for the fine fill's new vertices: Liepa's fine fill plus the coarse
    pass's displacement ``Vk - coarse.V``, interpolated at each fine new vertex by its
    barycentric coordinates on the closest undeformed coarse new face of the same hole (the
    displacement is zero on the original vertices, so it fades to zero at the hole's boundary).
    A coarse pass that moved nothing returns the fine fill unchanged."""
    V = fine.V.copy()
    D = np.asarray(Vk, np.float64) - coarse.V
    D[:coarse.n_original] = 0.0
    by_loop = {h["loop_index"]: h for h in coarse.holes}
    for h in fine.holes:
        c = by_loop.get(h["loop_index"])
        if c is None or len(h["vertices"]) == 0:
            continue
        Fc = coarse.F[c["faces"]]
        V[h["vertices"]] += transfer_displacement(coarse.V, Fc, D, V[h["vertices"]])
    return V


# the keywords of repair_mesh that one hole's repair (repair_hole) takes
HOLE_KEYS = ("deform", "image_size", "margin", "param", "transform", "scale", "context",
             "max_rings", "color_threshold", "max_iters", "step", "fair_iters",
             "coarse_fair_iters", "fair_accept", "damping", "normal_only", "band_smooth_iters",
             "target")


def hole_kwargs(kw: dict) -> dict:
    """The :data:`HOLE_KEYS` of a ``repair_mesh`` keyword dict."""
    return {k: kw[k] for k in HOLE_KEYS}


def repair_hole(fine: HoleContext, coarse: HoleContext | None, source, rec: dict, *,
                coarse_fair_iters: int | None = None, **kw):
    """One hole's repair on its contexts: the coarse pass (when ``coarse`` is given) deformed
    and carried over to the fine fill, then the fine pass. ``coarse_fair_iters``: the coarse
    pass's fairing iterations (None: ``fair_iters``, as the fine pass). Returns the fine
    context's new positions of its ``free`` vertices, or None (``rec["reason"]`` says why)."""
    V = fine.V
    if coarse is not None:
        crec = {"deformed": False}
        ckw = kw if coarse_fair_iters is None else {**kw, "fair_iters": int(coarse_fair_iters)}
        Vk = deform_hole(coarse, source, crec, **ckw)
        rec["coarse"] = {k: crec[k] for k in ("deformed", "reason", "gate", "iterations")
                         if k in crec}
        if Vk is not None:
            V = _carry_coarse(coarse, Vk, fine)
    start = HoleContext(**{**fine.__dict__, "V": V})
    out = deform_hole(start, source, rec, **kw)
    if out is None:
        return None if V is fine.V else V[fine.free]      # the carried coarse pass, if any
    return out[fine.free]


FALLBACKS = ("identity", "liepa", "probed")


def _check_gate(fallback: str, margin: float) -> None:
    """The probe gate's own keys, checked up front (also where the gate is off, so a bad
    value in ``params.yaml`` is an error the first time, not when ``repair.probe`` is turned on)."""
    if fallback not in FALLBACKS:
        raise ValueError(f"repair.probe_fallback must be one of {FALLBACKS} (got '{fallback}')")
    if not margin >= 0:                                   # NaN fails too
        raise ValueError(f"repair.probe_margin must be 0 or more (got {margin})")


def probe_gain(fill, vf, holes, source, *, count, gains, threshold, distance, max_holes,
               fallback: str = "liepa", margin: float = 0.0, **kw) -> dict:
    """The gain the probes give ``source`` on this mesh (``repair_mesh``'s ``probe``): the one
    of ``gains`` whose pooled probe ratio to Liepa is lowest, or, when even that is above the
    gate's threshold (``threshold`` less the ``margin``,
    :func:`~srcurvann.repair.probe.gate_threshold`), the ``fallback``'s: 0 (the identity source)
    for ``identity``, None (Liepa's fill, no deformation) for ``liepa``, and for ``probed`` 0
    where the identity's own pooled probes pass the same threshold (it is probed too), else
    None; 1 when no probe could be made. Returns the
    :func:`~srcurvann.repair.probe.probe_mesh` record with ``gain`` and the ``threshold`` the
    probes were held to added."""
    from srcurvann.repair.probe import gate_threshold, probe_mesh

    _check_gate(fallback, margin)
    probed = [float(g) for g in gains]
    if fallback == "probed" and 0.0 not in probed:
        probed.append(0.0)
    res = probe_mesh(fill, vf, holes, {g: Scaled(source, g) for g in probed},
                     max_holes=max_holes, distance=distance, count=count, **kw)
    known = {g: r for g, r in res["ratios"].items()
             if r is not None and g in {float(x) for x in gains}}
    if not known:
        return {**res, "gain": 1.0}
    threshold = gate_threshold(threshold, margin, res["radius2"], res["liepa"])
    res["threshold"] = threshold
    g, r = min(known.items(), key=lambda kv: (kv[1], kv[0]))
    if r <= threshold:
        return {**res, "gain": g}
    if fallback == "identity":
        return {**res, "gain": 0.0}
    r0 = res["ratios"].get(0.0)
    return {**res, "gain": 0.0 if fallback == "probed" and r0 is not None and r0 <= threshold
            else None}


def repair_mesh(V, F, source=None, *, deform: str = "fairing", image_size: int = 128,
                margin: int = 4, param: str = "harmonic", transform: str = "arctan",
                scale: float = 8.0, context: float = 1.0, max_rings: int = 8,
                color_threshold: float = 30.0, max_iters: int = 20, step: float = 1.0,
                fair_iters: int = 16, coarse_fair_iters: int | None = 16,
                fair_accept: bool = True, damping: float = 0.1, normal_only: bool = True,
                band_smooth_iters: int = 1, max_hole_fraction: float = 0.25,
                coarse_density: float | None = None, target: str = "absolute",
                max_hole_edges: int | None = None, max_hole_diameter: float | None = None,
                keep_border: bool = False, fill_time_limit_s: float = 10.0,
                min_new_vertices: int = 0, probe: int = 0, probe_gains=(1.0,),
                probe_threshold: float = 1.0, probe_distance: float = 2.5,
                probe_holes: int = 10, probe_match: float = 1.0, probe_pool: str = "total",
                probe_fallback: str = "liepa", probe_margin: float = 0.02,
                progress: bool = False) -> RepairResult:
    """Repair the holes of ``(V, F)`` (see module notes).

    Parameters
    ----------
    source : image source or None
        ``None`` gives the coarse (Liepa) fill only.
    deform : {"fairing", "paper"}
    coarse_density : float, optional
        Coarse to fine: fill with this CGAL density first (coarser than the default sqrt(2)),
        render, inpaint and deform that coarse fill, carry its displacement over to the fine fill
        (:func:`transfer`), then render, inpaint and deform the fine fill. ``None``: fine only.
    fair_iters, coarse_fair_iters : int
        The fairing's damped Gauss-Newton steps in the fine pass and in the coarse pass
        (``coarse_fair_iters`` None: the same). The defaults are the shipped ones
        (``repair.fair_iters``, ``repair.coarse_fair_iters``: 16 and 16, with ``fair_accept``),
        chosen on the validation split's 48 perforations (model card, "This release"): 4 steps
        stop short of the least-squares fit on large holes, and without the acceptance test 12
        or more fine steps shoot single new vertices out of the surface (spikes above Liepa's
        largest deviation, which the one-sided hole error does not see). The previous release
        took 8 and 4 untested steps.
    fair_accept : bool
        The fairing keeps a step only when it lowers the fit's residual (Levenberg-Marquardt;
        :func:`srcurvann.repair.deform.fair_to_curvature`); False takes every step, as the
        previous release did.
    target : {"residual", "absolute"}
        How the decoded image becomes the target curvature (module notes, step 4).
    max_hole_edges, max_hole_diameter, keep_border
        Which holes to leave open (:func:`srcurvann.repair.holes.select_holes`).
    fill_time_limit_s : float
        A giant hole whose CGAL fill runs longer stays open (:mod:`srcurvann.repair.fill`).
    min_new_vertices : int
        A hole whose fill has fewer new vertices keeps Liepa's fill: its image holds too few
        pixels of new surface to go on, and the deformation's sampling noise then outweighs
        what a target can add (measured on the validation split; see the model card).
    probe : int
        Probes per probed hole (:mod:`srcurvann.repair.probe`; 0: none): a hole of the same
        size cut from the known surface next to it, repaired with the source at each of
        ``probe_gains`` (:class:`Scaled`) and measured against what was cut, for up to
        ``probe_holes`` holes spread over the sizes. Every hole is then repaired at the gain
        whose pooled probe ratio to Liepa is lowest, or, when even that is above
        ``probe_threshold`` less ``probe_margin`` R^2 of error per probe point over Liepa's
        (R the hole's radius; :func:`srcurvann.repair.probe.gate_threshold`: a gain a small
        curvature bias would give does not count), by ``probe_fallback``: ``identity``
        (the identity source, gain 0),
        ``liepa`` (every hole keeps Liepa's fill) or ``probed`` (the identity where its own
        probes pass the threshold, else Liepa's fill): a safety gate that needs no ground
        truth (:func:`probe_gain`). The decision is the mesh's, not each hole's: one hole's
        probes predict its own outcome poorly (next to a hole the surface differs from the
        hole's), their pool over the mesh predicts the mesh's (see the model card).
        ``probe_pool``: ``total``, the probes' total error over Liepa's, as the benchmark
        pools a mesh's holes, or ``median``, their median ratio
        (:func:`srcurvann.repair.probe.pool_ratios`). ``probe_distance``: probe centres at
        this many hole radii from the hole. Sources that read the ground truth (the oracle)
        are never probed.
    progress : bool
        A progress bar over the holes (stderr).

    Returns
    -------
    RepairResult, in the input's frame; ``V[:n_original]`` equals the input exactly. ``holes``
    has one record per filled hole (``hole``, ``loop_index``, ``edges``, ``new_vertices``,
    ``new_faces``, ``deformed`` and, when not deformed, ``reason``), ``skipped`` every hole
    left open and why, ``table`` every hole's size, ``probe`` the probe gate's record
    (:func:`probe_gain`) when it ran.
    """
    args = dict(locals())                         # the keywords, before any other local
    if deform not in ("fairing", "paper"):
        raise ValueError(f"unknown deformation '{deform}' (expected paper or fairing)")
    if target not in TARGETS:
        raise ValueError(f"unknown curvature target '{target}' (expected one of {TARGETS})")
    from srcurvann.repair.probe import POOLS

    if probe_pool not in POOLS:
        raise ValueError(f"repair.probe_pool must be one of {POOLS} (got '{probe_pool}')")
    _check_gate(probe_fallback, probe_margin)
    if probe < 0 or probe_holes < 1:
        raise ValueError(f"repair.probe must be 0 or more and repair.probe_holes 1 or more "
                         f"(got {probe}, {probe_holes})")
    V0 = np.asarray(V, dtype=np.float64)
    F0 = np.asarray(F, dtype=np.int64)
    t0 = time.perf_counter()
    Vn, center, s = normalize(V0)
    if hasattr(source, "set_frame"):
        source.set_frame(center, s)
    loops = topo.boundary_loops(F0)
    table = hole_table(V0, loops)
    chosen, skip = select_holes(table, max_edges=max_hole_edges, max_diameter=max_hole_diameter,
                                keep_border=keep_border)
    fkw = dict(loops=loops, time_limit_s=fill_time_limit_s)
    fill = liepa_fill(Vn, F0, holes=chosen, skip_reasons=skip, **fkw)
    t_fill = time.perf_counter() - t0
    warnings = list(fill.warnings)
    n = len(V0)
    dkw = hole_kwargs(args)
    Vc = fill.V.copy()
    report = [_record(hi, h) for hi, h in enumerate(fill.holes)]
    probed = None
    if source is not None and fill.holes:
        vf = topo.vertex_faces(fill.F, len(fill.V))
        rings = max_rings + CURVATURE_RINGS
        src = source
        if probe > 0 and getattr(source, "probe_ok", True):
            eligible = [h for h in fill.holes
                        if why_keep_coarse(h, n, max_hole_fraction, min_new_vertices) is None]
            probed = probe_gain(fill, vf, eligible, source, count=probe, gains=probe_gains,
                                threshold=probe_threshold, distance=probe_distance,
                                max_holes=probe_holes, match=probe_match, pool=probe_pool,
                                fallback=probe_fallback, margin=probe_margin,
                                coarse_density=coarse_density,
                                rings=rings, fill_kw={"time_limit_s": fill_time_limit_s},
                                repair_kw=dkw)
            if probed["gain"] is None:
                src = None
                warnings.append(f"probe gate: Liepa's fill for every hole (probe ratios "
                                f"{probed['ratios']})")
            elif probed["gain"] != 1.0:
                src = Scaled(source, probed["gain"])
                warnings.append(f"probe gate: gain {probed['gain']:g} (probe ratios "
                                f"{probed['ratios']})")
        coarse, vfc = None, None
        if coarse_density is not None and src is not None:
            coarse = liepa_fill(Vn, F0, density=coarse_density,
                                holes=[h["loop_index"] for h in fill.holes], **fkw)
            vfc = topo.vertex_faces(coarse.F, len(coarse.V))
            by_loop = {h["loop_index"]: h for h in coarse.holes}
        holes = enumerate(fill.holes)
        if progress:
            from tqdm import tqdm

            holes = tqdm(holes, total=len(fill.holes), desc="holes", unit="hole", leave=False,
                         mininterval=1.0, disable=None)      # (None: off when not a terminal)
        for hi, hole in holes:
            rec = report[hi]
            why = why_keep_coarse(hole, n, max_hole_fraction, min_new_vertices)
            if why is None and src is None:             # (one warning for the mesh, above)
                rec["reason"] = "the probe gate keeps Liepa's fill"
                continue
            if why is not None:
                rec["reason"] = why
                warnings.append(f"hole {hi}: coarse fill only: {why}")
                continue
            ctx = hole_context(fill, fill.V, hole, vf, rings)
            cctx = None
            if coarse is not None and hole["loop_index"] in by_loop:
                ch = by_loop[hole["loop_index"]]
                if why_keep_coarse(ch, n, max_hole_fraction) is None:
                    cctx = hole_context(coarse, coarse.V, ch, vfc, rings)
            pos = repair_hole(ctx, cctx, src, rec, **dkw)
            if pos is not None:
                Vc[ctx.vid[ctx.free]] = pos
            if not rec["deformed"]:
                warnings.append(f"hole {hi}: coarse fill only: {rec.get('reason', '?')}")
    out = Vc / s + center
    out[:n] = V0                                  # the original vertices, exactly
    return RepairResult(out, fill.F, n, report, warnings,
                        {"fill": t_fill, "total": time.perf_counter() - t0},
                        skipped=fill.skipped, table=table, probe=probed)


class Oracle:
    """Image source that renders the ground truth's curvature over a repaired ROI, as a scalar
    ``t`` image (no 8-bit quantization: the ceiling of any source).

    The ground-truth ROI is the same original faces plus the ground truth's own faces in the
    hole; it shares the repaired ROI's outer boundary, so parametrizing it with the same boundary
    map (same start vertex) puts the true surface where the network's prediction would go.

    Parameters
    ----------
    Vg, Fg : the ground truth, in the perforated mesh's frame
    kept : (n,) int array, ground-truth id of every perforated vertex
    removed_faces : ground-truth ids of the faces the perforation removed
    """

    name = "oracle"
    probe_ok = False                  # it reads the ground truth of the real holes only

    def __init__(self, Vg, Fg, kept, removed_faces, *, image_size, margin, param, transform, scale):
        self.Vg_in, self.Fg = np.asarray(Vg, np.float64), np.asarray(Fg, np.int64)
        self.set_frame(np.zeros(3), 1.0)
        self.kept = np.asarray(kept, np.int64)
        self.removed = np.asarray(removed_faces, np.int64)
        self.kw = dict(image_size=image_size, margin=margin, param=param)
        self.transform, self.scale = transform, scale
        self.n = len(self.kept)

    def set_frame(self, center, s):
        """Use the repair's normalized frame (``(V - center) * s``) and its curvature units."""
        self.Vg = (self.Vg_in - center) * s
        self.Hg = mean_curvature(self.Vg, self.Fg)

    def __call__(self, img: RoiImage):
        roi = img.roi
        F_roi_global = roi.vid[roi.F]
        orig = roi.faces < roi.m_original        # new faces may join three original vertices
        gt_faces_orig = self.kept[F_roi_global[orig]]                 # GT ids
        # the ground truth's faces of this hole: removed faces touching this hole's loop
        loop_gt = self.kept[np.unique(np.concatenate([np.asarray(lp) for lp in roi.loops]))]
        on_loop = np.zeros(len(self.Vg), dtype=bool)
        on_loop[loop_gt] = True
        rem = self.Fg[self.removed]
        _, comp = topo.face_components(rem)
        touching = np.unique(comp[on_loop[rem].any(1)])
        gt_hole = rem[np.isin(comp, touching)]
        Fg_roi = np.concatenate([gt_faces_orig, gt_hole])
        Vs, Fs, vid = topo.remove_unreferenced(self.Vg, Fg_roi)
        start_gt = self.kept[roi.vid[roi.start]]
        loc = np.flatnonzero(vid == start_gt)
        if why_not_disk(Fs) is not None or len(loc) == 0:
            return img.t                                             # nothing better to offer
        p = parametrize(Vs, Fs, method=self.kw["param"], size=self.kw["image_size"],
                        margin=self.kw["margin"], boundary_start=int(loc[0]))
        r = render_curvature(p.uv, Fs, self.Hg[vid], self.kw["image_size"],
                             transform=self.transform, scale=self.scale)
        return np.where(img.mask & (r.valid > 0), r.t, img.t)

"""One hole's repair on its context: render, inpaint, deform (one pass), and coarse to fine.

A pass (:func:`deform_hole`) cuts the hole's ROI from its context, renders it
(:mod:`srcurvann.roi.image`), asks the image source for the completed image, decodes the target
curvature at the new and loop vertices, and deforms the new vertices only
(:mod:`srcurvann.repair.deform`, ``deform = fairing | paper``); then the band of new vertices next
to the original surface is smoothed. A pass that fails or diverges keeps the positions it started
from and says why in the hole's record. A source of offsets (``field = "offset"``, such as
:class:`~srcurvann.roi.source.OffsetOracle`) moves each new vertex along its normal by the
offset decoded at its image position instead, with no curvature fit.

Coarse to fine (:func:`repair_hole` with a coarse context) carries the coarse pass over as a
*displacement*: the deformed minus the undeformed coarse fill of the same hole, interpolated at the
fine fill's new vertices (closest point on that hole's coarse fill, barycentric) and added to
Liepa's fine fill, so a coarse pass that changes nothing leaves the fine pass starting from Liepa.
"""
from __future__ import annotations

import numpy as np

from srcurvann.images.colormap import t_to_color
from srcurvann.images.curvature import mean_curvature, vertex_normals
from srcurvann.mesh import topology as topo
from srcurvann.repair import deform as dfm
from srcurvann.repair.settings import RepairSettings
from srcurvann.roi.context import HoleContext, hole_roi
from srcurvann.roi.image import render_roi, sample_field, target_curvature

STAGES = ("coarse", "fine")


HOLE_GREY = np.array([96, 96, 96], np.uint8)      # the hole's pixels as the source is shown them


def roi_pictures(img, done) -> dict:
    """A pass's images for a report, ``(H, W, 3)`` uint8 each: ``fill`` the rendering of the
    coarse fill's curvature, ``input`` the same with the pixels to inpaint grey (what the source
    is asked to complete), ``inpainted`` the source's completion (a ``t`` image colored
    through the rainbow), black outside the disk."""
    done = np.asarray(done)
    out = t_to_color(np.clip(done, 0.0, 1.0)) if done.ndim == 2 else done
    out = np.where(img.valid[..., None], out, 0).astype(np.uint8)
    shown = np.where(img.mask[..., None] & img.valid[..., None], HOLE_GREY, img.rgb)
    return {"fill": np.asarray(img.rgb, np.uint8), "input": shown.astype(np.uint8),
            "inpainted": out}


def deform_roi(roi, img, source, rec: dict, s: RepairSettings, *, fair_iters: int):
    """Inpaint one rendered ROI and deform it; returns its new local positions ``(n_local, 3)``."""
    done = source(img)
    if source.last:
        rec["gate"] = source.last
    if "images" in rec:                       # asked for by a report (repair_mesh(images=True))
        rec["images"][img.stage] = roi_pictures(img, done)
    if getattr(source, "field", "curvature") == "offset":    # move along the normals instead
        N = vertex_normals(roi.V, roi.F)
        Vr = np.array(roi.V, np.float64)
        Vr[roi.free] += sample_field(done, img.uv[roi.free])[:, None] * N[roi.free]
        rec["iterations"] = 0
        return Vr
    rows = np.concatenate([roi.free, roi.ring])
    Hs = target_curvature(done, img, s.render, target=s.target)
    if s.deform == "fairing":
        rec["iterations"] = fair_iters
        return dfm.fair_to_curvature(roi.V, roi.F, roi.free, rows, Hs[rows], iters=fair_iters,
                                     damping=s.damping, normal_only=s.normal_only,
                                     residual=s.target == "residual", accept=s.fair_accept)
    Vr, its, counts = dfm.paper_deform(roi.V, roi.F, roi.free, Hs[roi.free],
                                       transform=s.render.transform, scale=s.render.scale,
                                       color_threshold=s.color_threshold, max_iters=s.max_iters,
                                       step=s.step)
    rec["iterations"], rec["controls"] = its, counts
    return Vr


def deform_hole(ctx: HoleContext, source, rec: dict, s: RepairSettings, *,
                stage: str = "fine"):
    """One pass on a hole's context (module notes). ``stage``: ``fine``, or ``coarse`` (its
    fairing takes ``coarse_fair_iters``); the image carries it (``RoiImage.stage``), so a source
    can tell the passes apart.

    Returns
    -------
    V : (k,3) the context's positions with the hole's new vertices moved, or None when the hole
        keeps its positions (``rec["reason"]`` says why).
    """
    iters = s.fair_iters if stage == "fine" or s.coarse_fair_iters is None \
        else int(s.coarse_fair_iters)
    roi, why = hole_roi(ctx, context=s.context, max_rings=s.max_rings)
    if roi is None:
        rec["reason"] = why
        return None
    try:
        H = mean_curvature(ctx.V, ctx.F)[roi.ctx_ids]
        img = render_roi(roi, H, s.render)
        img.stage = stage
        Vr = deform_roi(roi, img, source, rec, s, fair_iters=iters)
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
    Vr = dfm.smooth_band(Vr, roi.F, np.flatnonzero(is_free & near), iters=s.band_smooth_iters)
    rec.update(deformed=True, rings=roi.rings, roi_faces=int(len(roi.F)),
               max_move=float(np.linalg.norm(Vr[roi.free] - roi.V[roi.free], axis=1).max()))
    V = ctx.V.copy()
    V[roi.ctx_ids[roi.free]] = Vr[roi.free]
    return V


def transfer_displacement(Vc, Fc, D, points):
    """The displacement ``D`` ``(n,3)`` (per vertex of the triangles ``(Vc, Fc)``) interpolated at
    ``points`` ``(k,3)``: barycentric on the closest triangle. ``(k,3)``."""
    import trimesh

    if len(Fc) == 0 or len(points) == 0 or not np.any(D):
        return np.zeros((len(points), 3))
    m = trimesh.Trimesh(Vc, Fc, process=False)
    q, _, tri = trimesh.proximity.closest_point(m, points)
    bary = np.clip(trimesh.triangles.points_to_barycentric(Vc[Fc[tri]], q), 0.0, 1.0)
    bary /= bary.sum(1, keepdims=True)
    return np.einsum("kj,kjc->kc", bary, D[Fc[tri]])


def carry_coarse(coarse: HoleContext, Vk, fine: HoleContext):
    """The fine context's positions plus the coarse pass's displacement ``Vk - coarse.V``
    (module notes): ``(k,3)``."""
    D = np.asarray(Vk, np.float64) - coarse.V
    V = fine.V.copy()
    V[fine.free] += transfer_displacement(coarse.V, coarse.F[coarse.hole_faces], D, V[fine.free])
    return V


def repair_hole(fine: HoleContext, coarse: HoleContext | None, source, rec: dict,
                s: RepairSettings):
    """One hole's repair on its contexts: the coarse pass (when ``coarse`` is given) deformed and
    carried over to the fine fill, then the fine pass. Returns the fine context's new positions of
    its ``free`` vertices ``(k,3)``, or None (``rec["reason"]`` says why)."""
    V = fine.V
    if coarse is not None:
        crec = {"deformed": False}
        Vk = deform_hole(coarse, source, crec, s, stage="coarse")
        rec["coarse"] = {k: crec[k] for k in ("deformed", "reason", "gate", "iterations")
                         if k in crec}
        if Vk is not None:
            V = carry_coarse(coarse, Vk, fine)
    start = HoleContext(**{**fine.__dict__, "V": V})
    out = deform_hole(start, source, rec, s, stage="fine")
    if out is None:
        return None if V is fine.V else V[fine.free]      # the carried coarse pass, if any
    return out[fine.free]


def repair_hole_task(task, *, shared):
    """:func:`repair_hole` as an item of :func:`srcurvann.core.executor.map_items`: ``task =
    (fine, coarse, rec)``, ``shared = (source, settings)``; returns ``(positions or None, rec,
    seconds)`` (the seconds apart from the record, which must stay the same bytes run to run)."""
    import time

    fine, coarse, rec = task
    source, s = shared
    t0 = time.perf_counter()
    pos = repair_hole(fine, coarse, source, rec, s)
    return pos, rec, time.perf_counter() - t0

"""SR-CurvANN repair of one mesh: coarse fill, curvature image per hole, inpainting, deformation.

Per mesh (paper, "Mesh repair"):

1. normalize (bounding-box center and diagonal, as the training meshes were), find the boundary
   loops and coarse-fill every hole (:func:`fill.liepa_fill`);
2. per hole, the region of interest: the new faces plus rings of original faces, grown until the
   original part's area is ``context`` times the hole's (at most ``max_rings`` rings, at least
   one), shrunk again if the union is not a topological disk;
3. the ROI is parametrized and rendered exactly as the patches stage does (mean curvature of the
   current filled mesh, same colormap and image size); the hole mask is every face touching a new
   vertex or the hole's boundary loop (the loop's curvature is biased by the coarse fill, so it is
   inpainted too);
4. the image source completes the image (an RGB rainbow image, or for scalar sources the
   float colormap parameter ``t`` itself, which skips the 8-bit round trip); the curvature at
   each new and loop vertex is decoded from it at the vertex's image position (colors decoded
   per pixel to ``t``, then bilinearly interpolated). ``target`` says how that becomes the
   deformation's target: ``absolute`` (default) takes the decoded value itself (the paper's
   reading); ``residual`` adds to the current curvature the *change* the source made, decoded
   image minus decoded rendering at the same position, so the rendering's own errors (pixel
   sampling, quantization) cancel and a source that changes nothing (the ``identity``) moves
   nothing;
5. deformation (:mod:`deform`, ``deform = paper | fairing``) moves the new vertices only; then
   the band of new vertices next to the original surface is smoothed;
6. coordinates go back to the input frame, and the original vertices are copied from the input
   exactly, so they never move.

Coarse to fine (``coarse_density``) carries the coarse pass over as a *displacement*: the deformed
minus the undeformed coarse fill, interpolated at the fine fill's new vertices (closest point on
the coarse fill, barycentric) and added to Liepa's fine fill (:func:`transfer`), so a coarse pass
that changes nothing leaves the fine pass starting from Liepa's fine fill.

A hole that cannot be handled (the ROI is no disk even with one ring, the loop is not simple, or
it has more than ``max_hole_fraction`` of the mesh's vertices on its boundary) keeps its coarse
fill and is reported in ``warnings``.

An *image source* gives the completed image of a ROI: :class:`ImageInpainting` wraps any
:class:`srcurvann.inpaint.Inpainter` (``identity`` among them, the neutral element: its target is
the fill's own curvature); :class:`Oracle` renders the ground truth instead (for the benchmark's
ceiling).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from srcurvann.dataset.clean import normalize
from srcurvann.images.colormap import color_to_t, unsquash
from srcurvann.images.curvature import mean_curvature
from srcurvann.images.parametrize import parametrize
from srcurvann.images.render import render_curvature
from srcurvann.images.segment import why_not_disk
from srcurvann.mesh import topology as topo
from srcurvann.repair import deform as dfm
from srcurvann.repair.fill import liepa_fill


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

    def __call__(self, img: RoiImage):
        if getattr(self.inpainter, "scalar", False) and img.t is not None:
            return self.inpainter.complete_t(img.t, img.mask, img.valid)
        return self.inpainter(img.rgb, img.mask, img.valid)


def hole_roi(F, n_original: int, hole: dict, *, V, context: float, max_rings: int,
             m_original: int):
    """The region of interest of one filled hole (see module notes), or ``(None, reason)``."""
    nf = len(F)
    hole_faces = np.asarray(hole["faces"], dtype=np.int64)
    area = topo.face_areas(V, F)
    hole_area = float(area[hole_faces].sum())
    A = _face_vertex_incidence(F, len(V))
    sel = np.zeros(nf, dtype=bool)
    sel[hole_faces] = True
    levels = [sel.copy()]
    for _ in range(max_rings):
        verts = (A @ sel.astype(np.float64)) > 0
        sel = (A.T @ verts.astype(np.float64)) > 0
        levels.append(sel.copy())
        if float(area[sel].sum()) - hole_area >= context * hole_area:
            break
    why = "no ring"
    for rings in range(len(levels) - 1, 0, -1):
        faces = np.flatnonzero(levels[rings])
        Vs, Fs, vid = topo.remove_unreferenced(V, F[faces])
        why = why_not_disk(Fs)
        if why is None:
            g2l = np.full(len(V), -1, dtype=np.int64)
            g2l[vid] = np.arange(len(vid))
            free = g2l[np.asarray(hole["vertices"], dtype=np.int64)]
            loop_v = np.unique(np.concatenate([np.asarray(lp) for lp in hole["loops"]])) \
                if hole["loops"] else np.zeros(0, np.int64)
            ring = g2l[loop_v]
            outer = topo.boundary_loops(Fs)[0]
            start = int(outer[np.argmin(vid[outer])])
            return ROI(faces, vid, Vs, Fs, free[free >= 0], ring[ring >= 0], start, rings,
                       m_original=m_original, loops=hole["loops"]), None
    return None, f"region of interest is not a disk ({why})"


def _face_vertex_incidence(F, n):
    import scipy.sparse as sp

    m = len(F)
    return sp.csr_matrix((np.ones(3 * m), (F.reshape(-1), np.repeat(np.arange(m), 3))), shape=(n, m))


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
    holes: list
    warnings: list
    seconds: dict


def repair_mesh(V, F, source=None, *, deform: str = "fairing", image_size: int = 128,
                margin: int = 4, param: str = "harmonic", transform: str = "arctan",
                scale: float = 8.0, context: float = 1.0, max_rings: int = 8,
                color_threshold: float = 30.0, max_iters: int = 20, step: float = 1.0,
                fair_iters: int = 4, damping: float = 0.1, normal_only: bool = True,
                band_smooth_iters: int = 1, max_hole_fraction: float = 0.25,
                coarse_density: float | None = None, target: str = "absolute") -> RepairResult:
    """Repair every hole of ``(V, F)`` (see module notes).

    Parameters
    ----------
    source : image source or None
        ``None`` gives the coarse (Liepa) fill only.
    deform : {"fairing", "paper"}
    coarse_density : float, optional
        Coarse to fine: fill with this CGAL density first (coarser than the default sqrt(2)),
        render, inpaint and deform that coarse fill, carry its displacement over to the fine fill
        (:func:`transfer`), then render, inpaint and deform the fine fill. ``None``: fine only.
    target : {"residual", "absolute"}
        How the decoded image becomes the target curvature (module notes, step 4).

    Returns
    -------
    RepairResult, in the input's frame; ``V[:n_original]`` equals the input exactly.
    """
    if deform not in ("fairing", "paper"):
        raise ValueError(f"unknown deformation '{deform}' (expected paper or fairing)")
    if target not in TARGETS:
        raise ValueError(f"unknown curvature target '{target}' (expected one of {TARGETS})")
    V0 = np.asarray(V, dtype=np.float64)
    F0 = np.asarray(F, dtype=np.int64)
    t0 = time.perf_counter()
    Vn, center, s = normalize(V0)
    if hasattr(source, "set_frame"):
        source.set_frame(center, s)
    fill = liepa_fill(Vn, F0)
    t_fill = time.perf_counter() - t0
    warnings = list(fill.warnings)
    report = []
    n = len(V0)
    dkw = dict(deform=deform, image_size=image_size, margin=margin, param=param,
               transform=transform, scale=scale, context=context, max_rings=max_rings,
               color_threshold=color_threshold, max_iters=max_iters, step=step,
               fair_iters=fair_iters, damping=damping, normal_only=normal_only,
               band_smooth_iters=band_smooth_iters, max_hole_fraction=max_hole_fraction,
               target=target)
    Vc = fill.V.copy()
    if source is not None and coarse_density is not None and len(fill.holes):
        coarse = liepa_fill(Vn, F0, density=coarse_density)
        Vk, _, _ = _deform_holes(coarse, coarse.V.copy(), source, n, **dkw)
        Vc = transfer(coarse, Vk, fill)
    if source is not None:
        Vc, report, more = _deform_holes(fill, Vc, source, n, **dkw)
        warnings += more
    out = Vc / s + center
    out[:n] = V0                                  # the original vertices, exactly
    return RepairResult(out, fill.F, n, report, warnings,
                        {"fill": t_fill, "total": time.perf_counter() - t0})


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
    ``H``: the fill's per-vertex mean curvature, when the caller already has it."""
    H = mean_curvature(Vc, F) if H is None else H
    return render_roi(roi, H[roi.vid], image_size=image_size, margin=margin, param=param,
                      transform=transform, scale=scale)


def _deform_roi(roi, Vc, F, source, rec, *, deform, image_size, margin, param, transform, scale,
                color_threshold, max_iters, step, fair_iters, damping, normal_only, target):
    """Render, inpaint and deform one region of interest; returns its new local positions."""
    img = roi_image(roi, Vc, F, image_size=image_size, margin=margin, param=param,
                    transform=transform, scale=scale)
    done = source(img)
    rows = np.concatenate([roi.free, roi.ring])
    Hs = target_curvature(done, img, target=target, transform=transform, scale=scale)
    if deform == "fairing":
        rec["iterations"] = fair_iters
        return dfm.fair_to_curvature(roi.V, roi.F, roi.free, rows, Hs[rows], iters=fair_iters,
                                     damping=damping, normal_only=normal_only,
                                     residual=target == "residual")
    Vr, its, counts = dfm.paper_deform(roi.V, roi.F, roi.free, Hs[roi.free], transform=transform,
                                       scale=scale, color_threshold=color_threshold,
                                       max_iters=max_iters, step=step)
    rec["iterations"], rec["controls"] = its, counts
    return Vr


def hole_rois(fill, Vc, n, *, context, max_rings, max_hole_fraction):
    """Every hole of ``fill`` with its region of interest on the positions ``Vc``: yields
    ``(record, roi)`` with ``roi`` None and ``record["reason"]`` set for a hole that keeps its
    coarse fill (several loops, too large, nothing to move, no disk). Lazy: each ROI is cut from
    ``Vc`` as it is when reached, so a caller that deforms ``Vc`` in place between holes (the
    repair) gives the next hole the updated positions."""
    for hi, hole in enumerate(fill.holes):
        rec = {"hole": hi, "new_vertices": int(len(hole["vertices"])),
               "new_faces": int(len(hole["faces"])), "deformed": False}
        n_b = sum(len(lp) for lp in hole["loops"])
        if len(hole["loops"]) != 1:
            rec["reason"] = f"{len(hole['loops'])} boundary loops"
        elif n_b > max_hole_fraction * n:
            rec["reason"] = (f"{n_b} boundary vertices, more than repair.max_hole_fraction="
                             f"{max_hole_fraction} of {n}")
        elif len(hole["vertices"]) == 0:
            rec["reason"] = "no new vertex to move"
        if "reason" in rec:
            yield rec, None
            continue
        roi, why = hole_roi(fill.F, n, hole, V=Vc, context=context, max_rings=max_rings,
                            m_original=fill.m_original)
        if roi is None:
            rec["reason"] = why
            yield rec, None
            continue
        roi.V = Vc[roi.vid]
        yield rec, roi


def _deform_holes(fill, Vc, source, n, *, deform, image_size, margin, param, transform, scale,
                  context, max_rings, color_threshold, max_iters, step, fair_iters, damping,
                  normal_only, band_smooth_iters, max_hole_fraction, target):
    """Render, inpaint and deform every hole of ``fill`` starting from positions ``Vc``;
    returns ``(Vc, per-hole records, warnings)``."""
    Vc = Vc.copy()
    report, warnings = [], []
    for rec, roi in hole_rois(fill, Vc, n, context=context, max_rings=max_rings,
                              max_hole_fraction=max_hole_fraction):
        hi = rec["hole"]
        if roi is None:
            warnings.append(f"hole {hi}: coarse fill only: {rec['reason']}")
            report.append(rec)
            continue
        try:
            Vr = _deform_roi(roi, Vc, fill.F, source, rec, deform=deform, image_size=image_size,
                             margin=margin, param=param, transform=transform, scale=scale,
                             color_threshold=color_threshold, max_iters=max_iters, step=step,
                             fair_iters=fair_iters, damping=damping, normal_only=normal_only,
                             target=target)
        except (ValueError, np.linalg.LinAlgError, RuntimeError) as exc:
            rec["reason"] = f"{type(exc).__name__}: {exc}; kept the coarse fill"
            warnings.append(f"hole {hi}: {rec['reason']}")
            report.append(rec)
            continue
        hole_size = float(np.ptp(roi.V, 0).max())
        moved = np.linalg.norm(Vr[roi.free] - roi.V[roi.free], axis=1)
        if not np.isfinite(Vr).all() or moved.max() > hole_size:
            rec["reason"] = (f"deformation diverged (moved {moved.max():.3g}, region size "
                             f"{hole_size:.3g}); kept the coarse fill")
            warnings.append(f"hole {hi}: {rec['reason']}")
            report.append(rec)
            continue
        is_free = np.zeros(len(roi.V), dtype=bool)
        is_free[roi.free] = True
        A = topo.vertex_adjacency(roi.F, len(roi.V))
        near = (A @ (~is_free).astype(np.float64)) > 0
        Vr = dfm.smooth_band(Vr, roi.F, np.flatnonzero(is_free & near), iters=band_smooth_iters)
        Vc[roi.vid[roi.free]] = Vr[roi.free]
        rec.update(deformed=True, rings=roi.rings, roi_faces=int(len(roi.F)),
                   max_move=float(np.linalg.norm(Vr[roi.free] - roi.V[roi.free], axis=1).max()))
        report.append(rec)
    return Vc, report, warnings


def transfer(coarse, Vk, fine):
    """Initial positions for the fine fill's new vertices: Liepa's fine fill plus the coarse
    pass's displacement ``Vk - coarse.V``, interpolated at each fine new vertex by its
    barycentric coordinates on the closest undeformed coarse new face (the displacement is zero
    on the original vertices, so it fades to zero at the hole's boundary). A coarse pass that
    moved nothing returns the fine fill unchanged."""
    import trimesh

    V = fine.V.copy()
    if len(coarse.new_faces) == 0 or len(fine.new_vertices) == 0:
        return V
    D = np.asarray(Vk, np.float64) - coarse.V
    D[:coarse.n_original] = 0.0
    if not D.any():
        return V
    Fc = coarse.F[coarse.new_faces]
    m = trimesh.Trimesh(coarse.V, Fc, process=False)
    q, _, tri = trimesh.proximity.closest_point(m, V[fine.new_vertices])
    bary = np.clip(trimesh.triangles.points_to_barycentric(coarse.V[Fc[tri]], q), 0.0, 1.0)
    bary /= bary.sum(1, keepdims=True)
    V[fine.new_vertices] += np.einsum("kj,kjc->kc", bary, D[Fc[tri]])
    return V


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

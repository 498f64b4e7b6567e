"""Image sources: what completes a ROI's image in a repair.

Every source satisfies :class:`ImageSource`. :class:`ImageInpainting` wraps any
:class:`srcurvann.inpaint.Inpainter` (``identity`` among them, the neutral element: its target is
the fill's own curvature); :class:`Scaled` scales another source's correction, :class:`Confident`
keeps it where the network is sure of it, :class:`RangeClipped` keeps its completion
within the curvature seen around the hole; :class:`Oracle`
renders the ground truth instead (the benchmark's ceiling), and :class:`OffsetOracle` the
truth's signed offset along the fill's normals (the ceiling of a second target, ``field =
"offset"``: the repair moves the new vertices by the offset instead of fitting a curvature);
:class:`LearnedOffset` is a network's prediction of that offset.

A source's ``field`` says what its image holds: ``"curvature"`` (the default, every source but
one of offsets) or ``"offset"``.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from srcurvann.images.colormap import color_to_t
from srcurvann.images.curvature import mean_curvature, vertex_normals
from srcurvann.images.parametrize import parametrize
from srcurvann.images.render import render_curvature
from srcurvann.images.segment import why_not_disk
from srcurvann.mesh import topology as topo
from srcurvann.roi.holes import point_diameter
from srcurvann.roi.image import RenderSettings, RoiImage, roi_radius, scale_free_t


@runtime_checkable
class ImageSource(Protocol):
    """What a repair needs of an image source.

    ``source(img)`` returns the completed image of a :class:`~srcurvann.roi.image.RoiImage`: RGB
    ``(H, W, 3)`` uint8 or a ``t`` image ``(H, W)`` float. ``set_frame(center, s)`` tells it the
    repair's normalized frame (``(V - center) * s``), before any call. ``probe_ok``: the probe
    gate may judge it (False for the identity, which has nothing to gate, and for sources that
    read the ground truth). ``last``: the gate record of its last call, or None. ``render``: the
    render contract of the model behind it (:func:`check_render`), None for none.
    """
    name: str
    probe_ok: bool
    last: dict | None
    render: dict | None

    def set_frame(self, center, s) -> None: ...

    def __call__(self, img: RoiImage) -> np.ndarray: ...


SECTION = {"image_size": "patches", "margin": "patches", "param": "patches",
           "transform": "curvature", "scale": "curvature"}


def render_mismatches(contract: dict, render: RenderSettings) -> list:
    """Each key of a model file's render ``contract`` that ``render`` sets otherwise, as
    ``"section.key=params' value (the model's: value)"``."""
    return [f"{SECTION[k]}.{k}={getattr(render, k)!r} (the model's: {v!r})"
            for k, v in contract.items() if getattr(render, k) != v]


def check_render(source, render: RenderSettings) -> None:
    """Refuse a repair that would show ``source``'s model images rendered otherwise than its
    training images were: a ``ValueError`` naming the model file and each key that differs (the
    params', then the model's). Sources without a contract pass."""
    contract = getattr(source, "render", None)
    if contract is None:
        return
    bad = render_mismatches(contract, render)
    if bad:
        where = getattr(source, "source_file", None) or source.name
        raise ValueError(f"{where}: the model was trained on images rendered otherwise than these "
                         f"settings render: {', '.join(bad)}; set them to the model's values "
                         f"(--set KEY=VALUE) or use a model trained with them")


class ImageInpainting:
    """An :class:`~srcurvann.inpaint.Inpainter` on the ROI's image: scalar inpainters get the
    rendered ``t`` image and return ``t``, the others RGB. The inpainter chooses who serves the
    hole by its size (:meth:`~srcurvann.inpaint.Inpainter.for_hole`; the frame's diagonal is 1)."""

    def __init__(self, inpainter):
        self.inpainter = inpainter
        self.scale = None             # the last call's predicted Laplace scale (H, W), or None
        self.name = inpainter.name
        self.probe_ok = self.name != "identity"
        self.last = None
        self.render, self.source_file = inpainter.render, inpainter.source_file

    def set_frame(self, center, s) -> None:
        pass

    def __call__(self, img: RoiImage):
        roi, inp = img.roi, self.inpainter
        if inp.routes:
            inp = inp.for_hole(sum(len(lp) for lp in roi.loops), point_diameter(roi.V[roi.ring]))
        self.scale = None
        if inp.scalar and img.t is not None:
            out = inp.complete_t(img.t, img.mask, img.valid)
            if inp.last_scale is not None:
                self.scale = np.asarray(inp.last_scale)[0]
        else:
            out = inp(img.rgb, img.mask, img.valid)
        self.last = inp.last[0] if inp.last else None
        return out


class LearnedOffset:
    """A network's offset of the truth along the fill's normals (``field = "offset"``), the
    learned counterpart of :class:`OffsetOracle`: the network reads the ROI's scale-free
    curvature (:func:`~srcurvann.roi.image.scale_free_t`) and predicts the offset over the ROI's
    length ``R`` (:func:`~srcurvann.roi.image.roi_radius`); the image returned is that times
    ``R``, in the repair's normalized units, zero outside the hole (an original vertex never
    moves). ``inpainter``: a network with ``field == "offset"``. A network with a scale head
    leaves :attr:`scale`, its predicted Laplace scale times ``R`` (what :class:`Confident` reads),
    else None."""

    field = "offset"
    probe_ok = False                  # the probes judge curvature images
    last = None

    def __init__(self, inpainter, render: RenderSettings):
        if getattr(inpainter, "field", "curvature") != "offset":
            raise ValueError(f"{inpainter.name}: predicts curvature, not offsets")
        self.inpainter, self.settings = inpainter, render
        self.scale = None
        self.name = f"{inpainter.name}~offset"
        self.render, self.source_file = inpainter.render, inpainter.source_file

    def set_frame(self, center, s) -> None:
        pass

    def __call__(self, img: RoiImage):
        R = roi_radius(img.roi)
        x = scale_free_t(img.t, R, self.settings)
        hole = img.mask & img.valid
        pred = self.inpainter.complete_field(x, hole, img.valid)
        b = getattr(self.inpainter, "last_scale", None)
        self.scale = None if b is None else np.asarray(b, np.float64) * R
        return np.where(hole, np.asarray(pred, np.float64) * R, 0.0)


def completion_as_t(out, img: RoiImage, field: str = "curvature"):
    """A source's completion ``out`` and the identity's answer as float images ``(H, W)``: for
    curvature the rendering's ``t`` (an RGB completion is decoded, against the decoded
    rendering), for offsets the offset 0."""
    out = np.asarray(out)
    if field == "offset":
        out = np.asarray(out, np.float64)
        return out, np.zeros_like(out)
    if out.ndim == 3:
        return color_to_t(out), color_to_t(img.rgb)
    return np.asarray(out, np.float64), img.t


class Wrapped:
    """What a source that transforms another ``source``'s completion shares with it: the frame,
    the probe gate's eligibility, the render contract, the model file and the ``field``; ``last``
    is the inner source's record of its last call. ``tag`` is appended to the inner source's
    name."""

    def __init__(self, source: ImageSource, tag: str):
        self.source = source
        self.name = f"{source.name}{tag}"
        self.field = getattr(source, "field", "curvature")
        self.probe_ok = source.probe_ok
        self.last = None
        self.render = source.render
        self.source_file = getattr(source, "source_file", None)

    def set_frame(self, center, s) -> None:
        self.source.set_frame(center, s)


class Scaled(Wrapped):
    """``source``'s correction scaled by ``gain``: ``t + gain (p - t)``, with ``p`` the source's
    completion and ``t`` the rendering (an RGB completion is decoded to ``t`` first, against the
    decoded rendering). ``gain = 0`` is the identity and never calls the source; ``gain = 1``
    returns the source's own image. A source of offsets has the identity's offset 0: its offset
    is scaled, ``gain p``."""

    def __init__(self, source: ImageSource, gain: float):
        self.gain = float(gain)
        super().__init__(source, f"x{self.gain:g}")

    def __call__(self, img: RoiImage):
        if self.gain == 0.0:
            if self.field == "offset":
                return np.zeros(img.mask.shape)
            return img.t if img.t is not None else img.rgb
        out = self.source(img)
        self.last = self.source.last
        if self.gain == 1.0:
            return out
        out, ref = completion_as_t(out, img, self.field)
        return ref + self.gain * (out - ref)


class Confident(Wrapped):
    """``source``'s correction kept where the network is sure of it and shrunk to the identity
    where it is not, pixel by pixel: ``t + w (p - t)`` with

        w = r^2 / (r^2 + k 2 b^2),   r = p - t,

    ``b`` the source's predicted Laplace scale at the pixel (its expected absolute error;
    ``2 b^2`` its variance) and ``k`` the ``shrink``. This is the Wiener (empirical Bayes)
    shrinkage of a noisy estimate toward zero: a correction well above its own noise is kept,
    one within it goes, and where the network is unsure the fit falls back to the fill's own
    curvature, which is the identity (Liepa's answer, faired). ``gate`` g is a per-hole choice at
    no cost: a hole whose correction is below g times its predicted error, ``sqrt(mean r^2 /
    mean 2 b^2)`` over the hole's pixels, keeps the identity whole. The record of the last call
    (:attr:`last`) gives the hole's ``snr`` and its mean ``weight``.

    A source of offsets is shrunk toward the identity's offset, 0 (``t`` above is 0:
    :func:`completion_as_t`). A source without a scale (no scale head, one member) is passed through unchanged."""

    def __init__(self, source: ImageSource, shrink: float, gate: float = 0.0):
        if not (0 <= shrink < float("inf") and 0 <= gate < float("inf")):   # NaN fails too
            raise ValueError(f"confidence shrink and gate must be 0 or more (got {shrink}, {gate})")
        self.shrink, self.gate = float(shrink), float(gate)
        super().__init__(source, f"~conf{self.shrink:g}" + (f"g{self.gate:g}" if gate else ""))

    def __call__(self, img: RoiImage):
        out = self.source(img)
        self.last = self.source.last
        b = getattr(self.source, "scale", None)
        if b is None:
            return out
        out, ref = completion_as_t(out, img, self.field)
        hole = img.mask & img.valid
        if not hole.any():
            return out
        r = out - ref
        var = 2.0 * np.asarray(b, np.float64) ** 2
        snr = float(np.sqrt((r[hole] ** 2).mean() / max(var[hole].mean(), 1e-12)))
        w = np.ones_like(r)
        if self.shrink > 0:
            w = r * r / np.maximum(r * r + self.shrink * var, 1e-12)
        if snr < self.gate:
            w[:] = 0.0
        self.last = {**(self.last or {}), "snr": round(snr, 4),
                     "weight": round(float(w[hole].mean()), 4)}
        return np.where(hole, ref + w * r, out)


class RangeClipped(Wrapped):
    """``source``'s completion of the hole's pixels clipped to the range of the rendering's known
    pixels around it: between their ``q`` and ``1 - q`` quantiles (``q = 0``: their minimum and
    maximum).

    Why: a small hole rarely holds a curvature that appears nowhere on the surface around it, and
    a prior that hallucinates a ridge into the flat side of a box or the even curvature of a ball
    does it with values outside that range. A ridge that crosses the hole enters and leaves it
    through the known pixels, so its values are inside the range and are kept. Pixels outside the
    hole, and images without known pixels, are returned as the source gives them (an RGB
    completion decoded to ``t`` first)."""

    def __init__(self, source: ImageSource, q: float):
        if not 0.0 <= q < 0.5:                                         # NaN fails too
            raise ValueError(f"the clip quantile must be in [0, 0.5) (got {q})")
        self.q = float(q)
        super().__init__(source, f"~clip{self.q:g}")

    def __call__(self, img: RoiImage):
        out, ref = completion_as_t(self.source(img), img)
        self.last = self.source.last
        known = img.valid & ~img.mask
        if not known.any():
            return out
        lo, hi = np.quantile(ref[known], [self.q, 1.0 - self.q])
        hole = img.mask & img.valid
        return np.where(hole, np.clip(out, lo, hi), out)


def _truth_roi(roi, kept, Fg, removed, n_gt):
    """The ground-truth faces of a repaired ROI: its original faces in ground-truth ids, plus
    the truth's removed faces of this hole (those connected to the hole's loop)."""
    F_roi_global = roi.vid[roi.F]
    orig = roi.faces < roi.m_original        # new faces may join three original vertices
    gt_faces_orig = kept[F_roi_global[orig]]                       # GT ids
    loop_gt = kept[np.unique(np.concatenate([np.asarray(lp) for lp in roi.loops]))]
    on_loop = np.zeros(n_gt, dtype=bool)
    on_loop[loop_gt] = True
    rem = Fg[removed]
    _, comp = topo.face_components(rem)
    touching = np.unique(comp[on_loop[rem].any(1)])
    return np.concatenate([gt_faces_orig, rem[np.isin(comp, touching)]])


class Oracle:
    """The ground truth's curvature rendered over a repaired ROI, as a ``t`` image (no 8-bit
    quantization: the ceiling of any source).

    The ground-truth ROI is the same original faces plus the ground truth's own faces in the
    hole; it shares the repaired ROI's outer boundary, so parametrizing it with the same boundary
    map (same start vertex) puts the true surface where the network's prediction would go.

    Parameters
    ----------
    Vg, Fg : (N,3) float, (M,3) int: the ground truth, in the perforated mesh's frame
    kept : (n,) int array, ground-truth id of every perforated vertex
    removed_faces : ground-truth ids of the faces the perforation removed
    render : RenderSettings
    """

    name = "oracle"
    probe_ok = False                  # it reads the ground truth of the real holes only
    last = None
    render = None                     # it renders with the settings it is given

    def __init__(self, Vg, Fg, kept, removed_faces, render: RenderSettings):
        self.Vg_in, self.Fg = np.asarray(Vg, np.float64), np.asarray(Fg, np.int64)
        self.set_frame(np.zeros(3), 1.0)
        self.kept = np.asarray(kept, np.int64)
        self.removed = np.asarray(removed_faces, np.int64)
        self.settings = render
        self.n = len(self.kept)

    @classmethod
    def from_record(cls, Vg, Fg, rec: dict, render: RenderSettings) -> "Oracle":
        """From a perforation record (``removed_vertices``, ``removed_faces``)."""
        kept = np.setdiff1d(np.arange(len(Vg)), np.asarray(rec["removed_vertices"], np.int64))
        return cls(Vg, Fg, kept, rec["removed_faces"], render)

    def set_frame(self, center, s) -> None:
        """Use the repair's normalized frame (``(V - center) * s``) and its curvature units."""
        self.Vg = (self.Vg_in - center) * s
        self.Hg = mean_curvature(self.Vg, self.Fg)

    def __call__(self, img: RoiImage):
        roi = img.roi
        Fg_roi = _truth_roi(roi, self.kept, self.Fg, self.removed, len(self.Vg))
        Vs, Fs, vid = topo.remove_unreferenced(self.Vg, Fg_roi)
        start_gt = self.kept[roi.vid[roi.start]]
        loc = np.flatnonzero(vid == start_gt)
        if why_not_disk(Fs) is not None or len(loc) == 0:
            return img.t                                             # nothing better to offer
        r = self.settings
        p = parametrize(Vs, Fs, method=r.param, size=r.image_size, margin=r.margin,
                        boundary_start=int(loc[0]))
        out = render_curvature(p.uv, Fs, self.Hg[vid], r.image_size, transform=r.transform,
                               scale=r.scale)
        return np.where(img.mask & (out.valid > 0), out.t, img.t)


class OffsetOracle(Oracle):
    """The truth's signed offset along the repaired ROI's vertex normals, as a float image over
    the ROI's own disk map (``field = "offset"``; normalized-frame units): the ceiling of a
    second target that is not bound by the curvature fit.

    Each new vertex's offset is the signed distance along its normal to the truth's surface of
    this hole (the nearest hit of the line through it, either way; where the line misses, the
    normal component of the way to the closest point), the original vertices' is 0, and the
    values are rasterized over the ROI's triangles at their image positions, so the repair
    decodes them as it decodes a curvature image (bilinear at each vertex)."""

    name = "offset_oracle"
    field = "offset"

    def __call__(self, img: RoiImage):
        import trimesh

        from srcurvann.images.raster import rasterize

        roi = img.roi
        Fg_roi = _truth_roi(roi, self.kept, self.Fg, self.removed, len(self.Vg))
        truth = trimesh.Trimesh(self.Vg, Fg_roi, process=False)
        N = vertex_normals(roi.V, roi.F)
        P, Nf = roi.V[roi.free], N[roi.free]
        off = np.zeros(len(roi.V))
        q, _, _ = trimesh.proximity.closest_point(truth, P)
        along = np.einsum("ij,ij->i", q - P, Nf)                    # the miss's fallback
        best = np.full(len(P), np.inf)
        for sign in (1.0, -1.0):
            loc, ray, _ = truth.ray.intersects_location(P, sign * Nf, multiple_hits=False)
            d = np.linalg.norm(loc - P[ray], axis=1)
            closer = d < best[ray]
            best[ray[closer]] = d[closer]
            along[ray[closer]] = sign * d[closer]
        off[roi.free] = along
        image, _ = rasterize(img.uv, roi.F, off, self.settings.image_size)
        return image

"""A region of interest's curvature image, and how a completed image becomes a target curvature
(the paper's "Mesh repair" steps 4-5).

The ROI is parametrized on the unit disk and rendered exactly as the ``patches`` stage renders
training patches (:class:`RenderSettings`: same image size, margin, parametrization and
colormap): the mean curvature of the current filled mesh, the hole mask every face touching a new
vertex or the hole's loop (the loop's curvature is biased by the coarse fill, so it is inpainted
too). A completed image (RGB rainbow, or the float colormap parameter ``t`` of a scalar source,
which skips the 8-bit round trip) is decoded at each vertex's image position: colors to ``t`` per
pixel, then bilinear interpolation, then the colormap's inverse.

``target``: ``absolute`` takes the decoded value (the paper's reading); ``residual`` adds to the
current curvature the *change* the source made (decoded image minus decoded rendering at the same
position), so the rendering's own sampling and quantization errors cancel and a source that
changes nothing moves nothing.

**Offsets, scale-free.** A network that predicts the truth's offset along the fill's normals
(a second target beside the curvature) reads and writes in the ROI's own length ``R``
(:func:`roi_radius`): its input is the curvature times ``R`` (:func:`scale_free_t`) and its output
the offset over ``R``. Both are unchanged when the mesh is scaled, as the image is, so one network
serves holes of every size without being told their size.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srcurvann.images.colormap import color_to_t, unsquash
from srcurvann.images.curvature import mean_curvature
from srcurvann.images.parametrize import parametrize
from srcurvann.images.render import render_curvature

TARGETS = ("residual", "absolute")
OFFSET_CURV_SCALE = 1.0       # the arctan squash scale of the scale-free curvature H R


@dataclass(frozen=True)
class RenderSettings:
    """How a ROI becomes an image: ``patches.{image_size, margin, param}`` and
    ``curvature.{transform, scale}``, the values the training images were made with."""
    image_size: int
    margin: int
    param: str
    transform: str
    scale: float

    @classmethod
    def from_config(cls, cfg) -> "RenderSettings":
        """From a loaded params object (:func:`srcurvann.core.config.load_params`)."""
        return cls(image_size=int(cfg.patches.image_size), margin=int(cfg.patches.margin),
                   param=str(cfg.patches.param), transform=str(cfg.curvature.transform),
                   scale=float(cfg.curvature.scale))


@dataclass
class RoiImage:
    """A rendered ROI: what an image source is shown."""
    rgb: np.ndarray            # (H, W, 3) uint8 rainbow image
    mask: np.ndarray           # (H, W) bool, True = to inpaint
    valid: np.ndarray          # (H, W) bool, inside the disk
    uv: np.ndarray             # (n_local, 2) pixel coordinates of the ROI's vertices
    roi: object                # the :class:`~srcurvann.roi.context.ROI`
    t: np.ndarray | None = None    # (H, W) float colormap parameter of the rendering
    stage: str = "fine"        # the repair pass that shows it: "coarse" or "fine"


def render_roi(roi, H_local, render: RenderSettings) -> RoiImage:
    """The image of ``roi`` with per-vertex mean curvature ``H_local`` (module notes)."""
    p = parametrize(roi.V, roi.F, method=render.param, size=render.image_size,
                    margin=render.margin, boundary_start=roi.start)
    r = render_curvature(p.uv, roi.F, H_local, render.image_size, transform=render.transform,
                         scale=render.scale)
    unknown = np.zeros(len(roi.V), dtype=bool)
    unknown[roi.free] = True
    unknown[roi.ring] = True
    hole_faces = np.flatnonzero(unknown[roi.F].any(1))
    gone = np.zeros(len(roi.F) + 1, dtype=bool)
    gone[hole_faces] = True
    return RoiImage(rgb=r.rgb, mask=gone[r.face], valid=r.valid > 0, uv=p.uv, roi=roi, t=r.t)


def roi_image(roi, Vc, render: RenderSettings, H=None) -> RoiImage:
    """The curvature image of one ROI of the current fill positions ``Vc``: exactly what a repair
    shows its image source (the roi_pairs stage renders its inputs with it). ``H``: the fill's
    per-vertex mean curvature when the caller has it; else it is computed on the ROI's context
    alone (the same values: :mod:`srcurvann.roi.context`)."""
    if H is not None:
        H_roi = np.asarray(H)[roi.vid]
    else:
        ctx = roi.ctx
        H_roi = mean_curvature(np.asarray(Vc)[ctx.vid], ctx.F)[roi.ctx_ids]
    return render_roi(roi, H_roi, render)


def sample_curvature(image, uv, render: RenderSettings):
    """Decode a completed image, RGB ``(H, W, 3)`` or ``t`` ``(H, W)``, to curvature at image
    positions ``uv`` ``(k, 2)`` (column, row): ``(k,)``."""
    image = np.asarray(image)
    t = color_to_t(image) if image.ndim == 3 else image
    return -unsquash(sample_field(t, uv), transform=render.transform, scale=render.scale)


def sample_field(image, uv):
    """A float image ``(H, W)`` (an offset source's completion) at image positions ``uv``
    ``(k, 2)`` (column, row), bilinear: ``(k,)``."""
    from scipy.ndimage import map_coordinates

    coords = np.stack([uv[:, 1] - 0.5, uv[:, 0] - 0.5])
    return map_coordinates(np.asarray(image, np.float64), coords, order=1, mode="nearest")


def target_curvature(done, img: RoiImage, render: RenderSettings, *, target: str):
    """Per-vertex target mean curvature ``(n_local,)`` of a ROI from a completed image ``done``
    (RGB or ``t``; module notes)."""
    Hs = sample_curvature(done, img.uv, render)
    if target == "absolute":
        return Hs
    ref = img.rgb if np.asarray(done).ndim == 3 else img.t
    H_roi = mean_curvature(img.roi.V, img.roi.F)
    return H_roi + (Hs - sample_curvature(ref, img.uv, render))


def roi_radius(roi) -> float:
    """The ROI's length ``R``: the radius of a disk of its area, ``sqrt(area / pi)`` (the
    parametrization maps it onto the image's disk)."""
    from srcurvann.mesh.topology import face_areas

    a = face_areas(np.asarray(roi.V, np.float64), np.asarray(roi.F, np.int64))
    return float(np.sqrt(a.sum() / np.pi))


def scale_free_t(t, radius: float, render: RenderSettings):
    """A rendering's ``t`` image ``(H, W)`` as the scale-free curvature an offset network reads:
    the curvature decoded, times ``radius`` (:func:`roi_radius`), squashed by ``arctan`` at
    :data:`OFFSET_CURV_SCALE` (module notes): ``(H, W)`` float in [0, 1]. Exact at the
    vertices; between them the rendering interpolated ``t``, not ``H``, so a scaled copy of the
    mesh reads the same to about 1e-3."""
    from srcurvann.images.colormap import squash

    H = unsquash(np.asarray(t, np.float64), transform=render.transform, scale=render.scale)
    return squash(H * float(radius), transform="arctan", scale=OFFSET_CURV_SCALE)

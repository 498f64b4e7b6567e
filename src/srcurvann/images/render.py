"""A patch's curvature image: per-vertex curvature squashed to ``t``, interpolated over the
triangles (barycentric, :func:`raster.rasterize`), then colored through the rainbow LUT.

Interpolating ``t`` and coloring per pixel (rather than interpolating RGB) keeps every pixel on
the colormap curve, so decoding is exact to one LUT step. Pixels outside the patch are
``BACKGROUND`` (black, which is off the rainbow curve) and 0 in the validity mask (255 inside).
"""
from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np

from srcurvann.core.atomic import write_bytes
from srcurvann.images.colormap import squash, t_to_color
from srcurvann.images.raster import rasterize

BACKGROUND = np.array([0, 0, 0], dtype=np.uint8)


@dataclass
class Rendered:
    rgb: np.ndarray       # (size, size, 3) uint8
    valid: np.ndarray     # (size, size) uint8, 255 inside the patch
    face: np.ndarray      # (size, size) int64, covering face or -1
    t: np.ndarray | None = None   # (size, size) float32 colormap parameter before quantization
                                  # (0.5 outside the patch): the scalar encoding's image


def render_curvature(uv, F, H, size: int, *, transform: str, scale: float) -> Rendered:
    """Render per-vertex mean curvature ``H`` (H > 0 convex) of a parametrized patch."""
    t = squash(-np.asarray(H, dtype=np.float64), transform=transform, scale=scale)
    img, face = rasterize(uv, F, t, size, background=0.5)
    inside = face >= 0
    rgb = np.where(inside[..., None], t_to_color(img), BACKGROUND)
    return Rendered(rgb=rgb.astype(np.uint8), valid=np.where(inside, 255, 0).astype(np.uint8),
                    face=face, t=np.where(inside, np.clip(img, 0, 1), 0.5).astype(np.float32))


def png_bytes(array) -> bytes:
    """Encode a uint8 ``(h,w)`` or ``(h,w,3)`` array as PNG; equal arrays give equal bytes."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(array, dtype=np.uint8)).save(buf, format="PNG",
                                                                     compress_level=6)
    return buf.getvalue()


T_SCALE = 65535.0            # 16-bit t images: t = value / T_SCALE


def t_png_bytes(t) -> bytes:
    """A ``t`` image (floats, clipped to [0, 1]) as a 16-bit gray PNG; equal arrays give equal
    bytes. ``load_image``/PIL read it back as uint16."""
    return png_bytes16(np.rint(np.clip(np.asarray(t, np.float64), 0.0, 1.0) * T_SCALE))


def png_bytes16(array) -> bytes:
    """Encode a ``(h,w)`` array of values in 0..65535 as a 16-bit gray PNG."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(array, dtype=np.uint16)).save(buf, format="PNG",
                                                                      compress_level=6)
    return buf.getvalue()


def save_image(path, array) -> None:
    """Write ``array`` as PNG atomically."""
    write_bytes(path, png_bytes(array))


def load_image(path) -> np.ndarray:
    """Read a PNG as a uint8 array (``(h,w)`` gray or ``(h,w,3)`` RGB)."""
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB" if im.mode in ("RGB", "RGBA", "P") else "L"))

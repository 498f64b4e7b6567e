"""Curvature <-> color: a fixed invertible squash to [0, 1], then a 256-entry rainbow.

Paper, "Curvature images for training": blue for convex, green for flat, red for concave. With
the sign convention of :mod:`srcurvann.images.curvature` (H > 0 convex) the encoded value is
``t = squash(-H)``, so convex maps below 0.5 (blue side) and concave above (red side).

Squash (``curvature.transform``), with ``s = curvature.scale`` in inverse diagonals:

- ``arctan``: ``t = 1/2 + atan(x / s) / pi``, no clipping, finest resolution near flat;
- ``clip``: ``t = (clip(x, -s, s) / s + 1) / 2``, linear, saturating at ``+-s``.

Rainbow: piecewise linear through blue (0,0,255), cyan (0,255,255), green (0,255,0),
yellow (255,255,0) and red (255,0,0) at t = 0, 1/4, 1/2, 3/4, 1; exactly one channel changes on
each piece, so the curve never crosses itself and the inverse is the nearest point on it
(projection onto the four segments), which is also robust to colors an inpainter blends off the
curve. Encoding quantizes to the 256 entries, so a round trip is exact to one entry.
"""
from __future__ import annotations

import numpy as np

TRANSFORMS = ("arctan", "clip")
KNOTS = np.array([[0, 0, 255], [0, 255, 255], [0, 255, 0], [255, 255, 0], [255, 0, 0]],
                 dtype=np.float64)


def _lut():
    t = np.linspace(0.0, 1.0, 256)
    seg = np.minimum((t * 4).astype(int), 3)
    s = t * 4 - seg
    return np.rint(KNOTS[seg] + s[:, None] * (KNOTS[seg + 1] - KNOTS[seg])).astype(np.uint8)


RAINBOW = _lut()  # (256, 3) uint8


def squash(x, *, transform: str, scale: float):
    """Map values to [0, 1] (see module notes)."""
    x = np.asarray(x, dtype=np.float64)
    if transform == "arctan":
        return 0.5 + np.arctan(x / scale) / np.pi
    if transform == "clip":
        return (np.clip(x, -scale, scale) / scale + 1.0) / 2.0
    raise ValueError(f"unknown curvature transform '{transform}' (expected one of {TRANSFORMS})")


def unsquash(t, *, transform: str, scale: float):
    """Inverse of :func:`squash` (``clip`` returns the clipped value)."""
    t = np.clip(np.asarray(t, dtype=np.float64), 0.0, 1.0)
    if transform == "arctan":
        eps = 0.5 / 255.0  # keep the end entries finite: tan(+-pi/2) is infinite
        return scale * np.tan(np.pi * (np.clip(t, eps, 1 - eps) - 0.5))
    if transform == "clip":
        return (2.0 * t - 1.0) * scale
    raise ValueError(f"unknown curvature transform '{transform}' (expected one of {TRANSFORMS})")


def curvature_to_color(H, *, transform: str, scale: float):
    """Mean curvature to rainbow RGB.

    Parameters
    ----------
    H : (...,) float array
        Signed mean curvature (H > 0 convex).

    Returns
    -------
    rgb : (..., 3) uint8 array; convex blue, flat green, concave red.
    """
    return t_to_color(squash(-np.asarray(H, dtype=np.float64), transform=transform, scale=scale))


def t_to_color(t):
    """Colormap parameters ``t`` (clipped to [0, 1]) to rainbow RGB through the 256-entry LUT."""
    return RAINBOW[np.rint(np.clip(t, 0.0, 1.0) * 255).astype(np.int64)]


def color_to_t(rgb):
    """Position ``t`` in [0, 1] of the nearest point on the rainbow curve to each color.

    Parameters
    ----------
    rgb : (..., 3) array of colors in 0..255 (any numeric type)

    Returns
    -------
    t : (...,) float64 array
    """
    p = np.asarray(rgb, dtype=np.float64)
    shape = p.shape[:-1]
    p = p.reshape(-1, 3)
    a, b = KNOTS[:-1], KNOTS[1:]                             # (4, 3) segment ends
    ab = b - a
    s = np.clip(((p[:, None, :] - a) * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)  # (N, 4)
    d = np.sum((p[:, None, :] - (a + s[..., None] * ab)) ** 2, axis=-1)          # (N, 4)
    seg = np.argmin(d, axis=1)
    t = (seg + s[np.arange(len(p)), seg]) / 4.0
    return t.reshape(shape)


def color_to_curvature(rgb, *, transform: str, scale: float):
    """Inverse of :func:`curvature_to_color` (nearest point on the colormap curve)."""
    return -unsquash(color_to_t(rgb), transform=transform, scale=scale)

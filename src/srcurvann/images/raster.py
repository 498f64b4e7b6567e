"""Vectorized triangle rasterization with barycentric interpolation (numpy, no per-pixel loops).

Every triangle is tested against the pixel centers ``(c + 0.5, r + 0.5)`` inside its bounding
box (:func:`srcurvann.viz.triangle_pixels`, which the pictures share); all (triangle, pixel)
candidates are generated at once with ``np.repeat``, so the cost is the sum of the triangles'
box areas. Where triangles overlap (flips or folds in the map) the lowest
face id wins, so the output is deterministic.
"""
from __future__ import annotations

import numpy as np

from srcurvann.viz import triangle_pixels


def rasterize(uv, F, values, size: int, *, background=0.0):
    """Interpolate per-vertex ``values`` over the triangles ``F`` drawn at ``uv``.

    Parameters
    ----------
    uv : (n,2) float array
        Pixel coordinates: column, row (see :mod:`srcurvann.images.parametrize`).
    F : (m,3) int array
    values : (n,) or (n,c) float array
    size : int
        Output is ``size x size``.
    background : float
        Value of pixels no triangle covers.

    Returns
    -------
    image : (size, size) or (size, size, c) float64 array
    face : (size, size) int64 array, the covering face or -1.
    """
    uv = np.asarray(uv, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    if not np.isfinite(uv).all():
        raise ValueError("rasterize: non-finite image coordinates (degenerate parametrization)")
    vals = np.asarray(values, dtype=np.float64)
    flat = vals.ndim == 1
    vals = vals[:, None] if flat else vals
    tri, row, col, lam = triangle_pixels(uv[F], size, size)
    pix = row * size + col
    order = np.lexsort((tri, pix))                               # per pixel, lowest face first
    first = np.r_[True, pix[order][1:] != pix[order][:-1]][: len(order)]
    sel = order[first]
    image = np.full((size * size, vals.shape[1]), float(background))
    image[pix[sel]] = np.einsum("kj,kjc->kc", lam[sel], vals[F[tri[sel]]])
    face = np.full(size * size, -1, dtype=np.int64)
    face[pix[sel]] = tri[sel]
    image = image.reshape(size, size, -1)
    return (image[..., 0] if flat else image), face.reshape(size, size)

"""Vectorized triangle rasterization with barycentric interpolation (numpy, no per-pixel loops).

Every triangle is tested against the pixel centers ``(c + 0.5, r + 0.5)`` inside its bounding
box; all (triangle, pixel) candidates are generated at once with ``np.repeat``, so the cost is the
sum of the triangles' box areas. Where triangles overlap (flips or folds in the map) the lowest
face id wins, so the output is deterministic.
"""
from __future__ import annotations

import numpy as np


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
    T = uv[F]                                                    # (m, 3, 2)
    lo = np.clip(np.floor(T.min(1) - 0.5).astype(np.int64), 0, size - 1)
    hi = np.clip(np.ceil(T.max(1) - 0.5).astype(np.int64), 0, size - 1)
    w = hi[:, 0] - lo[:, 0] + 1
    h = hi[:, 1] - lo[:, 1] + 1
    n = w * h
    tri = np.repeat(np.arange(len(F)), n)                        # (k,) candidate triangles
    k = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)      # index inside each box
    col = lo[tri, 0] + k % w[tri]
    row = lo[tri, 1] + k // w[tri]
    p = np.stack([col + 0.5, row + 0.5], 1)
    a, b, c = T[tri, 0], T[tri, 1], T[tri, 2]
    den = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    ok = np.abs(den) > 1e-300
    den = np.where(ok, den, 1.0)
    l1 = ((p[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (p[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])) / den
    l2 = ((b[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[:, 0] - a[:, 0])) / den
    l0 = 1.0 - l1 - l2
    eps = -1e-9
    inside = ok & (l0 >= eps) & (l1 >= eps) & (l2 >= eps)
    tri, row, col = tri[inside], row[inside], col[inside]
    lam = np.stack([l0[inside], l1[inside], l2[inside]], 1)      # (k', 3)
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

"""Training hole masks on a parametrized patch (paper, "Curvature images for training").

The center is drawn at a uniform random angle and a normally distributed distance from the image
center (``|N(0, center_sigma)|`` in units of half the image side, so holes gather near the
middle, as the paper's Fig. "normal_dist" shows), then snapped to the nearest patch vertex in the
image. From there the selection grows ring by ring over the patch's vertex adjacency until it
holds more than ``fraction`` of the patch's vertices, ``fraction`` drawn uniformly in
``[min_fraction, max_fraction]``; the last ring is cut to the nearest vertices (in the image) so
holes stay round. The paper states only the lower bound (10 %); the upper bound varies hole sizes
toward those the repair stage meets. Every face touching a selected vertex is removed, and the
mask is those faces' pixels: 255 (white) = hole, 0 (black) = surface or outside the patch.

The random stream is the caller's: the patches stage uses ``rng_for(seed, "masks", ...)``, never
the ``perforate`` stream, so training holes never repeat benchmark holes.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srcurvann.mesh import topology as topo
from srcurvann.mesh.grow import grow_holes


@dataclass
class HoleMask:
    mask: np.ndarray        # (size, size) uint8, 255 = hole
    vertices: np.ndarray    # selected patch vertices
    faces: np.ndarray       # removed patch faces
    center: np.ndarray      # (2,) drawn center, pixels (column, row)
    fraction: float         # selected share of the patch's vertices


def hole_mask(uv, F, face_map, *, rng, center_sigma: float, min_fraction: float,
              max_fraction: float) -> HoleMask:
    """Grow one random hole on a rendered patch.

    Parameters
    ----------
    uv : (n,2) float array, pixel coordinates of the patch vertices
    F : (m,3) int array, the patch's faces
    face_map : (size,size) int array, the covering face of each pixel or -1 (from rendering)
    rng : numpy.random.Generator
    center_sigma, min_fraction, max_fraction : float
        See module notes.

    Returns
    -------
    HoleMask
    """
    if not 0 < min_fraction <= max_fraction < 1:
        raise ValueError("masks: need 0 < min_fraction <= max_fraction < 1")
    uv = np.asarray(uv, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    size = face_map.shape[0]
    n = len(uv)
    angle = rng.uniform(0.0, 2.0 * np.pi)
    dist = abs(rng.normal(0.0, center_sigma)) * size / 2.0
    center = size / 2.0 + dist * np.array([np.cos(angle), np.sin(angle)])
    frac = rng.uniform(min_fraction, max_fraction)
    seed = int(np.argmin(np.sum((uv - center) ** 2, axis=1)))
    target = min(n, int(np.floor(frac * n)) + 1)
    A = topo.vertex_adjacency(F, n)
    sel = np.flatnonzero(grow_holes(uv, A, np.array([seed]), target) >= 0)
    hit = np.zeros(n, dtype=bool)
    hit[sel] = True
    faces = np.flatnonzero(hit[F].any(axis=1))
    gone = np.zeros(len(F) + 1, dtype=bool)
    gone[faces] = True                              # index -1 (outside) reads the False sentinel
    mask = np.where(gone[face_map], 255, 0).astype(np.uint8)
    return HoleMask(mask=mask, vertices=sel, faces=faces, center=center, fraction=len(sel) / n)

"""Flattening a disk-shaped patch into image coordinates (paper, after Hernandez et al. 2023).

``harmonic``: the boundary loop is pinned to a circle by arc length and the interior solves the
cotangent Laplace equation (libigl ``harmonic``, k = 1); by Tutte/Floater this is flip-free for
convex boundaries on meshes with positive cotangent weights, and nearly so in practice.
``lscm``: least-squares conformal map (libigl) with the two most distant boundary vertices pinned;
less distortion of angles, a free boundary.

Either map is then fitted into the image: scaled uniformly so its bounding box fits
``[margin, size - margin]`` and centered. Pixel convention: ``uv[:, 0]`` is the column (x to the
right) and ``uv[:, 1]`` the row (y downward), pixel ``(r, c)`` covering ``[c, c+1) x [r, r+1)``.
The map is mirrored if needed so that the image shows the patch as seen from outside (against its
normals), not mirrored: faces that are counterclockwise seen from outside are counterclockwise on
screen, i.e. have negative signed area in these row-down coordinates.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srcurvann.mesh import topology as topo

METHODS = ("harmonic", "lscm")


@dataclass
class Parametrization:
    uv: np.ndarray        # (n, 2) pixel coordinates
    scale: float          # pixels per unit of 3D length (mean over the patch)
    flipped: int          # triangles whose orientation opposes the majority


def _signed_areas(uv, F):
    a, b, c = uv[F[:, 0]], uv[F[:, 1]], uv[F[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def parametrize(V, F, *, method: str = "harmonic", size: int = 128, margin: int = 4,
                boundary_start: int | None = None) -> Parametrization:
    """Map a topological disk to image pixel coordinates.

    Parameters
    ----------
    V : (n,3) float array
    F : (m,3) int array
        One boundary loop, Euler characteristic 1, no unreferenced vertices.
    method : {"harmonic", "lscm"}
    size : int
        Image side in pixels.
    margin : int
        Pixels left free on each side.
    boundary_start : int, optional
        The boundary vertex placed first on the circle (harmonic); two patches sharing their
        boundary and this vertex then get the same boundary map.

    Returns
    -------
    Parametrization

    Raises
    ------
    ValueError
        If the patch is not a disk, or ``method`` is unknown.
    """
    import igl

    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    loops = topo.boundary_loops(F)
    if len(loops) != 1:
        raise ValueError(f"parametrize: a disk has one boundary loop, this patch has {len(loops)}")
    bnd = loops[0]
    if boundary_start is not None:
        at = np.flatnonzero(bnd == boundary_start)
        if len(at) == 0:
            raise ValueError(f"parametrize: vertex {boundary_start} is not on the boundary")
        bnd = np.roll(bnd, -int(at[0]))
    if method == "harmonic":
        seg = np.linalg.norm(V[np.roll(bnd, -1)] - V[bnd], axis=1)
        ang = 2 * np.pi * np.r_[0.0, np.cumsum(seg)[:-1]] / seg.sum()
        bc = np.stack([np.cos(ang), np.sin(ang)], 1)
        uv = igl.harmonic(V, F, bnd, bc, 1)
    elif method == "lscm":
        B = V[bnd]
        d = np.sum((B[:, None] - B[None]) ** 2, -1)
        i, j = np.unravel_index(np.argmax(d), d.shape)
        uv, _ = igl.lscm(V, F, bnd[[i, j]], np.array([[0.0, 0.0], [1.0, 0.0]]))
    else:
        raise ValueError(f"unknown parametrization '{method}' (expected one of {METHODS})")
    uv = np.asarray(uv, dtype=np.float64)[:, :2]
    area = _signed_areas(uv, F)
    if area.sum() < 0:
        uv[:, 1] = -uv[:, 1]
        area = -area
    # rows grow downward: flip v so that the outside view keeps its handedness on screen
    uv[:, 1] = -uv[:, 1]
    lo, hi = uv.min(0), uv.max(0)
    s = (size - 2 * margin) / max(float((hi - lo).max()), 1e-300)
    uv = (uv - (lo + hi) / 2) * s + size / 2.0
    area3 = topo.face_areas(V, F).sum()
    return Parametrization(uv=uv, scale=float(np.sqrt(np.abs(_signed_areas(uv, F)).sum() / area3)),
                           flipped=int((area < 0).sum()))

"""Distances between a repaired mesh and its ground truth.

``hole_distance``: points sampled uniformly (area-weighted, fixed seed) on the ground truth's
removed faces, and their distance to the repaired surface (closest point, trimesh); in the
units of the meshes (bounding-box diagonals for the pipeline's normalized meshes).
"""
from __future__ import annotations

import numpy as np


def surface_distance(points, V, F):
    """Unsigned distance of every point to the triangle mesh ``(V, F)``."""
    import trimesh

    mesh = trimesh.Trimesh(np.asarray(V, np.float64), np.asarray(F, np.int64), process=False)
    _, d, _ = trimesh.proximity.closest_point(mesh, np.asarray(points, np.float64))
    return d


def sample_faces(V, F, faces, n: int, seed: int = 0, *, return_faces: bool = False):
    """``n`` area-weighted random points on the given faces (and, optionally, their face ids)."""
    V = np.asarray(V, np.float64)
    T = V[np.asarray(F, np.int64)[np.asarray(faces, np.int64)]]
    area = 0.5 * np.linalg.norm(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]), axis=1)
    rng = np.random.default_rng(seed)
    f = rng.choice(len(T), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u, v = np.where(flip, 1 - u, u), np.where(flip, 1 - v, v)
    t = T[f]
    pts = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
    return (pts, np.asarray(faces, np.int64)[f]) if return_faces else pts


def hole_distance(Vg, Fg, removed_faces, V, F, *, n: int = 3000, seed: int = 0) -> dict:
    """Mean and max distance from the ground truth's hole surface to the repair."""
    pts = sample_faces(Vg, Fg, removed_faces, n, seed)
    d = surface_distance(pts, V, F)
    return {"mean": float(d.mean()), "max": float(d.max())}


def new_vertex_spike(Vg, Fg, V, n_original: int) -> float:
    """The largest distance from a repair's new vertices (``V[n_original:]``) to the ground
    truth ``(Vg, Fg)``, in bounding-box diagonals of the truth; 0 without new vertices.

    The hole error (:func:`hole_distance`) runs from the truth to the repair, so a new vertex
    shot out of the surface barely moves it; this is the other direction's worst case."""
    new = np.asarray(V, np.float64)[n_original:]
    if len(new) == 0:
        return 0.0
    Vg = np.asarray(Vg, np.float64)
    diag = float(np.linalg.norm(Vg.max(0) - Vg.min(0))) or 1.0
    return float(surface_distance(new, Vg, Fg).max() / diag)

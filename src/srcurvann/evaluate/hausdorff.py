"""Hausdorff evaluation of repairs (paper, Table "Hausdorff").

All distances are in units of the ground truth's bounding-box diagonal. Samples are drawn by
:func:`metrics.sample_faces` with fixed seeds, and point-to-surface distances are measured by
pymeshlab (``get_hausdorff_distance`` sampling the points as vertices, so the result is
reproducible; pymeshlab's own face sampler has no seed).

- ``hausdorff_max``, ``hausdorff_mean``: symmetric, whole surface: ``samples`` points on each
  mesh, distances to the other; max of both maxima, mean of both means;
- ``hole_gt_mean``, ``hole_gt_max``: ``hole_samples`` points on the ground truth's removed faces,
  distance to the repair: how well the hole was recovered;
- ``hole_new_mean``, ``hole_new_max``: the repair's new vertices (those not in the input), distance
  to the ground truth: whether the new surface strays;
- ``hole_normal_deg``: mean angle between the ground truth's face normal at each hole sample and
  the repair's face normal at its closest point.
"""
from __future__ import annotations

import numpy as np

from srcurvann.evaluate.metrics import sample_faces

METRICS = ("hausdorff_max", "hausdorff_mean", "hole_gt_mean", "hole_gt_max", "hole_new_mean",
           "hole_new_max", "hole_normal_deg")


def point_distance(points, V, F) -> dict:
    """Mean and max distance of ``points`` to the surface ``(V, F)`` (pymeshlab)."""
    import pymeshlab

    points = np.asarray(points, np.float64)
    if len(points) == 0:
        return {"mean": 0.0, "max": 0.0}
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(points))
    ms.add_mesh(pymeshlab.Mesh(np.asarray(V, np.float64), np.asarray(F, np.int32)))
    diag = float(np.linalg.norm(np.ptp(np.vstack([points, V]), 0)))
    r = ms.get_hausdorff_distance(sampledmesh=0, targetmesh=1, samplevert=True, sampleface=False,
                                  sampleedge=False, samplenum=len(points),
                                  maxdist=pymeshlab.PureValue(2.0 * diag + 1.0))
    if not r["n_samples"] or not np.isfinite(r["mean"]):
        raise ValueError(f"distance sampling failed ({r['n_samples']} of {len(points)} samples "
                         f"measured)")
    return {"mean": float(r["mean"]), "max": float(r["max"])}


def _face_normals(V, F):
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)


def new_vertices(V_in, V_out):
    """Vertices of the repair that are not (exact) input vertices."""
    from scipy.spatial import cKDTree

    d, _ = cKDTree(np.asarray(V_in, np.float64)).query(np.asarray(V_out, np.float64))
    return np.asarray(V_out)[d > 1e-12]


def evaluate_repair(Vg, Fg, removed_faces, V_in, V, F, *, samples: int, hole_samples: int,
                    seed: int = 0) -> dict:
    """All metrics of one repair ``(V, F)`` of the perforated ``V_in`` (see module notes)."""
    import trimesh

    Vg, Fg = np.asarray(Vg, np.float64), np.asarray(Fg, np.int64)
    V, F = np.asarray(V, np.float64), np.asarray(F, np.int64)
    diag = float(np.linalg.norm(np.ptp(Vg, 0)))
    A = sample_faces(Vg, Fg, np.arange(len(Fg)), samples, seed)
    B = sample_faces(V, F, np.arange(len(F)), samples, seed + 1)
    ab, ba = point_distance(A, V, F), point_distance(B, Vg, Fg)
    H, hf = sample_faces(Vg, Fg, removed_faces, hole_samples, seed + 2, return_faces=True)
    hole = point_distance(H, V, F)
    new = point_distance(new_vertices(V_in, V), Vg, Fg)
    rep = trimesh.Trimesh(V, F, process=False)
    _, _, tri = trimesh.proximity.closest_point(rep, H)
    cos = np.einsum("ij,ij->i", _face_normals(Vg, Fg)[hf], _face_normals(V, F)[tri])
    return {"hausdorff_max": max(ab["max"], ba["max"]) / diag,
            "hausdorff_mean": 0.5 * (ab["mean"] + ba["mean"]) / diag,
            "hole_gt_mean": hole["mean"] / diag, "hole_gt_max": hole["max"] / diag,
            "hole_new_mean": new["mean"] / diag, "hole_new_max": new["max"] / diag,
            "hole_normal_deg": float(np.degrees(np.arccos(np.clip(cos, -1, 1))).mean())}


def signed_distance(V, Vg, Fg):
    """Signed distance of each point of ``V`` to the ground truth (positive outside)."""
    import trimesh

    gt = trimesh.Trimesh(np.asarray(Vg, np.float64), np.asarray(Fg, np.int64), process=False)
    q, d, tri = trimesh.proximity.closest_point(gt, np.asarray(V, np.float64))
    side = np.sign(np.einsum("ij,ij->i", np.asarray(V) - q, gt.face_normals[tri]))
    return d * np.where(side == 0, 1.0, side)

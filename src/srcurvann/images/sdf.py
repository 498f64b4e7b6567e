"""Shape-diameter-function segmentation (Shapira, Shamir and Cohen-Or 2008), the paper's second way
of cutting a model into "significant" patches.

1. **SDF per face**: from each face centroid, ``n_rays`` rays in a cone of opening ``cone_angle``
   around the inward normal (a fixed Fibonacci pattern, so no randomness), cast with trimesh's
   embree intersector. A hit counts only where the ray leaves the solid through the back of a face
   (``dot(ray, n_hit) > 0``): a hit on a front face means the ray left through a gap. Lengths
   farther than one standard deviation from the median are dropped (Shapira's outlier filter) and
   the rest averaged with weights ``1 / (angle + cone/4)``, the paper's "inverse to the angle"
   made finite on the central ray. Faces with no valid ray take the mean of their neighbours.
2. **Normalization**: ``(sdf - min) / (max - min)`` then ``log(1 + alpha x) / log(1 + alpha)``
   (``alpha = 4``, Shapira's choice), which spreads the thin parts.
3. **Soft clustering**: a 1-D Gaussian mixture (scikit-learn), ``k`` from 1 to ``max_clusters``
   chosen by the lowest BIC, fitted on at most ``gmm_samples`` faces drawn with the given seed.
4. **Graph cut**: alpha-expansion (PyMaxflow) on the face-adjacency graph. Data term
   ``-log P(label | face)``; smoothness ``lambda * -log(max(theta/pi, 1e-5))`` per shared edge,
   ``theta`` the angle between the face normals, multiplied by 0.08 on convex edges (as in CGAL's
   implementation of the same paper), so cuts follow concave creases and never run across flat
   or convex regions.

The labels are clusters, not patches: a cluster can have several pieces, which
:mod:`srcurvann.images.segment` splits, merges and cuts into disks.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srcurvann.mesh import topology as topo


def _cone_directions(n_rays: int, cone_angle_deg: float):
    """Unit directions in a cone around +z (Fibonacci spiral on the spherical cap), and their
    angles to the axis; the first ray is the axis itself."""
    half = np.radians(cone_angle_deg) / 2.0
    i = np.arange(n_rays)
    cos_t = 1.0 - (1.0 - np.cos(half)) * i / max(n_rays - 1, 1)
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t ** 2))
    phi = i * np.pi * (3.0 - np.sqrt(5.0))
    d = np.stack([sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t], 1)
    return d, np.arccos(np.clip(cos_t, -1, 1)), half


def _frames(n):
    """An orthonormal frame ``(t1, t2, n)`` per unit normal."""
    a = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return t1, np.cross(n, t1)


def shape_diameter(V, F, *, n_rays: int = 30, cone_angle: float = 120.0):
    """Raw shape diameter per face (in the mesh's length unit).

    Parameters
    ----------
    V : (n,3) float array
    F : (m,3) int array
        Closed, outward oriented.
    n_rays : int
    cone_angle : float
        Full opening of the cone, degrees.

    Returns
    -------
    sdf : (m,) float64 array, ``nan`` where no ray gave a valid hit.
    """
    import trimesh

    mesh = trimesh.Trimesh(np.asarray(V, np.float64), np.asarray(F, np.int64), process=False)
    N = mesh.face_normals
    C = mesh.triangles_center
    D0, ang, half = _cone_directions(n_rays, cone_angle)
    t1, t2 = _frames(-N)
    dirs = (D0[None, :, 0:1] * t1[:, None] + D0[None, :, 1:2] * t2[:, None]
            + D0[None, :, 2:3] * -N[:, None])                       # (m, r, 3)
    m = len(F)
    eps = 1e-6 * float(np.linalg.norm(mesh.extents))
    origins = np.repeat(C - eps * N, n_rays, axis=0)
    dirs = dirs.reshape(-1, 3)
    loc, ray, tri = mesh.ray.intersects_location(origins, dirs, multiple_hits=False)
    length = np.full(m * n_rays, np.nan)
    valid = np.einsum("ij,ij->i", dirs[ray], N[tri]) > 0
    length[ray[valid]] = np.linalg.norm(loc[valid] - origins[ray[valid]], axis=1)
    L = length.reshape(m, n_rays)
    med = np.nanmedian(np.where(np.isnan(L).all(1, keepdims=True), 0.0, L), axis=1)
    std = np.nanstd(np.where(np.isnan(L).all(1, keepdims=True), 0.0, L), axis=1)
    keep = ~np.isnan(L) & (np.abs(L - med[:, None]) <= std[:, None] + 1e-12)
    w = np.where(keep, 1.0 / (ang[None] + half / 4.0), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        sdf = np.where(w.sum(1) > 0, (np.nan_to_num(L) * w).sum(1) / w.sum(1), np.nan)
    return sdf


def _fill_missing(F, sdf, iters: int = 50):
    """Faces without a value take the mean of valued neighbours, repeated; the rest the median."""
    sdf = sdf.copy()
    pairs, _ = topo.face_adjacency(F)
    for _ in range(iters):
        miss = np.isnan(sdf)
        if not miss.any():
            break
        val = np.where(miss, 0.0, sdf)
        num = np.zeros(len(sdf))
        den = np.zeros(len(sdf))
        for a, b in ((0, 1), (1, 0)):
            np.add.at(num, pairs[:, a], val[pairs[:, b]])
            np.add.at(den, pairs[:, a], (~miss[pairs[:, b]]).astype(float))
        fill = miss & (den > 0)
        if not fill.any():
            break
        sdf[fill] = num[fill] / den[fill]
    if np.isnan(sdf).all():
        return np.zeros_like(sdf)
    return np.where(np.isnan(sdf), np.nanmedian(sdf), sdf)


def normalize_sdf(sdf, alpha: float = 4.0):
    """Shapira's log normalization to [0, 1]."""
    lo, hi = float(np.min(sdf)), float(np.max(sdf))
    x = (sdf - lo) / max(hi - lo, 1e-300)
    return np.log1p(alpha * x) / np.log1p(alpha)


def fit_gmm(x, *, max_clusters: int, seed: int, samples: int):
    """1-D Gaussian mixture with k chosen by BIC; returns ``(posteriors (m,k), k, bics)``."""
    from sklearn.mixture import GaussianMixture

    X = np.asarray(x, np.float64).reshape(-1, 1)
    rng = np.random.default_rng(seed)
    fitX = X if len(X) <= samples else X[np.sort(rng.choice(len(X), samples, replace=False))]
    best, bics = None, []
    for k in range(1, max_clusters + 1):
        if k > len(np.unique(fitX)):
            break
        g = GaussianMixture(k, covariance_type="full", random_state=seed, n_init=1,
                            reg_covar=1e-6).fit(fitX)
        bics.append(float(g.bic(fitX)))
        if best is None or bics[-1] < best[1]:
            best = (g, bics[-1])
    g = best[0]
    order = np.argsort(g.means_.ravel())                      # label 0 = thinnest part
    return g.predict_proba(X)[:, order], g.n_components, bics


def edge_weights(V, F, pairs, edges):
    """Cut cost per adjacent face pair: ``-log(max(theta/pi, 1e-5))``, theta the normal angle,
    times 0.08 on convex edges (see module notes)."""
    N = topo_normals(V, F)
    cos = np.clip(np.einsum("ij,ij->i", N[pairs[:, 0]], N[pairs[:, 1]]), -1, 1)
    theta = np.arccos(cos) / np.pi
    # convex if the second face's opposite vertex lies below the first face's plane
    opp = F[pairs[:, 1]]
    other = np.where((opp != edges[:, :1]) & (opp != edges[:, 1:]), opp, -1).max(1)
    side = np.einsum("ij,ij->i", V[other] - V[edges[:, 0]], N[pairs[:, 0]])
    theta = np.where(side < 0, theta * 0.08, theta)
    return -np.log(np.maximum(theta, 1e-5))


def topo_normals(V, F):
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)


def alpha_expansion(unary, pairs, weights, *, cycles: int = 5):
    """Potts-model alpha-expansion (Boykov, Veksler and Zabih 2001) with PyMaxflow.

    Parameters
    ----------
    unary : (m,k) float array, cost of each label per node
    pairs : (e,2) int array of node pairs
    weights : (e,) float array, cost of giving a pair different labels

    Returns
    -------
    label : (m,) int64 array
    """
    import maxflow

    m, k = unary.shape
    label = np.argmin(unary, axis=1)
    scale = 1e4 / max(float(np.max(unary)), float(np.max(weights, initial=0)), 1e-12)
    U = unary * scale
    W = weights * scale

    def energy(lab):
        return U[np.arange(m), lab].sum() + W[lab[pairs[:, 0]] != lab[pairs[:, 1]]].sum()

    e_best = energy(label)
    for _ in range(cycles):
        improved = False
        for a in range(k):
            if not (label != a).any():
                continue
            g = maxflow.Graph[float]()
            ids = g.add_nodes(m)
            # x = 1 (sink side) switches to a; x = 0 keeps the current label
            u0 = U[np.arange(m), label]
            u1 = U[:, a]
            li, lj = label[pairs[:, 0]], label[pairs[:, 1]]
            A = W * (li != lj)          # both keep
            B = W * (li != a)           # i keeps, j switches
            C = W * (a != lj)           # i switches, j keeps
            # E = A + (C - A) x_i + (D - C) x_j + (B + C - A - D)(1 - x_i) x_j, with D = 0
            c1 = np.zeros(m)
            np.add.at(c1, pairs[:, 0], C - A)
            np.add.at(c1, pairs[:, 1], -C)
            u1 = u1 + c1
            lo = np.minimum(u0, u1)
            g.add_grid_tedges(ids, u1 - lo, u0 - lo)
            cap = np.maximum(B + C - A, 0.0)
            g.add_edges(ids[pairs[:, 0]], ids[pairs[:, 1]], cap, np.zeros_like(cap))
            g.maxflow()
            switch = g.get_grid_segments(ids)
            new = np.where(switch, a, label)
            e_new = energy(new)
            if e_new < e_best - 1e-9 * max(abs(e_best), 1.0):
                label, e_best, improved = new, e_new, True
        if not improved:
            break
    return label


@dataclass
class SDFSegmentation:
    label: np.ndarray     # (m,) cluster per face
    k: int                # clusters chosen by BIC
    sdf: np.ndarray       # (m,) normalized SDF
    bics: list


def sdf_segment(V, F, *, n_rays: int, cone_angle: float, max_clusters: int, smoothing: float,
                seed: int, gmm_samples: int = 20000) -> SDFSegmentation:
    """Shapira et al. 2008 segmentation of a closed mesh into SDF clusters (see module notes)."""
    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    raw = _fill_missing(F, shape_diameter(V, F, n_rays=n_rays, cone_angle=cone_angle))
    x = normalize_sdf(raw)
    P, k, bics = fit_gmm(x, max_clusters=max_clusters, seed=seed, samples=gmm_samples)
    pairs, edges = topo.face_adjacency(F)
    if k == 1:
        return SDFSegmentation(np.zeros(len(F), np.int64), 1, x, bics)
    unary = -np.log(np.maximum(P, 1e-8))
    label = alpha_expansion(unary, pairs, smoothing * edge_weights(V, F, pairs, edges))
    return SDFSegmentation(label.astype(np.int64), k, x, bics)

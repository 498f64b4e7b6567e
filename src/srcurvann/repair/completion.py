"""The paper's deep shape-completion baselines, fitted per mesh to the perforated mesh's points:
SAL (an implicit network, then marching cubes) and Point2Mesh (a mesh network deforming a coarse
hull). Both run in PyTorch on CPU by default, stop at a time budget with the best surface so far,
and work in the input's own frame (points are normalized to the unit cube for the network and the
result mapped back), so their outputs are aligned with the input by construction: the paper could
not align SAL's output and reports it as ``inf``.

Both read points only, as the originals do: ``points`` area-weighted samples of the perforated
surface (seeded), with face normals where a method uses them.
"""
from __future__ import annotations

import math
import time
from contextlib import contextmanager

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F
from scipy.spatial import ConvexHull, cKDTree

from srcurvann.evaluate.metrics import sample_faces


class Budget:
    """A wall-clock deadline; ``None`` seconds is no limit."""

    def __init__(self, seconds: float | None):
        self.end = None if seconds is None else time.perf_counter() + float(seconds)

    def over(self) -> bool:
        return self.end is not None and time.perf_counter() > self.end


@contextmanager
def _seeded(seed: int):
    """Seed torch's global generator (network initialization) for a block, then restore it."""
    state = torch.get_rng_state()
    torch.manual_seed(int(seed))
    try:
        yield
    finally:
        torch.set_rng_state(state)


def _frame(P):
    """Center and half-extent mapping ``P`` into [-1, 1]^3 (aspect kept)."""
    lo, hi = P.min(0), P.max(0)
    c = (lo + hi) / 2
    s = max(float((hi - lo).max()) / 2, 1e-12)
    return c, s


def _largest_component(V, F):
    import trimesh

    m = trimesh.Trimesh(V, F, process=True)
    parts = m.split(only_watertight=False)
    if len(parts) > 1:
        m = max(parts, key=lambda p: len(p.faces))
    if m.volume < 0:
        m.invert()
    return np.asarray(m.vertices, np.float64), np.asarray(m.faces, np.int64)


# --------------------------------------------------------------------------------------------
# SAL
# --------------------------------------------------------------------------------------------

class SALNet(nn.Module):
    """SAL's implicit MLP: ``depth`` softplus(beta=100) layers of ``width``, the input
    concatenated back in at the middle layer, and the geometric initialization of Atzmon & Lipman
    (2020), which starts ``f`` as the signed distance of a sphere of radius ``radius``: without
    it the sign-agnostic loss has no reason to produce a level set that encloses anything."""

    def __init__(self, width: int = 128, depth: int = 6, radius: float = 0.5):
        super().__init__()
        self.skip = depth // 2
        dims = [3] + [width] * depth
        self.layers = nn.ModuleList()
        for i in range(depth):
            cin = dims[i] + (3 if i == self.skip else 0)
            lin = nn.Linear(cin, dims[i + 1])
            nn.init.normal_(lin.weight, 0.0, math.sqrt(2) / math.sqrt(dims[i + 1]))
            nn.init.zeros_(lin.bias)
            self.layers.append(lin)
        self.out = nn.Linear(width, 1)
        nn.init.normal_(self.out.weight, math.sqrt(math.pi) / math.sqrt(width), 1e-4)
        nn.init.constant_(self.out.bias, -radius)

    def forward(self, x):
        h = x
        for i, lin in enumerate(self.layers):
            if i == self.skip:
                h = torch.cat([h, x], -1) / math.sqrt(2)
            h = F.softplus(lin(h), beta=100)
        return self.out(h).squeeze(-1)


def sal(V, F, *, iters: int = 1500, width: int = 128, depth: int = 6, batch: int = 4096,
        points: int = 20000, knn: int = 50, lr: float = 1e-3, resolution: int = 96,
        seed: int = 0, seconds: float | None = None):
    """SAL (Atzmon & Lipman 2020, "SAL: sign agnostic learning of shapes from raw data").

    The network ``f`` is fitted so that ``|f(x)|`` matches the unsigned distance ``h(x)`` from
    ``x`` to the point cloud (the L1 SAL loss), at samples drawn from a Gaussian around each point
    with sigma = the distance to its ``knn``-th neighbour, plus one eighth uniform in the box;
    the zero level set is extracted by marching cubes on a ``resolution``^3 grid over the
    points' box (padded by 10 %) and the largest component kept, oriented outward.
    Stops at ``seconds``. Returns ``(V, F, info)``: iterations done, final loss, warnings.
    """
    from skimage.measure import marching_cubes

    budget = Budget(seconds)
    gen = torch.Generator().manual_seed(int(seed))
    P = sample_faces(V, F, np.arange(len(F)), points, seed)
    c, s = _frame(P)
    Pn = (P - c) / s
    tree = cKDTree(Pn)
    sigma = tree.query(Pn, k=min(knn + 1, len(Pn)))[0][:, -1]
    Pt, St = torch.from_numpy(Pn).float(), torch.from_numpy(sigma).float()
    with _seeded(seed):
        net = SALNet(width, depth)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, max(iters, 1), eta_min=lr * 0.05)
    n_glob = batch // 8
    done, loss = 0, float("nan")
    for it in range(iters):
        if budget.over():
            break
        idx = torch.randint(len(Pt), (batch - n_glob,), generator=gen)
        local = Pt[idx] + St[idx, None] * torch.randn(len(idx), 3, generator=gen)
        glob = (torch.rand(n_glob, 3, generator=gen) * 2 - 1) * 1.1
        x = torch.cat([local, glob])
        h = torch.from_numpy(tree.query(x.numpy())[0]).float()
        ls = (net(x).abs() - h).abs().mean()
        opt.zero_grad(set_to_none=True)
        ls.backward()
        opt.step()
        sched.step()
        done, loss = it + 1, ls.item()
    lo, hi = Pn.min(0) - 0.1, Pn.max(0) + 0.1
    axes = [np.linspace(lo[k], hi[k], resolution) for k in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    with torch.no_grad():
        vals = torch.cat([net(torch.from_numpy(g).float()) for g in np.array_split(
            grid, max(1, len(grid) // 65536))]).numpy().reshape((resolution,) * 3)
    if not (vals.min() < 0 < vals.max()):
        raise RuntimeError(f"SAL: the fitted function has no zero level set after {done} "
                           f"iterations (range {vals.min():.3g}..{vals.max():.3g})")
    # one layer of "outside" around the grid (the sign most of the grid's boundary has), so a
    # level set that reaches the box is closed there rather than left open
    shell = np.concatenate([vals[[0, -1]].ravel(), vals[:, [0, -1]].ravel(), vals[..., [0, -1]].ravel()])
    outside = np.sign(np.median(shell)) or 1.0
    vals = np.pad(vals, 1, constant_values=outside * np.abs(vals).max())
    step = (hi - lo) / (resolution - 1)
    verts, faces, _, _ = marching_cubes(vals, 0.0, spacing=tuple(step))
    Vo, Fo = _largest_component(verts + lo - step, faces)
    info = {"iterations": done, "loss": loss, "warnings": []}
    if done < iters:
        info["warnings"].append(f"sal: stopped by the time budget ({seconds:g} s) after {done} "
                                f"of {iters} iterations")
    return Vo * s + c, Fo, info


# --------------------------------------------------------------------------------------------
# Point2Mesh
# --------------------------------------------------------------------------------------------

def hull_sphere(P, subdivisions: int = 3):
    """An icosphere projected from the points' centroid onto their convex hull: the hull as a
    mesh with evenly spread vertices (the hull's own triangles are slivers). Point2Mesh starts
    from the convex hull; a convex body is star-shaped about its centroid, so each ray meets the
    hull once, at the nearest of its face planes it is heading out of."""
    import trimesh

    hull = ConvexHull(P)
    n, d = hull.equations[:, :3], hull.equations[:, 3]                  # n.x + d <= 0 inside
    c = P[hull.vertices].mean(0)
    ico = trimesh.creation.icosphere(subdivisions=subdivisions)
    u = np.asarray(ico.vertices, np.float64)
    nu = u @ n.T                                                          # (V, planes)
    dist = -(c @ n.T + d)                                                 # > 0: c is inside
    t = np.where(nu > 1e-12, dist / np.where(nu > 1e-12, nu, 1.0), np.inf).min(1)
    return c + u * t[:, None], np.asarray(ico.faces, np.int64)


def edge_topology(F):
    """Unique edges of a closed manifold triangle mesh and, per edge, its four neighbour edges
    in MeshCNN's order ``(a, b)`` from one adjacent face and ``(c, d)`` from the other; also
    each face's three edge ids."""
    F = np.asarray(F, np.int64)
    he = np.stack([F, np.roll(F, -1, 1)], -1).reshape(-1, 2)             # (3F, 2) half-edges
    key = np.sort(he, 1)
    edges, inv = np.unique(key, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    fe = inv.reshape(-1, 3)                                               # face -> its edge ids
    k = np.arange(len(he)) % 3
    f = np.arange(len(he)) // 3
    nxt1, nxt2 = fe[f, (k + 1) % 3], fe[f, (k + 2) % 3]
    order = np.argsort(inv, kind="stable")
    if np.bincount(inv).max() != 2 or np.bincount(inv).min() != 2:
        raise ValueError("Point2Mesh: the mesh must be closed and manifold (two faces per edge)")
    first, second = order[0::2], order[1::2]
    nbr = np.stack([nxt1[first], nxt2[first], nxt1[second], nxt2[second]], 1)
    return edges, nbr, fe


class MeshConv(nn.Module):
    """MeshCNN's edge convolution: ``W [e, a + c, b + d, |a - c|, |b - d|]``, invariant to which
    adjacent face comes first. ``nbr`` is the flattened (4E,) neighbour index (one gather, whose
    backward is a fast ``index_add``)."""

    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.lin = nn.Linear(5 * cin, cout)

    def forward(self, x, nbr):
        a, b, c, d = torch.index_select(x, 0, nbr).view(len(x), 4, -1).unbind(1)
        return self.lin(torch.cat([x, a + c, b + d, (a - c).abs(), (b - d).abs()], -1))


class Point2MeshNet(nn.Module):
    """The self-prior: MeshConv residual blocks from per-edge inputs to a displacement of each edge's two end vertices (averaged per vertex). The original is a MeshCNN
    U-Net with edge pooling; the pooling is left out here (the coarse-to-fine levels supply the
    multi-scale part)."""

    def __init__(self, width: int = 64, blocks: int = 2, cin: int = 6):
        super().__init__()
        self.inp = MeshConv(cin, width)
        self.blocks = nn.ModuleList(nn.ModuleList([MeshConv(width, width), MeshConv(width, width)])
                                    for _ in range(blocks))
        self.norms = nn.ModuleList(nn.GroupNorm(min(16, width), width) for _ in range(2 * blocks))
        self.head = MeshConv(width, 6)
        nn.init.zeros_(self.head.lin.weight)      # start at the initial mesh, not at noise
        nn.init.zeros_(self.head.lin.bias)

    def forward(self, x, nbr):
        h = F.leaky_relu(self.inp(x, nbr), 0.2)
        for i, (c1, c2) in enumerate(self.blocks):
            y = F.leaky_relu(self.norms[2 * i](c1(h, nbr)), 0.2)
            y = self.norms[2 * i + 1](c2(y, nbr))
            h = F.leaky_relu(h + y, 0.2)
        return self.head(h, nbr)


def _vertex_displacement(out, edges, n_vertices):
    disp = torch.zeros(n_vertices, 3, dtype=out.dtype)
    cnt = torch.zeros(n_vertices, 1, dtype=out.dtype)
    e = torch.from_numpy(edges)
    for j in (0, 1):
        disp.index_add_(0, e[:, j], out[:, 3 * j:3 * j + 3])
        cnt.index_add_(0, e[:, j], torch.ones(len(e), 1, dtype=out.dtype))
    return disp / cnt.clamp_min(1)


def _sample_mesh(V, F, n, gen):
    """Differentiable area-weighted samples on the mesh ``(V, F)`` (a tensor and an index array)."""
    T = V[F]                                                             # (F, 3, 3)
    area = torch.linalg.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]).norm(dim=1)
    f = torch.multinomial(area.detach() + 1e-12, n, replacement=True, generator=gen)
    uv = torch.rand(n, 2, generator=gen)
    flip = uv.sum(1) > 1
    uv = torch.where(flip[:, None], 1 - uv, uv)
    t = T[f]
    return t[:, 0] + uv[:, :1] * (t[:, 1] - t[:, 0]) + uv[:, 1:] * (t[:, 2] - t[:, 0])


def chamfer(a, b):
    """Symmetric squared Chamfer distance. The nearest neighbours are found without gradient
    and the distances recomputed on the matched pairs: the same value and (sub)gradient as
    differentiating through the full distance matrix, at a fraction of the cost."""
    with torch.no_grad():
        d = torch.cdist(a, b)
        ab, ba = d.argmin(1), d.argmin(0)
    return (a - b[ab]).pow(2).sum(1).mean() + (b - a[ba]).pow(2).sum(1).mean()


def edge_features(V, F, edges):
    """(E, 6) network input: each edge's midpoint and mean vertex normal on the level's starting
    mesh. The original feeds a fixed random vector per edge; with a few hundred CPU iterations
    instead of its thousands of GPU ones that converged far slower here (the same network, on
    two overlapping spheres: Chamfer 0.024 against 0.014 after 750 steps), so the input carries
    the geometry, as MeshCNN's own inputs do."""
    import trimesh

    vn = np.asarray(trimesh.Trimesh(V, F, process=False).vertex_normals)
    mid = (V[edges[:, 0]] + V[edges[:, 1]]) / 2
    en = vn[edges[:, 0]] + vn[edges[:, 1]]
    en /= np.maximum(np.linalg.norm(en, axis=1, keepdims=True), 1e-12)
    return np.concatenate([mid, en], 1)


def _laplacian(edges, n):
    """Sparse uniform graph Laplacian ``L x = x - mean of neighbours``."""
    e = np.concatenate([edges, edges[:, ::-1]])
    deg = np.bincount(e[:, 0], minlength=n).astype(np.float32)
    idx = torch.from_numpy(np.concatenate([np.stack([np.arange(n)] * 2, 1), e]).T.copy())
    val = torch.from_numpy(np.concatenate([np.ones(n, np.float32), -1.0 / deg[e[:, 0]]]))
    return torch.sparse_coo_tensor(idx, val, (n, n), check_invariants=False).coalesce()


def point2mesh(V, F, *, levels: int = 2, subdivisions: int = 3, iters: int = 400,
               width: int = 64, blocks: int = 2, samples: int = 3000, points: int = 20000,
               lr: float = 3e-3, smooth: float = 0.03, edge: float = 0.1, seed: int = 0,
               seconds: float | None = None):
    """Point2Mesh (Hanocka et al. 2020, "Point2Mesh: a self-prior for deformable meshes").

    Starts from the convex hull (:func:`hull_sphere`, ``subdivisions`` of an icosphere); at each
    of ``levels`` a freshly initialized :class:`Point2MeshNet` (zero output at the start, so each
    level begins at the previous result) maps per-edge inputs (:func:`edge_features`) to vertex
    displacements and is optimized (``iters`` Adam steps) for the Chamfer distance between
    ``samples`` points drawn on the deformed mesh and as many input points; between levels the
    result is subdivided once (midpoint), as the original's coarse-to-fine schedule grows the mesh.

    Regularization, where this departs from the original (which relies on the self-prior alone
    and a beam-gap term, over thousands of GPU iterations): ``smooth`` times the mean uniform
    Laplacian norm of the vertices and ``edge`` times the mean squared edge length, the terms of
    PyTorch3D's mesh-fitting recipe. With a CPU budget of a few hundred steps the waist between
    two overlapping unit spheres was not pulled in without them; the defaults (0.03, 0.1) fit
    that waist within 0.02 and a sphere within 0.8 % of its radius on average, where (0.1, 1.0)
    left 0.07 and 1.2 % (the edge term shrinks the mesh). The hull is genus 0, so is the result (a limit of
    the original too without a user-made initial mesh). Stops at ``seconds`` keeping the best
    deformation so far. Returns ``(V, F, info)``: per-level Chamfer, iterations, warnings.
    """
    import trimesh

    budget = Budget(seconds)
    gen = torch.Generator().manual_seed(int(seed))
    P = sample_faces(V, F, np.arange(len(F)), points, seed)
    c, s = _frame(P)
    Pt = torch.from_numpy((P - c) / s).float()
    Vc, Fc = hull_sphere(Pt.numpy().astype(np.float64), subdivisions)
    info, done = {"levels": [], "warnings": []}, 0
    with _seeded(seed):                              # network initialization
        for level in range(levels):
            if level:
                Vc, Fc = trimesh.remesh.subdivide(Vc, Fc)
                Fc = np.asarray(Fc, np.int64)
            edges, nbr, _ = edge_topology(Fc)
            nbr_t = torch.from_numpy(np.ascontiguousarray(nbr.reshape(-1)))
            net = Point2MeshNet(width, blocks)
            x = torch.from_numpy(edge_features(Vc, Fc, edges)).float()
            base = torch.from_numpy(np.asarray(Vc, np.float64)).float()
            E = torch.from_numpy(edges)
            Ft = torch.from_numpy(Fc)
            opt = torch.optim.Adam(net.parameters(), lr=lr)
            L = _laplacian(edges, len(base))
            best, best_V = float("inf"), base
            for it in range(iters):
                if budget.over():
                    info["warnings"].append(f"point2mesh: stopped by the time budget "
                                            f"({seconds:g} s) at level {level}, iteration {it}")
                    break
                disp = _vertex_displacement(net(x, nbr_t), edges, len(base))
                Vd = base + disp
                tgt = Pt[torch.randint(len(Pt), (samples,), generator=gen)]
                fit = chamfer(_sample_mesh(Vd, Ft, samples, gen), tgt)
                loss = (fit + smooth * torch.sparse.mm(L, Vd).norm(dim=1).mean()
                        + edge * (Vd[E[:, 0]] - Vd[E[:, 1]]).pow(2).sum(1).mean())
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                done += 1
                if fit.item() < best:
                    best, best_V = fit.item(), Vd.detach()
            Vc = best_V.double().numpy()
            info["levels"].append({"vertices": len(Vc), "chamfer": best})
            if budget.over():
                break
    info["iterations"] = done
    return Vc * s + c, np.asarray(Fc, np.int64), info

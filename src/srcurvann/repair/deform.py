"""Curvature-guided deformation of a filled hole (paper, "Coarse-to-Fine Surface Deformation").

Both schemes work on one hole's region of interest ``(V, F)`` (the new surface plus a ring of
original surface), move only the ``free`` vertices (the new ones) and read their target mean
curvature ``H*`` from the inpainted image.

``paper``: the reproduction. Each iteration recomputes the ROI's mean curvature, encodes it with
the same colormap as the image and compares it with the inpainted color at every free vertex;
vertices where any channel differs by more than ``color_threshold`` are control vertices. Each
control vertex moves along its normal by ``step * (H* - H) * l^2 / 4`` (``l`` the mean edge
length: moving a vertex by ``d`` changes its discrete mean curvature by about ``4 d / l^2``),
capped at half an edge, and the displacement is propagated over the ROI by a biharmonic
deformation (libigl ``harmonic``, k = 2) with every non-control vertex of the original surface
fixed. It stops when no control vertex is left, when their number stops shrinking, or after
``max_iters``.

``fairing``: curvature-targeted fairing. A damped least-squares fit, over the free vertices and
the ``rows`` (free vertices plus the original vertices around them), of the cotangent Laplacian
of the positions to the target mean-curvature normals, ``L x = -2 H* A n`` (``A`` Voronoi areas,
``n`` normals, H > 0 convex), the original vertices fixed. ``normal_only`` gives each free vertex
one unknown, its offset along its normal, which keeps curvature values from sliding tangentially.
The operators and normals are re-linearized ``iters`` times, each step scaled down to move no
vertex more than half the mean edge length (a trust region). With ``H* = 0`` this is Liepa-style
fairing again, so the target can only add information. Without ``accept`` every step is taken,
and more steps can run away and shoot a new vertex out of the surface (``docs/model-history.md``).
``accept`` (the shipped default, ``repair.fair_accept``) adds the
Levenberg-Marquardt test: a step is kept only if the fit's residual (at the re-linearized
operators) falls; otherwise the damping grows 4 times and the step is tried again from the same
point, and after an accepted step it halves back towards ``damping``. It costs no more operator
evaluations. With ``accept`` off the steps are the plain ones.

``residual``: the fitted right-hand side is the ROI's current Laplacian ``L0 x0`` plus the
*change* of the mean-curvature normal, ``-2 (H* - H0) A0 n0`` (``H0`` the current curvature), fixed
at the start. The current surface then solves the fit exactly when the target equals the current
curvature, so a neutral target moves nothing (the tangential part of ``L x``, which the absolute
form asks to vanish, is kept as it is).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from srcurvann.images.colormap import curvature_to_color
from srcurvann.images.curvature import mean_curvature, vertex_normals
from srcurvann.mesh import topology as topo


def _operators(V, F):
    """``(L, A, N)``: the cotangent Laplacian ``(n,n)`` (libigl's ``cotmatrix`` sign), the
    mixed Voronoi areas ``(n,)`` and the unit vertex normals ``(n,3)`` of ``(V, F)``, from
    :func:`_cot_areas_normals`, the operators the fairing's fit uses. Equal to libigl's to
    rounding, but a face of no area weighs 0 where libigl's gives inf and NaN, so that a fit
    that folds a face (the fairing member's training linearizes at the faired positions)
    stays finite."""
    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    n = len(V)
    C, A, N = _cot_areas_normals(V, F)
    a, b = np.roll(F, -1, 1).reshape(-1), np.roll(F, 1, 1).reshape(-1)   # edge opposite c
    w = C.reshape(-1)
    L = sp.coo_matrix((np.r_[w, w, -w, -w], (np.r_[a, b, a, b], np.r_[b, a, a, b])),
                      shape=(n, n)).tocsr()
    return L, A, N


DENSE_MAX = 160        # unknowns up to which LAPACK's dense Cholesky is the quicker call


def solve_spd(M, rhs):
    """``M x = rhs`` for a sparse symmetric positive definite ``M`` ``(n,n)``, ``rhs`` ``(n,)``:
    LAPACK's dense Cholesky up to ``DENSE_MAX`` unknowns (a small hole's system, where a sparse
    factorization's fixed cost dominates), Eigen's sparse Cholesky above (libigl
    ``min_quad_with_fixed``; about 0.4 times SuperLU's LU on the fairing's damped normal
    equations of a large hole: ``benchmarks/fairing_solver.py``); an LU where the Cholesky fails
    (``M`` not numerically positive definite) or gives no finite answer. ``(n,)``."""
    import igl

    M = M if sp.isspmatrix_csc(M) else sp.csc_matrix(M)
    rhs = np.asarray(rhs, np.float64)
    n = M.shape[0]
    x = None
    if n <= DENSE_MAX:
        import scipy.linalg as sla

        D = M.toarray()
        try:
            x = sla.cho_solve(sla.cho_factor(D, check_finite=False), rhs, check_finite=False)
        except (np.linalg.LinAlgError, ValueError):
            pass
        if x is None or not np.isfinite(x).all():
            try:
                x = np.linalg.solve(D, rhs)
            except np.linalg.LinAlgError:
                x = np.linalg.lstsq(D, rhs, rcond=None)[0]
        return x
    try:
        x = igl.min_quad_with_fixed(M, -rhs[:, None], np.zeros(0, np.int64),
                                    np.zeros((0, 1)), sp.csc_matrix((0, n)),
                                    np.zeros((0, 1)), True)[:, 0]
    except RuntimeError:                                 # "Optimization failed": no Cholesky
        pass
    if x is None or not np.isfinite(x).all():
        x = spsolve(M, rhs)
    return x


def _cot_areas_normals(V, F):
    """Per face its three cotangent weights, ``C[f, c]`` half the cotangent at corner ``c`` (the
    weight of the opposite edge, libigl's ``cotmatrix_entries``) ``(m,3)``, per vertex its mixed
    Voronoi area (Meyer et al.; libigl's ``MASSMATRIX_TYPE_VORONOI``, the triangle-area split at
    an obtuse corner) ``(n,)`` and its area-weighted unit normal ``(n,3)``, 0 where it has none.
    numpy on one coordinate column at a time: on a hole's few hundred faces libigl's calls cost
    more in their bindings than in their arithmetic, and so do numpy's gathers and reductions
    over short axes. Equal to libigl's to rounding."""
    n = len(V)
    Vt = np.ascontiguousarray(np.asarray(V, np.float64).T)           # (3,n)
    c0, c1, c2 = (np.ascontiguousarray(F[:, j]) for j in range(3))
    p = [[Vt[x].take(c) for x in range(3)] for c in (c0, c1, c2)]     # p[corner][axis]: (m,)
    e = [[p[(c + 2) % 3][x] - p[(c + 1) % 3][x] for x in range(3)] for c in range(3)]
    l2 = [e[c][0] * e[c][0] + e[c][1] * e[c][1] + e[c][2] * e[c][2] for c in range(3)]
    a, b = e[2], [-v for v in e[1]]                                   # P1 - P0, P2 - P0
    Nf = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    dbl = np.sqrt(Nf[0] * Nf[0] + Nf[1] * Nf[1] + Nf[2] * Nf[2])    # twice the area
    inv = np.divide(0.25, dbl, out=np.zeros_like(dbl), where=dbl > 0)
    s = l2[0] + l2[1] + l2[2]
    num = [s - 2.0 * l2[c] for c in range(3)]                        # l_a^2 + l_b^2 - l_c^2
    C = np.stack([num[c] * inv for c in range(3)], 1)
    length = [np.sqrt(v) for v in l2]
    cos = [num[c] / (2.0 * length[(c + 1) % 3] * length[(c + 2) % 3] + 1e-300)
           for c in range(3)]
    bary = [cos[c] * length[c] for c in range(3)]
    tot = bary[0] + bary[1] + bary[2]
    half = np.divide(0.5 * dbl, tot, out=np.zeros_like(dbl), where=tot != 0)
    part = [bary[c] * half for c in range(3)]
    quad = np.stack([0.5 * (part[(c + 1) % 3] + part[(c + 2) % 3]) for c in range(3)], 1)
    obtuse = np.stack(cos, 1) < 0
    rows = np.flatnonzero(obtuse.any(1))
    if len(rows):                                                    # (at most one per face)
        quad[rows] = 0.125 * dbl[rows, None]
        quad[rows, obtuse[rows].argmax(1)] = 0.25 * dbl[rows]
    flat = F.reshape(-1)
    area = np.bincount(flat, quad.reshape(-1), minlength=n)
    N = np.stack([np.bincount(c0, Nf[x], minlength=n) + np.bincount(c1, Nf[x], minlength=n)
                  + np.bincount(c2, Nf[x], minlength=n) for x in range(3)], 1)
    size = np.sqrt(N[:, 0] * N[:, 0] + N[:, 1] * N[:, 1] + N[:, 2] * N[:, 2])
    N /= np.where(size > 0, size, 1.0)[:, None]
    return C, area, N


class _Fit:
    """The fairing's least-squares problem on one ROI, its sparsity laid out once.

    The cotangent Laplacian's rows ``rows`` ``(r,n)``, their columns at the free vertices
    ``(r,k)`` and the normal matrix ``G = LRf^T LRf`` ``(k,k)`` keep their patterns while the
    positions move; only their values change. Each is kept as index arrays into a value vector
    filled by ``np.bincount``, so an iteration costs arithmetic on the ROI's faces and one sparse
    Cholesky, not a chain of sparse-matrix constructions.
    """

    def __init__(self, F, n: int, rows, free):
        F = np.asarray(F, np.int64)
        m = len(F)
        self.F, self.rows, self.free = F, rows, free
        pos = np.full(n, -1, np.int64)
        pos[rows] = np.arange(len(rows))
        a, b = np.roll(F, -1, 1).reshape(-1), np.roll(F, 1, 1).reshape(-1)   # edge opposite c
        src = np.arange(3 * m)                       # the weight C.flat[src] of edge (a, b)
        # L[a,b] += w, L[b,a] += w, L[a,a] -= w, L[b,b] -= w; kept where the row is fitted
        R = np.concatenate([a, b, a, b])
        Cc = np.concatenate([b, a, a, b])
        sign = np.r_[np.ones(2 * len(a)), -np.ones(2 * len(a))]
        W = np.tile(src, 4)
        keep = pos[R] >= 0
        R, Cc, sign, W = pos[R[keep]], Cc[keep], sign[keep], W[keep]
        key, self.slot = np.unique(R * n + Cc, return_inverse=True)
        self.sign, self.w = sign, W
        self.er, self.ec = key // n, key % n           # entries of LR: row position, column
        fpos = np.full(n, -1, np.int64)
        fpos[free] = np.arange(len(free))
        onf = np.flatnonzero(fpos[self.ec] >= 0)       # the entries of LRf
        self.fe, self.fr, self.fq = onf, self.er[onf], fpos[self.ec[onf]]
        # G[q1, q2] = sum over each row's pairs of LRf entries
        order = np.argsort(self.fr, kind="stable")
        fr = self.fr[order]
        start = np.r_[0, np.flatnonzero(np.diff(fr)) + 1]
        cnt = np.diff(np.r_[start, len(fr)])
        per = np.repeat(cnt, cnt)                               # pairs of each entry
        first = np.repeat(np.repeat(start, cnt), per)
        i1 = np.repeat(np.arange(len(fr)), per)
        i2 = first + (np.arange(per.sum()) - np.repeat(np.cumsum(per) - per, per))
        self.p1, self.p2 = order[i1], order[i2]
        k = len(free)
        pairs = self.fq[self.p1] * k + self.fq[self.p2]
        gkey, slot = np.unique(np.r_[pairs, np.arange(k) * (k + 1)], return_inverse=True)
        self.gslot, self.diag = slot[:len(pairs)], slot[len(pairs):]    # (every diagonal kept)
        self.gi, self.gj = gkey // k, gkey % k          # sorted by row, then column: CSR
        self.indptr = np.searchsorted(self.gi, np.arange(k + 1))

    def operators(self, V):
        """``(values of LR, Voronoi areas (n,), normals (n,3))`` at the positions ``V``."""
        C, area, N = _cot_areas_normals(V, self.F)
        vals = np.bincount(self.slot, self.sign * C.reshape(-1)[self.w], minlength=len(self.er))
        return vals, area, N

    def times(self, vals, X):
        """``LR @ X`` for ``X`` ``(n,3)``: ``(r,3)``."""
        Xt = np.ascontiguousarray(X.T)
        return np.stack([np.bincount(self.er, vals * Xt[c].take(self.ec), minlength=len(self.rows))
                         for c in range(3)], 1)

    def normal_system(self, vals, N, r, normal_only: bool, damping: float):
        """``(J^T J + mu I as CSC, J^T r)`` of the fit's Jacobian in the free vertices' unknowns
        (their offsets along ``N``, or their three coordinates), ``mu`` ``damping`` times the
        mean of ``J^T J``'s diagonal (1 where that is 0)."""
        fv = vals.take(self.fe)
        G = np.bincount(self.gslot, fv.take(self.p1) * fv.take(self.p2), minlength=len(self.gi))
        k = len(self.free)
        rt = np.ascontiguousarray(r.T)
        LtR = [np.bincount(self.fq, fv * rt[c].take(self.fr), minlength=k) for c in range(3)]
        if normal_only:
            Nt = np.ascontiguousarray(N.T)
            Nf = [Nt[c].take(self.free) for c in range(3)]
            data = G * sum(Nf[c].take(self.gi) * Nf[c].take(self.gj) for c in range(3))
            data[self.diag] += damping * (float(data[self.diag].mean()) or 1.0)
            return sp.csc_matrix((data, self.gj, self.indptr), shape=(k, k)), \
                sum(LtR[c] * Nf[c] for c in range(3))
        Gm = sp.csc_matrix((G, self.gj, self.indptr), shape=(k, k))
        M = sp.block_diag([Gm] * 3, format="csc")
        mu = damping * (float(M.diagonal().mean()) or 1.0)
        return (M + mu * sp.identity(3 * k, format="csc")).tocsc(), np.concatenate(LtR)


def fair_to_curvature(V, F, free, rows, H_target, *, iters: int = 8, damping: float = 0.1,
                      normal_only: bool = True, residual: bool = False, accept: bool = False):
    """Least-squares curvature fairing (see module notes).

    Parameters
    ----------
    V : (n,3) float array, F : (m,3) int array
        The region of interest.
    free : (k,) int array
        Vertices that may move.
    rows : (r,) int array
        Vertices whose Laplacian is fitted (``free`` and the original vertices around them).
    H_target : (r,) float array
        Target mean curvature at ``rows``.
    residual : bool
        Fit the change from the current curvature (module notes).
    accept : bool
        Keep a step only when it lowers the fit's residual (module notes).

    Returns
    -------
    V : (n,3) float64 array, only ``free`` rows changed.
    """
    V = np.array(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    free = np.asarray(free, dtype=np.int64)
    rows = np.asarray(rows, dtype=np.int64)
    H_target = np.asarray(H_target, np.float64)
    if len(free) == 0:
        return V
    E, _, _ = topo.unique_edges(F)
    cap = 0.5 * float(np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1).mean())
    fit = _Fit(F, len(V), rows, free)
    ops = fit.operators(V)                               # the first linearization
    b_fixed = None
    if residual:
        vals0, A0, N0 = ops
        dH = H_target - mean_curvature(V, F)[rows]
        if not dH.any():
            return V
        b_fixed = fit.times(vals0, V) - 2.0 * dH[:, None] * A0[rows, None] * N0[rows]

    def linearize(Vx, o):
        """The Laplacian's fitted values, the normals and the fit's residual at ``Vx``."""
        vals, A, N = o
        b = b_fixed if residual else -2.0 * H_target[:, None] * A[rows, None] * N[rows]
        return vals, N, fit.times(vals, Vx) - b                      # residual (r, 3)

    LR, N, r = linearize(V, ops)
    cost, lam = (float((r * r).sum()) if accept else 0.0), 1.0
    for it in range(iters):
        M, g = fit.normal_system(LR, N, r, normal_only, lam * damping)
        delta = solve_spd(M, -g)
        delta = np.nan_to_num(delta)
        step = np.abs(delta).max() if len(delta) else 0.0
        if step > cap:                                   # trust region: half an edge per step
            delta *= cap / step
        Vt = V.copy()
        if normal_only:
            Vt[free] += delta[:, None] * N[free]
        else:
            Vt[free] += delta.reshape(3, -1).T
        if not accept:
            V = Vt
            if it + 1 < iters:
                LR, N, r = linearize(V, fit.operators(V))
            continue
        LRt, Nt, rt = linearize(Vt, fit.operators(Vt))
        ct = float((rt * rt).sum())
        if np.isfinite(ct) and ct < cost:                # the step lowered the fit: keep it
            V, LR, N, r, cost, lam = Vt, LRt, Nt, rt, ct, max(lam / 2.0, 1.0)
        else:                                            # retry from here, damped harder
            lam *= 4.0
    return V


def paper_deform(V, F, free, H_target, *, transform: str, scale: float, color_threshold: float,
                 max_iters: int, step: float = 1.0):
    """The paper's control-vertex iteration (see module notes).

    Parameters
    ----------
    H_target : (k,) float array, target mean curvature at ``free``.

    Returns
    -------
    V : (n,3) float64 array; iterations : int; controls : list of control counts per iteration.
    """
    import igl

    V = np.array(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    free = np.asarray(free, dtype=np.int64)
    fixed = np.setdiff1d(np.arange(len(V)), free)
    E, _, _ = topo.unique_edges(F)
    lbar = float(np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1).mean())
    target_rgb = curvature_to_color(H_target, transform=transform, scale=scale).astype(int)
    counts, prev = [], None
    it = 0
    for it in range(1, max_iters + 1):
        H = mean_curvature(V, F)[free]
        now = curvature_to_color(H, transform=transform, scale=scale).astype(int)
        ctrl = np.flatnonzero((np.abs(now - target_rgb) > color_threshold).any(1))
        counts.append(int(len(ctrl)))
        if len(ctrl) == 0 or (prev is not None and len(ctrl) >= prev):
            break
        prev = len(ctrl)
        N = vertex_normals(V, F)
        d = np.clip(step * (H_target[ctrl] - H[ctrl]) * lbar ** 2 / 4.0, -0.5 * lbar, 0.5 * lbar)
        c = free[ctrl]
        b = np.concatenate([fixed, c])
        bc = np.concatenate([np.zeros((len(fixed), 3)), d[:, None] * N[c]])
        D = igl.harmonic(V, F, b.astype(np.int64), bc, 2)
        D[fixed] = 0.0
        V = V + D
    return V, it, counts


def smooth_band(V, F, band, *, iters: int = 2, lam: float = 0.5):
    """Uniform Laplacian smoothing of the ``band`` vertices only (where the new surface meets
    the original one); every other vertex stays put."""
    V = np.array(V, dtype=np.float64)
    if len(band) == 0 or iters <= 0:
        return V
    A = topo.vertex_adjacency(F, len(V))
    deg = np.asarray(A.sum(1)).ravel()
    for _ in range(iters):
        avg = (A @ V) / np.maximum(deg, 1)[:, None]
        V[band] += lam * (avg[band] - V[band])
    return V

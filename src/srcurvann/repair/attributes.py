"""Per-vertex attributes (colors, normals, scalars) carried into a repair's new vertices.

The original vertices keep their values bit for bit (the repair never reorders or moves them).
A new vertex gets, per channel, the harmonic interpolation of the values on the hole's boundary
over the fill: the solution of the Laplace equation on the new vertices with the boundary values
fixed (Dirichlet), with cotangent weights clamped at zero, so that, by the discrete maximum
principle, a new value never leaves the range of its hole's boundary values (a color stays a
color the scan had around the hole). Integer channels are rounded back to their dtype.
``normal`` is not interpolated: new vertices get the area-weighted normal of the repaired
surface (libigl), unit length, and the originals keep theirs.

Only the new faces are read (every new vertex's faces are new), so the cost is the fill's size,
not the mesh's.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from srcurvann.mesh import topology as topo


def _positive_cotan(V, F):
    """The cotangent Laplacian with negative edge weights set to zero (rows sum to zero)."""
    import igl

    L = sp.coo_matrix(igl.cotmatrix(V, F))
    off = L.row != L.col
    w = np.maximum(L.data[off], 0.0)
    W = sp.csr_matrix((w, (L.row[off], L.col[off])), shape=L.shape)
    W = W + sp.csr_matrix((np.full(len(V), 1e-12), (np.arange(len(V)), np.arange(len(V)))),
                          shape=L.shape)                 # no isolated rows
    return sp.diags(np.asarray(W.sum(1)).ravel()) - W


def extend_attributes(attributes: dict, V, F, n_original: int) -> dict:
    """Per-vertex attributes for the repaired mesh ``(V, F)`` from those of its first
    ``n_original`` vertices (module notes).

    Parameters
    ----------
    attributes : dict name -> (n_original,) or (n_original, k) array
    V : (N,3) float array, F : (M,3) int array, the repair (originals first)

    Returns
    -------
    dict name -> (N,) or (N, k) array, the input's dtype; rows below ``n_original`` unchanged.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    n, N = int(n_original), len(V)
    out = {}
    new_faces = np.flatnonzero((F >= n).any(1))
    Vs, Fs, vid = topo.submesh(V, F, new_faces) if N > n else (None, None, None)
    for name, a in (attributes or {}).items():
        a = np.asarray(a)
        if len(a) != n:
            raise ValueError(f"attribute '{name}' has {len(a)} rows, the mesh {n} original vertices")
        if N == n:
            out[name] = a.copy()
            continue
        flat = a.reshape(n, -1)
        vals = np.zeros((N - n, flat.shape[1]), dtype=np.float64)
        if name == "normal":
            import igl

            Nn = igl.per_vertex_normals(Vs, Fs, igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_AREA)
            vals = np.nan_to_num(np.asarray(Nn)[vid >= n])
        else:
            vals = _harmonic(Vs, Fs, vid, n, flat.astype(np.float64))
        if a.dtype.kind in "iu":
            info = np.iinfo(a.dtype)
            vals = np.clip(np.rint(vals), info.min, info.max)
        elif a.dtype == np.bool_:
            vals = vals >= 0.5
        ext = np.concatenate([flat, vals.astype(a.dtype)])
        out[name] = ext.reshape((N,) + a.shape[1:])
    return out


def _harmonic(Vs, Fs, vid, n: int, values):
    """Values at the new vertices of the fill ``(Vs, Fs)`` (global ids ``vid``, new ones
    ``>= n``) harmonic from the original ones (``values[vid[i]]`` for ``vid[i] < n``)."""
    L = _positive_cotan(Vs, Fs).tocsr()
    unknown = vid >= n
    known = ~unknown
    u = np.flatnonzero(unknown)
    k = np.flatnonzero(known)
    x_b = values[vid[k]]
    out = np.zeros((len(u), values.shape[1]))
    if len(k) == 0:                                  # a closed component of new faces only
        return out
    Luu = L[u][:, u].tocsc()
    rhs = -(L[u][:, k] @ x_b)
    sol = splu(Luu).solve(np.asarray(rhs))
    lo, hi = x_b.min(0), x_b.max(0)
    return np.clip(sol, lo, hi)


def harmonic_values(V, F, known, values):
    """Values at the unknown vertices of the triangles ``(V, F)`` harmonic from the known ones:
    ``known`` (n,) bool, ``values`` (n, c) (rows of unknown vertices ignored); returns
    ``(n_unknown, c)``, clamped to the known values' range (the maximum principle)."""
    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    known = np.asarray(known, bool)
    values = np.asarray(values, np.float64).reshape(len(V), -1)
    vid = np.where(known, 0, 1) * len(V) + np.arange(len(V))    # unknown ids >= len(V)
    vals = np.zeros((2 * len(V), values.shape[1]))
    vals[np.arange(len(V))[known]] = values[known]
    return _harmonic(V, F, vid, len(V), vals)

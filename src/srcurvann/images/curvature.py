"""Signed mean curvature per vertex from the cotangent Laplacian (libigl).

Paper, "Curvature images for training": each vertex carries its mean curvature, the average of
the principal curvatures. We use the discrete mean-curvature normal of Meyer et al. (2003),
``H n = -(1/2) M^-1 L x``, with ``L`` the cotangent Laplacian and ``M`` the mixed Voronoi mass
matrix (libigl's ``MASSMATRIX_TYPE_VORONOI``, which switches to the triangle-area split on obtuse
triangles), and take its component along the area-weighted vertex normal.

Sign convention: with outward normals, **H > 0 where the surface is convex** (a sphere of radius
``r`` has ``H = 1/r``, a cylinder ``1/(2r)``) and H < 0 where it is concave. Values are in units of
the inverse length of the mesh they are computed on; on a normalized mesh (bounding-box diagonal
1) that is inverse diagonals. The color encoding (``colormap``) shows convex as blue and concave as
red, as the paper's figures do.

Boundary vertices (open patches) have a truncated one-ring, on which the formula is biased; they
get the mean of their interior neighbors' values (0 if they have none).
"""
from __future__ import annotations

import numpy as np

from srcurvann.mesh import topology as topo


def vertex_normals(V, F):
    """Area-weighted unit vertex normals (libigl), 0 where a vertex has none (unreferenced or
    degenerate). ``(n,3)`` float64."""
    import igl

    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    return np.nan_to_num(igl.per_vertex_normals(V, F, igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_AREA))


def mean_curvature(V, F):
    """Signed mean curvature at each vertex of a triangle mesh.

    Parameters
    ----------
    V : (n,3) float array
    F : (m,3) int array
        Consistently oriented; outward for closed meshes.

    Returns
    -------
    H : (n,) float64 array
        Positive on convex regions; 0 on unreferenced vertices.
    """
    import igl

    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    L = igl.cotmatrix(V, F)
    area = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI).diagonal()
    N = vertex_normals(V, F)
    used = area > 0
    Hn = np.zeros_like(V)
    Hn[used] = -0.5 * (L @ V)[used] / area[used, None]
    H = np.einsum("ij,ij->i", Hn, N)
    B = topo.boundary_halfedges(F)
    if len(B):
        on_b = np.zeros(len(V), dtype=bool)
        on_b[B.reshape(-1)] = True
        A = topo.vertex_adjacency(F, len(V))
        inner = (used & ~on_b).astype(np.float64)
        num = A @ (H * inner)
        den = A @ inner
        H[on_b] = np.where(den[on_b] > 0, num[on_b] / np.maximum(den[on_b], 1), 0.0)
    H[~used] = 0.0
    return H

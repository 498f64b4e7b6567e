"""Coarse hole filling (Liepa 2003) through CGAL's Python bindings, and the classical fillers.

``liepa_fill`` triangulates every hole with the minimum-weight triangulation, refines it to the
density of the surrounding surface and fairs it (CGAL's ``triangulate_refine_and_fair_hole``).
The mesh crosses into CGAL as an OFF file, which is much faster than building the Polyhedron
element by element. CGAL keeps the input vertex order and appends the new vertices; it writes
coordinates with 6 significant digits, so the original vertices are restored from the input
exactly (after checking the order really was kept), which is what guarantees that repair never
moves an original vertex, and the new vertices are read at full precision from CGAL's vertex
handles (matched to the file's by position).

A hole CGAL cannot fill (its call fails or leaves the loop open) is closed by a fan around the
loop's centroid instead and reported in ``Fill.warnings``.

CGAL's fairing is not bit-reproducible from call to call (the connectivity is, the new positions
move by about one ULP: its solve sums in an order that follows memory addresses), so the new
vertices are rounded to multiples of ``FILL_QUANTUM`` times the bounding-box diagonal (1.5e-8 of
it): the same input then gives the same bytes except when noise straddles a rounding boundary,
about once in 1e5 meshes.
"""
from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field

import numpy as np

from srcurvann.mesh import topology as topo

FILL_QUANTUM = 2.0 ** -26


@dataclass
class Fill:
    V: np.ndarray                  # (n + k, 3): the input vertices first, in order
    F: np.ndarray                  # (m', 3): the input faces first, then the new ones
    n_original: int                # input vertex count
    m_original: int                # input face count
    holes: list = field(default_factory=list)   # per hole: {"loop", "faces", "vertices"}
    warnings: list = field(default_factory=list)

    @property
    def new_vertices(self):
        return np.arange(self.n_original, len(self.V))

    @property
    def new_faces(self):
        return np.arange(self.m_original, len(self.F))


def _write_off(path, V, F):
    with open(path, "w") as fh:
        fh.write(f"OFF\n{len(V)} {len(F)} 0\n")
        np.savetxt(fh, V, fmt="%.17g")
        np.savetxt(fh, np.c_[np.full(len(F), 3), F], fmt="%d")


def _read_off(path):
    with open(path) as fh:
        tokens = fh.read().split()
    if tokens[0] != "OFF":
        raise ValueError(f"{path}: not an OFF file")
    n, m = int(tokens[1]), int(tokens[2])
    vals = np.array(tokens[4:4 + 3 * n], dtype=np.float64).reshape(n, 3)
    faces = np.array(tokens[4 + 3 * n:4 + 3 * n + 4 * m], dtype=np.int64).reshape(m, 4)
    if (faces[:, 0] != 3).any():
        raise ValueError(f"{path}: CGAL wrote non-triangle faces")
    return vals, faces[:, 1:]


def fan_fill(V, loop):
    """A fan of triangles around the loop's centroid: ``(new_vertex, faces)``. The loop runs
    along the hole's boundary half-edges, so the fan ``(a, b, c)`` with reversed orientation
    matches the surrounding winding."""
    c = V[loop].mean(0)
    k = len(V)
    a, b = loop, np.roll(loop, -1)
    return c, np.stack([b, a, np.full(len(loop), k)], 1)


def _group_holes(F, new_faces, loops):
    """New faces grouped into holes (edge components), each with its boundary loop."""
    holes = []
    if len(new_faces) == 0:
        return holes
    n_c, comp = topo.face_components(F[new_faces])
    vert_loop = np.full(int(F.max()) + 1, -1, dtype=np.int64)     # loop of each loop vertex
    for i, lp in enumerate(loops):
        vert_loop[np.asarray(lp, dtype=np.int64)] = i
    for c in range(n_c):
        faces = new_faces[comp == c]
        li = np.unique(vert_loop[np.unique(F[faces])])
        holes.append({"faces": faces, "loops": [int(i) for i in li if i >= 0]})
    return holes


def liepa_fill(V, F, *, density: float = 2 ** 0.5) -> Fill:
    """Fill every hole of ``(V, F)`` (see module notes).

    ``density`` is CGAL's ``density_control_factor`` (its default, sqrt(2)); smaller values give
    coarser fills (the coarse level of the coarse-to-fine repair).

    Returns
    -------
    Fill, with ``holes[i] = {"loop": loop vertex ids, "faces": new face ids, "vertices": new
    vertex ids}`` in the order of :func:`topology.boundary_loops`.
    """
    import CGAL.CGAL_Polygon_mesh_processing as pmp
    from CGAL.CGAL_Polyhedron_3 import Polyhedron_3

    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    loops = topo.boundary_loops(F)
    warnings = []
    if not loops:
        return Fill(V.copy(), F.copy(), len(V), len(F), [], [])
    with tempfile.TemporaryDirectory(prefix="srcurvann-fill-") as tmp:
        src, dst = os.path.join(tmp, "in.off"), os.path.join(tmp, "out.off")
        _write_off(src, V, F)
        P = Polyhedron_3(src)
        if P.size_of_vertices() != len(V) or P.size_of_facets() != len(F):
            raise ValueError("CGAL could not read the mesh as a polyhedral surface "
                             "(non-manifold or inconsistently oriented input)")
        made = []
        for _ in range(len(loops)):
            border = [h for h in P.halfedges() if h.is_border()]
            if not border:
                break
            vout = []
            pmp.triangulate_refine_and_fair_hole(P, border[0], [], vout, float(density))
            made += vout
        P.write_to_file(dst)
        V2, F2 = _read_off(dst)
        exact = np.array([[v.point().x(), v.point().y(), v.point().z()] for v in made]).reshape(-1, 3)
    n, m = len(V), len(F)
    if len(V2) < n or np.abs(V2[:n] - V).max() > 1e-4 * float(np.ptp(V, 0).max() + 1e-300):
        raise ValueError("CGAL did not keep the input vertex order")
    V2[:n] = V                                    # exact originals (CGAL writes 6 digits)
    if len(exact) and len(V2) > n:                # new vertices at full precision, from CGAL
        from scipy.spatial import cKDTree

        d, j = cKDTree(exact).query(V2[n:])
        if len(np.unique(j)) == len(j) and d.max() < 1e-4:
            V2[n:] = exact[j]
    is_new = ~topo.rows_in(np.sort(F2, 1), np.sort(F, 1))
    F_new = np.concatenate([F, F2[is_new]])
    if len(F_new) != len(F2):
        raise ValueError("a filled hole would repeat an input face: a hole bounded by three "
                         "edges of one triangle (a lone triangle, or a strip of one face) leaves "
                         "nothing to fill")
    # holes CGAL left open: fan fill
    V_out = V2
    for lp in topo.boundary_loops(F_new) if len(topo.boundary_halfedges(F_new)) else []:
        c, fan = fan_fill(V_out, lp)
        V_out = np.vstack([V_out, c])
        F_new = np.concatenate([F_new, fan])
        warnings.append(f"hole with {len(lp)} boundary vertices: CGAL left it open, fan-filled")
    if len(V_out) > n:
        q = FILL_QUANTUM * float(np.linalg.norm(np.ptp(V, 0)) or 1.0)
        V_out[n:] = np.round(V_out[n:] / q) * q
    new_faces = np.arange(m, len(F_new))
    holes = []
    for h in _group_holes(F_new, new_faces, loops):
        verts = np.unique(F_new[h["faces"]])
        holes.append({"loops": [loops[i] for i in h["loops"]], "faces": h["faces"],
                      "vertices": verts[verts >= n]})
    return Fill(V_out, F_new, n, m, holes, warnings)

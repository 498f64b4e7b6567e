"""Turning a loaded mesh into a closed, oriented, manifold, single-component surface, or saying why not.

Paper, "Selection of 3D models": meshes must be watertight, manifold and one component with a
substantial number of polygons. We repair only what is unambiguous and loses no geometry:

- vertices split at UV or normal seams (textured OBJ, e.g. Google Scanned Objects) are welded when
  they coincide within ``merge_tolerance`` times the bounding-box diagonal;
- faces that collapse to a repeated vertex after welding are dropped;
- a non-manifold vertex where two otherwise separate fans touch (a pinch) is split into one
  vertex per fan;
- inconsistent winding on an orientable, edge-manifold mesh is re-oriented by BFS (libigl)
  when ``repair_winding``;
- closed meshes are oriented so that normals point outward (positive volume), the convention the
  curvature sign rests on.

Everything else is a rejection whose reason lists every defect found: open (boundary edges),
non-manifold edges, inconsistent winding, several components (unless ``keep_largest_component``),
zero-area faces, non-finite coordinates, face count outside the range.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from srcurvann.mesh import topology as topo


class Rejected(ValueError):
    """A mesh that fails selection; ``reasons`` lists each defect."""

    def __init__(self, reasons, notes=()):
        self.reasons = list(reasons)
        self.notes = list(notes)
        text = "; ".join(self.reasons)
        if self.notes:
            text += f" (after: {'; '.join(self.notes)})"
        super().__init__(text)


@dataclass
class Cleaned:
    V: np.ndarray
    F: np.ndarray
    genus: int
    notes: list = field(default_factory=list)
    source: np.ndarray | None = None    # (n,) input vertex of every output vertex, so per-vertex
    #                                     attributes (colors, normals) follow the cleaning


def weld_vertices(V, F, tolerance: float):
    """Merge vertices closer than ``tolerance`` (absolute) on a grid; keeps first-seen order.

    Returns
    -------
    V2 : (k,3) float64, F2 : (m,3) int64, source : (k,) int64, the input vertex kept for each
    output vertex (the first of each welded group)
    """
    if tolerance > 0:
        key = np.round(V / tolerance).astype(np.int64)
    else:
        key = V
    srt = np.lexsort((key[:, 2], key[:, 1], key[:, 0]))   # stable: each group's first first
    new = np.ones(len(srt), bool)
    new[1:] = (key[srt[1:]] != key[srt[:-1]]).any(1)
    first = srt[new]                                  # (np.unique(key, axis=0)'s, row-sorted)
    inv = np.empty(len(srt), np.int64)
    inv[srt] = np.cumsum(new) - 1
    order = np.argsort(first, kind="stable")          # unique groups in first-seen order
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return V[first[order]], rank[inv.reshape(-1)][F], first[order]


def defects(rep: topo.TopologyReport, F) -> list:
    """Every topological defect of a mesh as a short phrase (open, non-manifold, winding,
    several components); ``[]`` for a closed manifold one-component mesh."""
    out = []
    if rep.boundary_edges:
        try:
            n_loops = len(topo.boundary_loops(F))
            loops = f" in {n_loops} loop{'s' if n_loops != 1 else ''}"
        except topo.LoopError:
            loops = ""
        out.append(f"open: {rep.boundary_edges} boundary edges{loops}")
    if rep.nonmanifold_edges:
        out.append(f"non-manifold edges: {rep.nonmanifold_edges}")
    if rep.nonmanifold_vertices:
        out.append(f"non-manifold vertices: {rep.nonmanifold_vertices}")
    if rep.inconsistent_edges:
        out.append(f"inconsistent winding: {rep.inconsistent_edges} edges")
    if rep.components > 1:
        out.append(f"several components: {rep.components}")
    return out


def repair_unambiguous(V, F, *, repair_winding: bool, merge_tolerance: float,
                       min_face_area: float):
    """The repairs that lose no geometry (module notes: weld, drop collapsed and unreferenced,
    split pinches, re-orient), shared by ``select``, ``srcurvann check`` and ``srcurvann repair``.

    Returns
    -------
    V, F, notes (each repair made), rep (the topology report of the result), source (the input
    vertex of every output vertex)

    Raises
    ------
    Rejected
        For non-finite coordinates, a degenerate bounding box, no faces, zero-area faces.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    notes = []
    if not np.isfinite(V).all():
        raise Rejected([f"NaN or infinite coordinates: {int((~np.isfinite(V)).any(1).sum())} vertices"])
    used = V[np.unique(F)]
    diag = float(np.linalg.norm(used.max(0) - used.min(0)))
    if not np.isfinite(diag) or diag <= 0:
        raise Rejected(["degenerate geometry: zero or non-finite bounding box"])
    n0 = len(V)
    V, F, src = topo.remove_unreferenced(V, F)
    if len(V) < n0:
        notes.append(f"dropped {n0 - len(V)} unreferenced vertices")
    n1 = len(V)
    V, F, kept = weld_vertices(V, F, merge_tolerance * diag)
    src = src[kept]
    if len(V) < n1:
        notes.append(f"welded {n1 - len(V)} duplicate vertices")
    collapsed = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 0] == F[:, 2])
    if collapsed.any():
        F = F[~collapsed]
        notes.append(f"dropped {int(collapsed.sum())} collapsed faces")
    if len(F) == 0:
        raise Rejected(["degenerate geometry: no faces left after welding"])
    V, F, kept = topo.remove_unreferenced(V, F)
    src = src[kept]
    tiny = topo.face_areas(V, F) < min_face_area * diag**2
    if tiny.any():
        raise Rejected([f"degenerate geometry: {int(tiny.sum())} zero-area faces"])
    rep = topo.topology_report(F, len(V))
    if rep.nonmanifold_vertices and not rep.nonmanifold_edges:
        k = rep.nonmanifold_vertices
        V, F, kept = topo.split_nonmanifold_vertices(V, F)
        src = src[kept]
        notes.append(f"split {k} non-manifold (pinched) vertices")
        rep = topo.topology_report(F, len(V))
    if rep.inconsistent_edges and repair_winding and not rep.nonmanifold_edges:
        import igl

        F2, _ = igl.bfs_orient(F)
        rep2 = topo.topology_report(F2, len(V))
        if rep2.inconsistent_edges == 0:
            notes.append(f"re-oriented faces ({rep.inconsistent_edges} inconsistent edges)")
            F, rep = np.asarray(F2, dtype=np.int64), rep2
            if topo.signed_volume(V, F) < 0:       # BFS keeps an arbitrary seed's orientation
                F = F[:, ::-1].copy()
    return V, F, notes, rep, src


REPAIRABLE = ("open:", "several components")      # the defects srcurvann repair handles


def clean_for_repair(V, F, *, repair_winding: bool, merge_tolerance: float,
                     min_face_area: float) -> Cleaned:
    """The same cleaning as :func:`clean_mesh` for a mesh to repair: holes and several
    components are accepted, every other defect is a :class:`Rejected` with ``check``'s words."""
    V, F, notes, rep, src = repair_unambiguous(V, F, repair_winding=repair_winding,
                                               merge_tolerance=merge_tolerance,
                                               min_face_area=min_face_area)
    why = [d for d in defects(rep, F) if not d.startswith(REPAIRABLE)]
    if why:
        raise Rejected(why, notes)
    genus = -1 if rep.genus is None else int(rep.genus)      # undefined for an open mesh
    return Cleaned(V=V, F=np.ascontiguousarray(F), genus=genus, notes=notes, source=src)


def clean_mesh(V, F, *, min_faces: int, max_faces: int, keep_largest_component: bool,
               repair_winding: bool, merge_tolerance: float, min_face_area: float) -> Cleaned:
    """Repair the unambiguous defects of ``(V, F)`` and check the selection criteria.

    Parameters
    ----------
    V : (n,3) float array
    F : (m,3) int array
    min_faces, max_faces : int
        Accepted face-count range, inclusive, counted after cleaning.
    keep_largest_component : bool
        Keep the component with most faces instead of rejecting several components.
    repair_winding : bool
        Re-orient inconsistent winding when the mesh is orientable.
    merge_tolerance : float
        Weld distance relative to the bounding-box diagonal.
    min_face_area : float
        Faces with area below this times the squared diagonal count as degenerate.

    Returns
    -------
    Cleaned
        ``V``, ``F`` (outward oriented, closed, manifold, one component), ``genus`` and ``notes``
        naming each repair made.

    Raises
    ------
    Rejected
        With every defect that remains.
    """
    if len(np.asarray(F)) > max_faces:
        raise Rejected([f"too many faces: {len(F)} > max_faces {max_faces}"])
    V, F, notes, rep, _ = repair_unambiguous(V, F, repair_winding=repair_winding,
                                             merge_tolerance=merge_tolerance,
                                             min_face_area=min_face_area)
    if rep.components > 1 and keep_largest_component:
        _, label = topo.face_components(F, len(V))
        big = np.argmax(np.bincount(label))
        notes.append(f"kept the largest of {rep.components} components")
        V, F, _ = topo.remove_unreferenced(V, F[label == big])
        rep = topo.topology_report(F, len(V))

    reasons = defects(rep, F)
    if not min_faces <= len(F) <= max_faces:
        reasons.append(f"face count {len(F)} outside [{min_faces}, {max_faces}]")
    if reasons:
        raise Rejected(reasons, notes)
    if topo.signed_volume(V, F) < 0:
        F = F[:, ::-1].copy()
        notes.append("flipped all faces to point outward")
    return Cleaned(V=V, F=np.ascontiguousarray(F), genus=int(rep.genus), notes=notes)

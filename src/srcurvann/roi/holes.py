"""The holes of a mesh before any work: their sizes, and which ones a repair fills.

A hole is a boundary loop (:func:`srcurvann.mesh.topology.boundary_loops`, longest first; its
position in that list is the hole's id everywhere: ``srcurvann holes``, the repair's report,
``summary.csv``). Per hole:

- ``edges``: boundary edges (= boundary vertices);
- ``perimeter``: the loop's length;
- ``diameter``: the largest distance between two of its vertices (exact up to 4,000 vertices;
  above, the best of a few farthest-point sweeps, a lower bound that is exact for convex loops);
- ``area``: approximate, the norm of the loop's vector area ``|1/2 sum p_i x p_{i+1}|``, which is
  the area of a planar hole and of the hole's projection on its best plane otherwise.

Lengths are in the mesh's own units; the ``_rel`` columns divide them by the bounding-box
diagonal (areas by its square), the units of ``--max-hole-diameter``.

Selection, with the flags hole fillers use (MeshLab's "max size to be closed", CGAL's
``max_hole_size``): ``max_edges`` leaves holes with more boundary edges open, ``max_diameter``
those wider than that fraction of the diagonal, and ``keep_border`` the loop with the longest
perimeter, which on an open scan is its outer border. Every hole left open gets its reason.
"""
from __future__ import annotations

import numpy as np

COLUMNS = ("hole", "edges", "perimeter", "diameter", "area", "diameter_rel", "area_rel")


def point_diameter(P) -> float:
    """The largest distance between two of the points ``P`` (module notes)."""
    if len(P) <= 4000:
        best = 0.0
        for i in range(0, len(P), 512):            # chunks: at most 512 x 4000 distances
            d = np.sum((P[i:i + 512, None] - P[None]) ** 2, -1)
            best = max(best, float(d.max()))
        return best ** 0.5
    best, a = 0.0, 0
    for _ in range(4):                              # farthest-point sweeps
        d = np.sum((P - P[a]) ** 2, 1)
        b = int(np.argmax(d))
        if d[b] <= best:
            break
        best, a = float(d[b]), b
    return best ** 0.5


def vector_area(P):
    """The vector area ``1/2 sum p_i x p_{i+1}`` of the closed polygon ``P`` ``(b,3)`` (taken
    about its centroid): ``(3,)``, along the normal its order turns around, as long as the area
    of its projection on the plane across it. By Stokes, a surface bounded by the loop has the
    same vector area."""
    P = np.asarray(P, np.float64)
    c = P.mean(0) if len(P) else np.zeros(3)
    return 0.5 * np.cross(P - c, np.roll(P, -1, 0) - c).sum(0)


def hole_table(V, loops) -> list:
    """One row (a dict of :data:`COLUMNS`) per loop, in the loops' order.

    Parameters
    ----------
    V : (n,3) float array, the mesh's vertices
    loops : list of int arrays, :func:`~srcurvann.mesh.topology.boundary_loops`
    """
    V = np.asarray(V, dtype=np.float64)
    diag = float(np.linalg.norm(np.ptp(V, 0))) or 1.0
    rows = []
    for i, lp in enumerate(loops):
        P = V[np.asarray(lp, dtype=np.int64)]
        Q = np.roll(P, -1, axis=0)
        perimeter = float(np.linalg.norm(Q - P, axis=1).sum())
        area = float(np.linalg.norm(vector_area(P)))
        diameter = point_diameter(P)
        rows.append({"hole": i, "edges": int(len(lp)), "perimeter": perimeter,
                     "diameter": diameter, "area": area, "diameter_rel": diameter / diag,
                     "area_rel": area / diag ** 2})
    return rows


def select_holes(table, *, max_edges=None, max_diameter=None, keep_border: bool = False,
                 touching=None, loops=None):
    """Which holes to fill.

    Parameters
    ----------
    table : :func:`hole_table` rows
    max_edges : int, optional
        Leave holes with more boundary edges open.
    max_diameter : float, optional
        Leave holes wider than this fraction of the bounding-box diagonal open.
    keep_border : bool
        Leave the hole with the longest perimeter open (an open scan's border).
    touching : (n,) bool array, optional
        Fill only the holes whose boundary (``loops``, by hole id) has a vertex where it is
        True, such as a selection in a modelling tool; the others stay open.

    Returns
    -------
    fill : list of hole ids to fill, in order
    skipped : dict ``{hole id: reason}``
    """
    skipped = {}
    if keep_border and table:
        border = max(table, key=lambda r: (r["perimeter"], -r["hole"]))
        skipped[border["hole"]] = (f"the border (longest boundary, {border['edges']} edges, "
                                   f"perimeter {border['perimeter']:.4g}): --keep-border")
    for r in table:
        if r["hole"] in skipped:
            continue
        if touching is not None and not touching[loops[r["hole"]]].any():
            skipped[r["hole"]] = "not touching the selection (--holes-touching)"
        elif max_edges is not None and r["edges"] > max_edges:
            skipped[r["hole"]] = f"{r['edges']} boundary edges, more than max_hole_edges={max_edges}"
        elif max_diameter is not None and r["diameter_rel"] > max_diameter:
            skipped[r["hole"]] = (f"diameter {r['diameter_rel']:.4g} of the diagonal, more than "
                                  f"max_hole_diameter={max_diameter:g}")
    return [r["hole"] for r in table if r["hole"] not in skipped], skipped

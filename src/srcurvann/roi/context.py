"""A filled hole's context and its region of interest (ROI), in the paper's "Mesh repair" steps 2-3.

- *Context*: the faces within ``max_rings + CURVATURE_RINGS`` rings of a hole's new faces, cut
  once from a vertex-to-face index of the fill (:func:`hole_context`). Everything a hole's repair
  reads lies in it, so a hole costs the same in a 10 k-face and a 10 M-face mesh.
- *ROI*: the new faces plus rings of original faces, grown until the original part's area is
  ``context`` times the hole's (at most ``max_rings`` rings, at least one), shrunk again ring by
  ring while the union is not a topological disk (:func:`hole_roi`).

The mean curvature of a vertex reads its one ring, and a boundary vertex's reads its neighbours'
(:mod:`srcurvann.images.curvature`), so ``CURVATURE_RINGS = 2`` more rings make every ROI
vertex's curvature on the context exactly the whole mesh's.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from srcurvann.images.segment import why_not_disk
from srcurvann.mesh import topology as topo

CURVATURE_RINGS = 2


@dataclass(frozen=True)
class RoiSettings:
    """How a hole's ROI is cut: ``repair.{context, max_rings, max_hole_fraction}``."""
    context: float
    max_rings: int
    max_hole_fraction: float

    @classmethod
    def from_config(cls, cfg) -> "RoiSettings":
        r = cfg.repair
        return cls(context=r.context, max_rings=r.max_rings, max_hole_fraction=r.max_hole_fraction)


@dataclass
class HoleContext:
    """One filled hole and its surroundings, cut from a fill: everything its repair reads, in
    local ids (``vid``/``fid`` give the fill's global ids, both sorted)."""
    V: np.ndarray              # (k,3) positions
    F: np.ndarray              # (t,3) local faces
    vid: np.ndarray            # (k,) global vertex ids
    fid: np.ndarray            # (t,) global face ids
    hole_faces: np.ndarray     # local ids of the hole's new faces
    free: np.ndarray           # local ids of the hole's new vertices
    loop: np.ndarray           # local ids of the hole's boundary loop vertices
    loops: list                # the hole's boundary loops (global ids)
    m_original: int            # global faces below this id are original surface


@dataclass
class ROI:
    """A hole's region of interest: a topological disk of the context, in local ids."""
    faces: np.ndarray          # ROI faces (ids in the filled mesh)
    vid: np.ndarray            # ROI vertices (global ids), local i is global vid[i]
    V: np.ndarray
    F: np.ndarray              # local faces
    free: np.ndarray           # local ids of this hole's new vertices
    ring: np.ndarray           # local ids of the hole's boundary loop vertices
    start: int                 # local id of the boundary vertex placed first on the circle
    rings: int
    m_original: int = 0        # faces below this id are original surface
    loops: list = field(default_factory=list)   # the hole's boundary loops (global ids)
    ctx: HoleContext | None = None              # the context it was cut from
    ctx_ids: np.ndarray | None = None           # local i is the context's vertex ctx_ids[i]


def hole_context(fill, Vc, hole: dict, vf, rings: int) -> HoleContext:
    """The faces of ``fill`` within ``rings`` rings of ``hole``'s new faces, at positions ``Vc``;
    ``vf`` is :func:`~srcurvann.mesh.topology.vertex_faces` of ``fill.F`` (built once per fill).
    Work proportional to the context, never to the mesh."""
    fid = topo.grow_faces(fill.F, vf, hole["faces"], rings)[-1]
    Vs, Fs, vid = topo.submesh(Vc, fill.F, fid)
    loop_v = np.unique(np.concatenate([np.asarray(lp) for lp in hole["loops"]])) \
        if hole["loops"] else np.zeros(0, np.int64)
    free, loop = topo.local_ids(vid, hole["vertices"]), topo.local_ids(vid, loop_v)
    return HoleContext(V=Vs, F=Fs, vid=vid, fid=fid,
                       hole_faces=np.searchsorted(fid, np.asarray(hole["faces"], np.int64)),
                       free=free[free >= 0], loop=loop[loop >= 0], loops=list(hole["loops"]),
                       m_original=fill.m_original)


def hole_roi(ctx: HoleContext, *, context: float, max_rings: int):
    """The region of interest of one filled hole (module notes), or ``(None, reason)``."""
    area = topo.face_areas(ctx.V, ctx.F)
    vf = topo.vertex_faces(ctx.F, len(ctx.V))
    cur = np.unique(ctx.hole_faces)
    hole_area = float(area[cur].sum())
    levels = [cur]
    for _ in range(max_rings):
        cur = np.unique(topo.gather_rows(*vf, np.unique(ctx.F[cur])))
        levels.append(cur)
        if float(area[cur].sum()) - hole_area >= context * hole_area:
            break
    why = "no ring"
    for rings in range(len(levels) - 1, 0, -1):
        faces = levels[rings]
        Vs, Fs, cid = topo.submesh(ctx.V, ctx.F, faces)
        why = why_not_disk(Fs)
        if why is None:
            free, ring = topo.local_ids(cid, ctx.free), topo.local_ids(cid, ctx.loop)
            gv = ctx.vid[cid]
            outer = topo.boundary_loops(Fs)[0]
            start = int(outer[np.argmin(gv[outer])])
            return ROI(ctx.fid[faces], gv, Vs, Fs, free[free >= 0], ring[ring >= 0], start, rings,
                       m_original=ctx.m_original, loops=ctx.loops, ctx=ctx, ctx_ids=cid), None
    return None, f"region of interest is not a disk ({why})"


def why_keep_coarse(hole: dict, n: int, max_hole_fraction: float, min_new_vertices: int = 0):
    """Why a filled hole keeps its coarse fill before any ROI is cut (several loops, too large,
    nothing to move, fewer new vertices than ``min_new_vertices``), or None."""
    n_b = sum(len(lp) for lp in hole["loops"])
    if len(hole["loops"]) != 1:
        return f"{len(hole['loops'])} boundary loops"
    if n_b > max_hole_fraction * n:
        return (f"{n_b} boundary vertices, more than repair.max_hole_fraction="
                f"{max_hole_fraction} of {n}")
    if len(hole["vertices"]) == 0:
        return "no new vertex to move"
    if len(hole["vertices"]) < min_new_vertices:
        return (f"{len(hole['vertices'])} new vertices, fewer than "
                f"repair.min_new_vertices={min_new_vertices}")
    return None


def hole_flat_angle(V, F, vf, loop, m_original: int) -> float:
    """How far from one plane the surface around a hole is: the largest angle between the
    normal of an input face touching the hole's loop and those faces' area-weighted mean normal.

    Why: a hole inside a flat face (a scanned base, a CAD face, a cut) holds nothing its ring
    does not show, and Liepa's fill of it is that plane; a prior trained mostly on round shapes
    puts a dome there (docs/prior.md, "The flat-hole guard"). Work is the loop's ring.

    Parameters
    ----------
    V : (n, 3) float array
        The filled mesh's vertices.
    F : (m, 3) int array
        Its faces; ``F[:m_original]`` are the input's.
    vf : tuple
        :func:`~srcurvann.mesh.topology.vertex_faces` of ``F``.
    loop : (k,) int array
        The hole's boundary loop (vertex ids).
    m_original : int
        The count of input faces.

    Returns
    -------
    float
        Degrees; ``inf`` when no input face with area touches the loop.
    """
    fid = np.unique(topo.gather_rows(*vf, np.asarray(loop, np.int64)))
    fid = fid[fid < m_original]
    if len(fid) == 0:
        return float("inf")
    tri = np.asarray(V, np.float64)[np.asarray(F)[fid]]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])      # twice the area, as length
    length = np.linalg.norm(n, axis=1)
    keep = length > 1e-12 * max(float(length.max()), 1e-300)
    if not keep.any():
        return float("inf")
    mean = n[keep].sum(0)
    if np.linalg.norm(mean) == 0:
        return float("inf")
    mean /= np.linalg.norm(mean)
    cos = (n[keep] / length[keep, None]) @ mean
    return float(np.degrees(np.arccos(np.clip(cos.min(), -1.0, 1.0))))


def hole_record(hi: int, hole: dict) -> dict:
    """The report's record of filled hole ``hi``: its loop, size and ``deformed=False``."""
    return {"hole": hi, "loop_index": int(hole.get("loop_index", hi)),
            "edges": int(sum(len(lp) for lp in hole["loops"])),
            "new_vertices": int(len(hole["vertices"])), "new_faces": int(len(hole["faces"])),
            "deformed": False}


def hole_rois(fill, Vc, n, rs: RoiSettings):
    """Every hole of ``fill`` (``n`` original vertices) with its ROI on the positions ``Vc``: yields
    ``(record, roi)`` with ``roi`` None and ``record["reason"]`` set for a hole that keeps its
    coarse fill (several loops, too large, nothing to move, no disk). Cost per hole is local."""
    vf = topo.vertex_faces(fill.F, len(fill.V))
    for hi, hole in enumerate(fill.holes):
        rec = hole_record(hi, hole)
        why = why_keep_coarse(hole, n, rs.max_hole_fraction)
        roi = None
        if why is None:
            ctx = hole_context(fill, Vc, hole, vf, rs.max_rings + CURVATURE_RINGS)
            roi, why = hole_roi(ctx, context=rs.context, max_rings=rs.max_rings)
        if roi is None:
            rec["reason"] = why
        yield rec, roi

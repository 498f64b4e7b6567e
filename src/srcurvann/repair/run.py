"""The one repair path, shared by ``srcurvann repair``, :func:`srcurvann.repair` and the repair
stage: which model serves (:func:`resolve_model`), image sources by name (:func:`make_source`),
and a mesh's clean-repair-attributes pass (:func:`repair_arrays`); beside it the classical
baselines and the per-mesh shape completions that the benchmark stage compares.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from srcurvann.repair.core import repair_mesh
from srcurvann.repair.settings import RepairSettings
from srcurvann.roi.image import RenderSettings
from srcurvann.roi.source import ImageInpainting, LearnedOffset, OffsetOracle, Oracle

BASELINES = ("liepa", "meshfix", "spsr", "pymeshlab_close_holes")
COMPLETION = ("point2mesh", "sal")          # learned per-mesh shape completion (completion.py)
DEFAULT_INPAINTER = "curvunet"
NONE = "none"          # no image source: the coarse fill alone (Liepa's, CGAL), checked the same


class RepairError(ValueError):
    """A mesh whose repair failed, or (:class:`BadMesh`) that cannot be repaired."""


class BadMesh(RepairError):
    """A mesh that cannot be repaired: unreadable, or a defect other than holes."""


@dataclass
class RepairReport:
    """What a repair did, hole by hole.

    ``holes``: one dict per boundary loop of the cleaned input, by hole id (longest first):
    ``hole``, ``edges``, ``perimeter``, ``diameter``, ``area`` (and their ``_rel`` versions, see
    :mod:`srcurvann.roi.holes`), ``status`` (``deformed``: filled and shaped by the image source;
    ``filled``: the coarse fill kept; ``skipped``: left open), ``reason`` and ``new_vertices``.
    ``records``: the repair's own record of each filled hole
    (:class:`srcurvann.repair.core.RepairResult`). ``removed``: the faces the input's defects
    cost, by kind (:mod:`srcurvann.repair.defects`), and ``defect_holes`` the holes they opened.
    ``checks``: the output's one check (manifold, oriented, closed but for the holes left
    open). ``crossed``: the input faces removed because fills crossed them (``faces``,
    ``area``; :mod:`srcurvann.repair.resolve`), and of them ``joined_faces`` cut or removed by
    the union of ``joined_parts`` parts (:mod:`srcurvann.repair.join`). ``probe``: the probe gate's record
    (:func:`srcurvann.repair.gate.probe_gain`), None when it did not run."""

    holes: list = field(default_factory=list)
    source: str = ""
    warnings: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    seconds: float = 0.0
    new_vertices: int = 0
    probe: dict | None = None
    records: list = field(default_factory=list)
    removed: dict = field(default_factory=dict)     # faces removed as defects, by kind
    defect_holes: int = 0                           # holes those removals opened
    checks: dict = field(default_factory=dict)      # the output's check (validate.output_checks)
    crossed: dict = field(default_factory=dict)     # input faces removed where fills crossed
    #                                                 them: "faces", "area" (input units)
    new_vertex: np.ndarray | None = None            # (n',) bool, the output's new vertices
    filled_face: np.ndarray | None = None           # (m',) bool, the output's fill faces
    loops: list = field(default_factory=list)       # each hole's boundary loop (by hole id)

    def count(self, status: str) -> int:
        return sum(1 for h in self.holes if h["status"] == status)

    @property
    def filled(self) -> int:
        """Holes closed (deformed or with the coarse fill kept)."""
        return self.count("deformed") + self.count("filled")


def resolve_model(inpainter: str | None = None, checkpoint=None, models=None):
    """Which model serves a repair: ``(name, model file or None, description)``.

    ``checkpoint`` when given; else, for a learned ``inpainter`` (default ``curvunet``), its model
    in the ``models`` folder when one is named (:func:`srcurvann.inpaint.base.model_file`), else
    the shipped weights. Never what the working directory holds. ``none`` is no source at all:
    the coarse fill alone. Without any shipped model the
    default is the identity source; a named network without weights is an error."""
    from srcurvann.inpaint.base import CLASSICAL, model_file, shipped_model

    name = inpainter or DEFAULT_INPAINTER
    if name == NONE:
        return name, None, "none (the coarse fill alone)"
    if name in CLASSICAL:
        return name, None, name
    if checkpoint is not None:
        return name, Path(checkpoint), f"{name} ({checkpoint})"
    if models is not None:
        path = model_file(models, name)
        return name, path, f"{name} ({path})"
    ship = shipped_model(name)
    if ship is not None:
        return name, ship, f"{name} (shipped weights {ship})"
    if inpainter is None:
        return "identity", None, "identity (no shipped model)"
    raise ValueError(f"no shipped weights for '{name}'; pass --checkpoint or --models")


def make_source(name: str, render: RenderSettings, *, gt=None, checkpoint=None, models=None):
    """The image source called ``name``: ``oracle`` or ``offset_oracle`` (need ``gt = (Vg, Fg,
    perforation record)``), an inpainter, its model found by :func:`resolve_model` (a network of
    offsets becomes a :class:`~srcurvann.roi.source.LearnedOffset`), or None for ``none`` (the
    coarse fill alone)."""
    from srcurvann.inpaint import get_inpainter

    if name in ("oracle", "offset_oracle"):
        if gt is None:
            raise ValueError(f"the {name} needs the ground truth (benchmark meshes only)")
        return (Oracle if name == "oracle" else OffsetOracle).from_record(*gt, render)
    name, path, _ = resolve_model(name, checkpoint, models)
    if name == NONE:
        return None
    inp = get_inpainter(name, checkpoint=path)
    if inp.field == "offset":
        return LearnedOffset(inp, render)
    return ImageInpainting(inp)


def clean_input(V, F, settings: RepairSettings, *, name: str = "mesh"):
    """Make a mesh repairable (``settings.clean``): by default what a manifold, consistently
    oriented surface cannot keep is removed and becomes part of a hole
    (:func:`srcurvann.repair.defects.make_repairable`); with ``strict``, ``srcurvann check``'s
    cleaning, which refuses any defect but holes and several components. Returns an object with
    ``V``, ``F``, ``source`` (the input vertex of each output vertex), ``notes`` and ``removed``
    (faces removed by kind). Raises :class:`BadMesh` naming ``name``."""
    from srcurvann.dataset.clean import Rejected, clean_for_repair
    from srcurvann.repair.defects import Repairable, make_repairable

    c = settings.clean
    try:
        if c.strict:
            r = clean_for_repair(np.asarray(V, np.float64), np.asarray(F, np.int64),
                                 repair_winding=c.repair_winding,
                                 merge_tolerance=c.merge_tolerance, min_face_area=c.min_face_area)
            return Repairable(r.V, r.F, r.source, list(r.notes), {}, np.zeros(0, np.int64))
        return make_repairable(V, F, merge_tolerance=c.merge_tolerance,
                               min_face_area=c.min_face_area,
                               min_component_faces=c.min_component_faces)
    except Rejected as exc:
        how = ("only holes in a manifold, consistently oriented mesh can be repaired with "
               "--strict (see `srcurvann check`)" if c.strict else "nothing to repair")
        raise BadMesh(f"{name}: {exc}; {how}") from exc


def repair_arrays(V, F, source, settings: RepairSettings, *, attributes=None, name: str = "mesh",
                  desc: str = "", progress: bool = False, images: bool = False,
                  touching: str | None = None):
    """Clean, repair and extend the per-vertex attributes of one mesh: the one repair path.

    Parameters
    ----------
    V : (n,3) float array
    F : (m,3) int array
    source : ImageSource or None (Liepa's fill)
    attributes : dict of (n, ...) arrays, optional; they follow the cleaning's vertex mapping
        and are extended to the new vertices (:mod:`srcurvann.repair.attributes`)
    name : str, the mesh's name in error messages
    images : bool, keep each hole's curvature images in its record (for a report)
    touching : str, optional, the name of a per-vertex attribute: only the holes whose boundary
        has a vertex where it is nonzero are repaired, the others stay open (a selection made
        in another tool, as the Blender add-on sends it); the attribute is not written back

    Returns
    -------
    V2, F2, attributes2, report (:class:`RepairReport`)

    Raises
    ------
    BadMesh
        A defect other than holes (the cleaning's words, as ``srcurvann check`` says them).
    RepairError
        The repair failed.
    """
    from srcurvann.repair.attributes import extend_attributes

    t0 = time.perf_counter()
    cl = clean_input(V, F, settings, name=name)
    attrs = {k: np.asarray(a)[cl.source] for k, a in (attributes or {}).items()}
    sel = None
    if touching is not None:
        if touching not in attrs:
            raise BadMesh(f"{name}: no per-vertex property '{touching}' to choose the holes by "
                          f"(it has {', '.join(sorted(attrs)) or 'none'})")
        sel = np.asarray(attrs.pop(touching)).reshape(len(cl.V), -1).any(1)
    try:
        r = repair_mesh(cl.V, cl.F, source, settings, progress=progress, loops=cl.loops,
                        images=images, touching=sel)
    except (ValueError, RuntimeError) as exc:
        raise RepairError(f"{name}: {exc}") from exc
    attrs2 = extend_attributes(attrs, r.V, r.F, r.n_original)
    report = RepairReport(source=desc, warnings=list(r.warnings), notes=list(cl.notes),
                          new_vertices=int(len(r.V) - r.n_original), probe=r.probe,
                          records=r.holes, removed=dict(cl.removed), checks=dict(r.checks),
                          crossed={"faces": r.removed_faces, "area": r.removed_area,
                                   "joined_faces": r.joined.get("faces", 0),
                                   "joined_parts": r.joined.get("parts", 0)},
                          new_vertex=np.arange(len(r.V)) >= r.n_original,
                          filled_face=np.asarray(r.filled, bool), loops=list(r.loops))
    if cl.removed and len(cl.touched):
        from srcurvann.mesh import topology as topo

        on = np.zeros(len(cl.V), bool)
        on[cl.touched] = True
        loops = cl.loops if cl.loops is not None else topo.boundary_loops(cl.F)
        report.defect_holes = int(sum(bool(on[lp].any()) for lp in loops))
    by_loop = {h["loop_index"]: h for h in r.holes if not h.get("open")}
    secs = r.seconds.get("holes", {})
    skipped = {s["loop_index"]: s["reason"] for s in r.skipped}
    for row in r.table:
        rec = dict(row)
        h = by_loop.get(row["hole"])
        if h is None:
            rec.update(status="skipped", reason=skipped.get(row["hole"], ""), new_vertices=0)
        else:
            rec.update(status="deformed" if h["deformed"] else "filled",
                       reason=h.get("reason", ""), new_vertices=h["new_vertices"],
                       seconds=round(secs.get(h["hole"], 0.0), 4))
        report.holes.append(rec)
    report.seconds = time.perf_counter() - t0
    return r.V, r.F, attrs2, report


def run_completion(name: str, V, F, cfg):
    """SAL or Point2Mesh with their params, seeded by ``seed``, stopping at ``completion_budget``
    times ``repair.time_limit_s`` (the hard limit stays the stage's alarm): ``(V, F, info)``."""
    from srcurvann.core.config import to_kwargs
    from srcurvann.repair import completion

    r = cfg.repair
    kw = to_kwargs(getattr(r, name))
    return getattr(completion, name)(np.asarray(V, np.float64), np.asarray(F, np.int64),
                                     seed=int(cfg.seed), seconds=r.completion_budget * r.time_limit_s,
                                     **kw)


def run_baseline(name: str, V, F, settings: RepairSettings):
    """A classical repair: ``(V, F, notes)``; ``liepa`` is the coarse fill alone."""
    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    if name == "liepa":
        r = repair_mesh(V, F, None, settings)
        return r.V, r.F, r.warnings
    if name == "meshfix":
        import pymeshfix

        mf = pymeshfix.MeshFix(V, F)
        mf.repair()
        return np.asarray(mf.points, np.float64), np.asarray(mf.faces, np.int64), []
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(V, F))
    if name == "pymeshlab_close_holes":
        ms.meshing_close_holes(maxholesize=len(F), newfaceselected=False)
    elif name == "spsr":
        ms.compute_normal_per_vertex()
        # one thread: its OpenMP team spins badly when other processes share the cores
        ms.generate_surface_reconstruction_screened_poisson(depth=8, preclean=True, threads=1)
    else:
        raise ValueError(f"unknown repair method '{name}'")
    m = ms.current_mesh()
    return np.asarray(m.vertex_matrix(), np.float64), np.asarray(m.face_matrix(), np.int64), []


def run_method(method: str, V, F, cfg, *, gt=None, checkpoint=None, models=None):
    """Repair with ``method`` (a baseline, a completion, ``oracle`` or an inpainter name, through
    :func:`repair_arrays`); returns ``(V, F, info)`` with ``info`` holding seconds, warnings and
    per-hole records."""
    t0 = time.perf_counter()
    if method in COMPLETION:
        V2, F2, info = run_completion(method, V, F, cfg)
        info["holes"] = []
    elif method in BASELINES:
        V2, F2, notes = run_baseline(method, V, F, RepairSettings.from_config(cfg))
        info = {"warnings": list(notes), "holes": []}
    else:
        settings = RepairSettings.from_config(cfg)
        src = make_source(method, settings.render, gt=gt, checkpoint=checkpoint, models=models)
        V2, F2, _, rep = repair_arrays(V, F, src, settings, name=method)
        info = {"warnings": rep.warnings, "holes": rep.records}
    info["seconds"] = time.perf_counter() - t0
    info["method"] = method
    return V2, F2, info

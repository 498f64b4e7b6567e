"""The Python API and the per-file work behind ``srcurvann repair`` and ``srcurvann holes``.

    import srcurvann
    repaired, report = srcurvann.repair(mesh)                 # a trimesh.Trimesh, or (V, F)
    repaired, report = srcurvann.repair((V, F), max_hole_edges=200, keep_border=True)

Options are the command line's flags (:data:`OPTIONS`); every other value comes from the
package's bundled params (:func:`srcurvann.core.config.package_params`), never from a
``params.yaml`` in the working directory, unless ``params=`` names a file. A mesh is cleaned
exactly as ``srcurvann check`` cleans it (weld duplicates, drop unreferenced vertices, split
pinches, re-orient), and its per-vertex attributes follow the cleaning; holes and several
components are what a repair handles, any other defect is a :class:`RepairError`.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

OPTIONS = ("inpainter", "checkpoint", "deform", "max_hole_edges", "max_hole_diameter",
           "keep_border", "probes", "params", "overrides", "models", "metrics", "progress")
# Without a model of the user's: the shipped learned prior (CurvUNet, srcurvann/models/; its model
# card has the dev-set table: it beats the identity source there), else the identity source, the
# best classical one that measured no worse than Liepa on the dev set.
DEFAULT_SOURCE = "identity"
SUMMARY_COLUMNS = ("file", "output", "status", "holes_found", "holes_filled", "holes_deformed",
                   "holes_skipped", "new_vertices", "seconds", "source", "reason")


class RepairError(ValueError):
    """A mesh whose repair failed, or (:class:`BadMesh`) that cannot be repaired."""


class BadMesh(RepairError):
    """A mesh that cannot be repaired: unreadable, or a defect other than holes."""


@dataclass
class RepairReport:
    """What a repair did, hole by hole.

    ``holes``: one dict per boundary loop of the cleaned input, by hole id (longest first):
    ``hole``, ``edges``, ``perimeter``, ``diameter``, ``area`` (and their ``_rel`` versions,
    see :mod:`srcurvann.repair.holes`), ``status`` (``deformed``: filled and shaped by the
    image source; ``filled``: the coarse fill kept; ``skipped``: left open), ``reason`` and
    ``new_vertices``. ``probe``: the probe gate's record (the probes' pooled ratio to Liepa per
    gain, how many, each probe's figures, Liepa's pooled probe error ``liepa`` and the probed
    holes' mean squared radius ``radius2``, the ``threshold`` the probes were held to after
    ``repair.probe_margin``, the gain used: 0 is the identity source, None Liepa's fill,
    ``repair.probe_fallback``), None when it did not run."""

    holes: list = field(default_factory=list)
    source: str = ""
    warnings: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    seconds: float = 0.0
    new_vertices: int = 0
    probe: dict | None = None

    def count(self, status: str) -> int:
        return sum(1 for h in self.holes if h["status"] == status)

    @property
    def filled(self) -> int:
        """Holes closed (deformed or with the coarse fill kept)."""
        return self.count("deformed") + self.count("filled")


def load_config(params=None, overrides=()):
    from srcurvann.core.config import load_params, package_params

    return load_params(Path(params) if params is not None else package_params(), list(overrides))


def default_source(models, metrics):
    """``(name, checkpoint)``: the user's trained CurvUNet prior in ``models/`` if any, else the
    trained RGB model with the lowest hole L1 in ``metrics/inpainting.json`` (or any trained
    model), else the shipped prior, else ``(DEFAULT_SOURCE, None)``."""
    import json

    from srcurvann.inpaint.base import shipped_model

    models = Path(models) if models is not None else None
    if models is not None and (models / "curvunet" / "model.pt").is_file():
        return "curvunet", models / "curvunet" / "model.pt"
    trained = sorted(p.parent.name for p in models.glob("*/model.pt")) if models else []
    if not trained:
        ship = shipped_model("curvunet")
        return ("curvunet", ship) if ship is not None else (DEFAULT_SOURCE, None)
    if metrics is not None and Path(metrics).is_file():
        res = json.loads(Path(metrics).read_text()).get("methods", {})
        scored = sorted((res[m]["l1_hole"], m) for m in trained if m in res)
        if scored:
            return scored[0][1], models / scored[0][1] / "model.pt"
    return trained[0], models / trained[0] / "model.pt"


def image_source(cfg, *, inpainter=None, checkpoint=None, models=None, metrics=None):
    """``(source, description)``: the image source a repair uses (see :func:`default_source`;
    a named network without a model in ``models`` falls back to its shipped weights)."""
    from srcurvann.inpaint.base import CLASSICAL, model_file, shipped_model
    from srcurvann.repair.run import make_source

    name, ck = inpainter, checkpoint
    if name is None:
        name, ck = default_source(models, metrics)
        desc = f"{name}" + (f" ({ck})" if ck else " (no trained model)")
    elif ck is None and name not in CLASSICAL:
        if (models is None or not model_file(models, name).is_file()) and \
                shipped_model(name) is not None:
            ck = shipped_model(name)
            desc = f"{name} (shipped weights {ck})"
        else:
            desc = name
    else:
        desc = name + (f" ({ck})" if ck else "")
    return make_source(name, cfg, checkpoint=ck, models=models or "models"), desc


def _repair_kwargs(cfg, *, deform=None, max_hole_edges=None, max_hole_diameter=None,
                   keep_border=None, probes=None, progress=False) -> dict:
    from srcurvann.repair.run import repair_kwargs

    kw = repair_kwargs(cfg)
    for key, val in (("deform", deform), ("max_hole_edges", max_hole_edges),
                     ("max_hole_diameter", max_hole_diameter), ("keep_border", keep_border),
                     ("probe", probes)):
        if val is not None:
            kw[key] = val
    kw["progress"] = progress
    return kw


def clean(V, F, cfg, attributes=None, *, name: str = "mesh"):
    """``check``'s cleaning for a mesh to repair: ``(V, F, attributes, notes)``; attributes
    follow the cleaning's vertex mapping. Raises :class:`RepairError` with the reasons."""
    from srcurvann.dataset.clean import Rejected, clean_for_repair

    s = cfg.select
    try:
        c = clean_for_repair(V, F, repair_winding=s.repair_winding,
                             merge_tolerance=s.merge_tolerance, min_face_area=s.min_face_area)
    except Rejected as exc:
        raise BadMesh(f"{name}: {exc}; only holes in a manifold, consistently oriented mesh "
                          f"can be repaired (see `srcurvann check`)") from exc
    attrs = {k: np.asarray(a)[c.source] for k, a in (attributes or {}).items()}
    return c.V, c.F, attrs, list(c.notes)


def repair_arrays(V, F, attributes=None, *, cfg, source, desc: str = "", name: str = "mesh",
                  **options):
    """Clean, repair and extend the attributes of one mesh given as arrays.

    Returns
    -------
    V2, F2, attributes2, report (:class:`RepairReport`)
    """
    from srcurvann.repair.attributes import extend_attributes
    from srcurvann.repair.core import repair_mesh

    t0 = time.perf_counter()
    V, F, attrs, notes = clean(np.asarray(V, np.float64), np.asarray(F, np.int64), cfg,
                               attributes, name=name)
    try:
        r = repair_mesh(V, F, source, **_repair_kwargs(cfg, **options))
    except (ValueError, RuntimeError) as exc:
        raise RepairError(f"{name}: {exc}") from exc
    attrs2 = extend_attributes(attrs, r.V, r.F, r.n_original)
    report = RepairReport(source=desc, warnings=list(r.warnings), notes=notes,
                          new_vertices=int(len(r.V) - r.n_original), probe=r.probe)
    by_loop = {h["loop_index"]: h for h in r.holes}
    skipped = {s["loop_index"]: s["reason"] for s in r.skipped}
    for row in r.table:
        rec = dict(row)
        h = by_loop.get(row["hole"])
        if h is None:
            rec.update(status="skipped", reason=skipped.get(row["hole"], ""), new_vertices=0)
        else:
            rec.update(status="deformed" if h["deformed"] else "filled",
                       reason=h.get("reason", ""), new_vertices=h["new_vertices"])
        report.holes.append(rec)
    report.seconds = time.perf_counter() - t0
    return r.V, r.F, attrs2, report


def repair(mesh, **options):
    """Repair the holes of ``mesh`` by curvature-image inpainting (SR-CurvANN).

    Parameters
    ----------
    mesh : trimesh.Trimesh or (V, F)
        ``V`` (n,3) floats, ``F`` (m,3) ints. A Trimesh's vertex colors and
        ``vertex_attributes`` are carried into the fill (module :mod:`srcurvann.repair.attributes`).
    inpainter : str, optional
        The image source: ``curvunet`` (default: the shipped prior), ``lama``, ``aot``,
        ``comodgan``, ``crfill``, ``tfill``, ``biharmonic``, ``telea``, ``ns``, ``identity``.
    checkpoint : path, optional
        A ``model.pt`` for a learned inpainter.
    deform : {"fairing", "paper"}, optional
    max_hole_edges : int, optional
        Leave holes with more boundary edges open.
    max_hole_diameter : float, optional
        Leave holes wider than this fraction of the bounding-box diagonal open.
    keep_border : bool
        Leave the longest boundary loop (an open scan's border) open.
    probes : int, optional
        Self-check probes per probed hole (``repair.probe``; 0 turns the probe gate off):
        :mod:`srcurvann.repair.probe`.
    params : path, optional
        A params file instead of the package's defaults; ``overrides``: ``key=value`` strings.
    models, metrics : path, optional
        Where trained models are looked for (the default source prefers them).
    progress : bool
        A progress bar over the holes.

    Returns
    -------
    repaired : the same kind as ``mesh`` (a new Trimesh, or ``(V, F)``)
    report : RepairReport

    Raises
    ------
    RepairError
        For a mesh with defects other than holes, or a repair that fails.
    """
    unknown = set(options) - set(OPTIONS)
    if unknown:
        raise TypeError(f"srcurvann.repair: unknown option(s) {sorted(unknown)}; "
                        f"expected {OPTIONS}")
    cfg = load_config(options.pop("params", None), options.pop("overrides", ()))
    source, desc = image_source(cfg, inpainter=options.pop("inpainter", None),
                                checkpoint=options.pop("checkpoint", None),
                                models=options.pop("models", None),
                                metrics=options.pop("metrics", None))
    try:
        import trimesh
    except ImportError:                     # a dependency, but arrays need no trimesh
        trimesh = None
    if trimesh is not None and isinstance(mesh, trimesh.Trimesh):
        V, F = np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64)
        attrs = {k: np.asarray(v) for k, v in mesh.vertex_attributes.items() if len(v) == len(V)}
        if getattr(mesh.visual, "kind", None) == "vertex":
            attrs["color"] = np.asarray(mesh.visual.vertex_colors, np.uint8)
        V2, F2, attrs2, report = repair_arrays(V, F, attrs, cfg=cfg, source=source, desc=desc,
                                               **options)
        color = attrs2.pop("color", None)
        out = trimesh.Trimesh(V2, F2, process=False, vertex_colors=color,
                              vertex_attributes=attrs2)
        return out, report
    try:
        V, F = mesh
    except (TypeError, ValueError) as exc:
        raise TypeError("srcurvann.repair: expected a trimesh.Trimesh or a (V, F) pair") from exc
    V2, F2, _, report = repair_arrays(V, F, None, cfg=cfg, source=source, desc=desc, **options)
    return (V2, F2), report


def holes_of(path, cfg):
    """The cleaned mesh's holes (:func:`srcurvann.repair.holes.hole_table` rows) and the
    cleaning's notes, for ``srcurvann holes``."""
    from srcurvann.mesh import topology as topo
    from srcurvann.mesh.io import MeshError, load_mesh
    from srcurvann.repair.holes import hole_table

    try:
        V, F = load_mesh(path)
    except MeshError as exc:
        raise BadMesh(str(exc)) from exc
    V, F, _, notes = clean(V, F, cfg, name=str(path))
    try:
        loops = topo.boundary_loops(F)
    except topo.LoopError as exc:
        raise BadMesh(f"{path}: {exc}") from exc
    return hole_table(V, loops), notes


def repair_file(item, *, cfg=None, params=None, overrides=(), fmt=None, progress=False,
                inpainter=None, checkpoint=None, models=None, metrics=None, source=None,
                **options) -> dict:
    """Repair one file ``item = (input, output)``: load with attributes, clean, repair, write
    atomically (``source``: a ready ``(image source, description)``, else it is made from the
    options). Returns a summary row (:data:`SUMMARY_COLUMNS`) plus ``warnings``, ``notes`` and
    ``error`` (``input``, ``repair`` or ``write`` when ``status`` is ``failed``); never raises
    for a bad mesh."""
    from srcurvann.mesh.io import MeshError, load_mesh_data, save_mesh

    src, dst = Path(item[0]), Path(item[1])
    row = {"file": str(src), "output": str(dst), "status": "failed", "warnings": [], "notes": []}
    t0 = time.perf_counter()
    try:
        cfg = cfg if cfg is not None else load_config(params, overrides)
        d = load_mesh_data(src)
        source, desc = source or image_source(cfg, inpainter=inpainter, checkpoint=checkpoint,
                                              models=models, metrics=metrics)
        row["source"] = desc
        V, F, attrs, report = repair_arrays(d.V, d.F, d.attributes, cfg=cfg, source=source,
                                            desc=desc, name=str(src), progress=progress,
                                            **options)
        dropped = save_mesh(dst, V, F, attrs)
    except (MeshError, RepairError) as exc:
        row["reason"] = str(exc)
        row["error"] = "input" if isinstance(exc, (MeshError, BadMesh)) else "repair"
        row["seconds"] = round(time.perf_counter() - t0, 3)
        return row
    except OSError as exc:
        row["reason"] = f"{dst}: cannot write: {exc.strerror or exc}"
        row["error"] = "write"
        row["seconds"] = round(time.perf_counter() - t0, 3)
        return row
    row.update(status="ok", holes_found=len(report.holes), holes_filled=report.filled,
               holes_deformed=report.count("deformed"), holes_skipped=report.count("skipped"),
               new_vertices=report.new_vertices, seconds=round(time.perf_counter() - t0, 3),
               reason="; ".join(f"hole {h['hole']}: {h['reason']}" for h in report.holes
                                if h["status"] == "skipped"),
               warnings=report.warnings, notes=list(d.notes) + report.notes + dropped,
               holes=report.holes)
    return row

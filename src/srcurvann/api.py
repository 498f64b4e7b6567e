"""The Python API and the per-file work behind ``srcurvann repair`` and ``srcurvann holes``.

    import srcurvann
    repaired, report = srcurvann.repair(mesh)                 # a trimesh.Trimesh, or (V, F)
    repaired, report = srcurvann.repair((V, F), max_hole_edges=200, keep_border=True)

Keywords are the repair settings' names (:class:`srcurvann.repair.settings.RepairSettings`, the
``repair:`` keys of ``params.yaml``) plus :data:`OPTIONS`; every other value comes from the
package's bundled params (:func:`srcurvann.core.config.package_params`), never from a
``params.yaml`` in the working directory, unless ``params=`` names a file. The model is the
shipped one unless ``checkpoint`` or ``models`` names another
(:func:`srcurvann.repair.run.resolve_model`). The repair itself is
:func:`srcurvann.repair.run.repair_arrays`, the one path the command and the repair stage take:
a mesh is cleaned exactly as ``srcurvann check`` cleans it, its per-vertex attributes follow, and
any defect other than holes and several components is a :class:`RepairError`.
"""
from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from srcurvann.repair.run import BadMesh, RepairError, RepairReport  # noqa: F401

OPTIONS = ("inpainter", "checkpoint", "models", "params", "overrides", "progress")
SUMMARY_COLUMNS = ("file", "output", "status", "holes_found", "holes_filled", "holes_deformed",
                   "holes_skipped", "new_vertices", "removed_faces", "defect_holes", "checked",
                   "seconds", "source", "reason")


def load_config(params=None, overrides=()):
    from srcurvann.core.config import load_params, package_params

    return load_params(Path(params) if params is not None else package_params(), list(overrides))


def setting_names() -> tuple:
    """The repair settings a keyword (or a CLI flag) may set: every field of
    :class:`~srcurvann.repair.settings.RepairSettings` but the nested render and clean ones."""
    from srcurvann.repair.settings import CLEAN_KEYS, RepairSettings

    return tuple(f.name for f in dataclasses.fields(RepairSettings)
                 if f.name not in ("render", "clean")) + CLEAN_KEYS


def settings_for(cfg, **changes):
    """The :class:`~srcurvann.repair.settings.RepairSettings` of ``cfg`` with ``changes`` (None
    values ignored). Raises :class:`RepairError` for a bad value, naming its key."""
    from srcurvann.repair.settings import RepairSettings

    try:
        return RepairSettings.from_config(cfg).replace(**changes)
    except ValueError as exc:
        raise RepairError(str(exc)) from exc


def image_source(settings, *, inpainter=None, checkpoint=None, models=None):
    """``(source, description)``: the image source a repair uses
    (:func:`srcurvann.repair.run.resolve_model`)."""
    from srcurvann.repair.run import make_source, resolve_model

    name, path, desc = resolve_model(inpainter, checkpoint, models)
    return make_source(name, settings.render, checkpoint=path), desc


def repair(mesh, **options):
    """Repair the holes of ``mesh`` by curvature-image inpainting (SR-CurvANN).

    Parameters
    ----------
    mesh : trimesh.Trimesh or (V, F)
        ``V`` (n,3) floats, ``F`` (m,3) ints. A Trimesh's vertex colors and
        ``vertex_attributes`` are carried into the fill (module :mod:`srcurvann.repair.attributes`).
    inpainter : str, optional
        The image source: ``curvunet`` (default: the shipped prior), ``lama``, ``aot``,
        ``comodgan``, ``crfill``, ``tfill``, ``biharmonic``, ``telea``, ``ns``, ``identity``, or
        ``none`` (the coarse fill alone).
    checkpoint : path, optional
        A model file for a learned inpainter.
    models : path, optional
        A folder of trained models (``NAME/model.pt`` or ``NAME.pt``) to take the inpainter's from.
    params : path, optional
        A params file instead of the package's defaults; ``overrides``: ``key=value`` strings.
    progress : bool
        A progress bar over the holes.
    **settings
        Any repair setting by its ``params.yaml`` name (:func:`setting_names`), e.g.
        ``max_hole_edges=200``, ``max_hole_diameter=0.1``, ``keep_border=True``, ``probe=0``
        (the probe gate off), ``adapt=30`` (self-adaptation: :mod:`srcurvann.repair.adapt`),
        ``views=4`` (dihedral test-time views: :mod:`srcurvann.inpaint.views`), ``deform="paper"``.

    Returns
    -------
    repaired : the same kind as ``mesh`` (a new Trimesh, or ``(V, F)``); a Trimesh carries the
        masks of what the repair made as ``vertex_attributes["new"]`` and
        ``face_attributes["filled"]`` (uint8 0/1, which trimesh's PLY export writes)
    report : RepairReport, with the same masks as ``report.new_vertex`` ``(n',)`` and
        ``report.filled_face`` ``(m',)``

    Raises
    ------
    RepairError
        For a mesh with defects other than holes, a bad setting, or a repair that fails.
    """
    from srcurvann.repair.run import repair_arrays
    from srcurvann.roi.source import check_render

    unknown = set(options) - set(OPTIONS) - set(setting_names())
    if unknown:
        raise TypeError(f"srcurvann.repair: unknown option(s) {sorted(unknown)}; expected "
                        f"{OPTIONS} or a repair setting {setting_names()}")
    cfg = load_config(options.pop("params", None), options.pop("overrides", ()))
    progress = bool(options.pop("progress", False))
    inp, ck, models = (options.pop(k, None) for k in ("inpainter", "checkpoint", "models"))
    settings = settings_for(cfg, **options)
    source, desc = image_source(settings, inpainter=inp, checkpoint=ck, models=models)
    try:
        check_render(source, settings.render)
    except ValueError as exc:
        raise RepairError(str(exc)) from exc
    try:
        import trimesh
    except ImportError:                     # a dependency, but arrays need no trimesh
        trimesh = None
    if trimesh is not None and isinstance(mesh, trimesh.Trimesh):
        V, F = np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64)
        attrs = {k: np.asarray(v) for k, v in mesh.vertex_attributes.items() if len(v) == len(V)}
        if getattr(mesh.visual, "kind", None) == "vertex":
            attrs["color"] = np.asarray(mesh.visual.vertex_colors, np.uint8)
        V2, F2, attrs2, report = repair_arrays(V, F, source, settings, attributes=attrs,
                                               desc=desc, progress=progress)
        color = attrs2.pop("color", None)
        out = trimesh.Trimesh(V2, F2, process=False, vertex_colors=color,
                              vertex_attributes={**attrs2,
                                                 "new": report.new_vertex.astype(np.uint8)},
                              face_attributes={"filled": report.filled_face.astype(np.uint8)})
        return out, report
    try:
        V, F = mesh
    except (TypeError, ValueError) as exc:
        raise TypeError("srcurvann.repair: expected a trimesh.Trimesh or a (V, F) pair") from exc
    V2, F2, _, report = repair_arrays(V, F, source, settings, desc=desc, progress=progress)
    return (V2, F2), report


def holes_of(path, settings):
    """The cleaned mesh's holes (:func:`srcurvann.roi.holes.hole_table` rows) and the
    cleaning's notes, for ``srcurvann holes``."""
    from srcurvann.mesh import topology as topo
    from srcurvann.mesh.io import MeshError, load_mesh
    from srcurvann.repair.run import clean_input
    from srcurvann.roi.holes import hole_table

    try:
        V, F = load_mesh(path)
    except MeshError as exc:
        raise BadMesh(str(exc)) from exc
    c = clean_input(V, F, settings, name=str(path))
    try:
        loops = topo.boundary_loops(c.F)
    except topo.LoopError as exc:
        raise BadMesh(f"{path}: {exc}") from exc
    return hole_table(c.V, loops), list(c.notes)


def repair_file(item, *, settings, source=None, inpainter=None, checkpoint=None, models=None,
                progress=False, fill_color=None, touching=None) -> dict:
    """Repair one file ``item = (input, output[, report folder])``: load with attributes,
    clean, repair, write atomically. ``source``: a ready ``(image source, description)``,
    else it is made from ``inpainter``, ``checkpoint`` and ``models`` (:func:`image_source`).

    The output marks what the repair made: a per-vertex ``new`` and a per-face ``filled``
    property in PLY, the groups and materials of :func:`srcurvann.mesh.io.save_mesh` in OBJ.
    ``fill_color`` ``(r, g, b)`` 0..255 paints the new vertices (the originals keep their colors,
    white where the input had none), for viewers that show colors only. A report folder, when the
    item names one, gets the repair's page and pictures (:mod:`srcurvann.report`); the row's
    ``report`` is the page. ``touching``: a per-vertex property's name; only the holes touching
    a vertex where it is nonzero are repaired (:func:`srcurvann.repair.run.repair_arrays`).
    A textured input keeps its texture (:func:`srcurvann.repair.texture.carry_texture`).
    Returns a summary row
    (:data:`SUMMARY_COLUMNS`) plus ``warnings``, ``notes`` and ``error`` (``input``, ``repair``
    or ``write`` when ``status`` is ``failed``); never raises for a bad mesh."""
    from srcurvann.mesh.io import MeshError, load_mesh_data, save_mesh
    from srcurvann.repair.run import repair_arrays

    src, dst = Path(item[0]), Path(item[1])
    report_dir = Path(item[2]) if len(item) > 2 and item[2] is not None else None
    row = {"file": str(src), "output": str(dst), "status": "failed", "warnings": [], "notes": []}
    t0 = time.perf_counter()
    try:
        d = load_mesh_data(src)
        source, desc = source or image_source(settings, inpainter=inpainter,
                                              checkpoint=checkpoint, models=models)
        row["source"] = desc
        V, F, attrs, report = repair_arrays(d.V, d.F, source, settings, attributes=d.attributes,
                                            desc=desc, name=str(src), progress=progress,
                                            images=report_dir is not None, touching=touching)
        if fill_color is not None:
            attrs["color"] = paint_new(attrs.get("color"), report.new_vertex, fill_color)
        tex = None
        if d.texture is not None:
            from srcurvann.repair.texture import carry_texture

            tex = carry_texture(d.V, d.F, d.texture, V, F, report, fill_color=fill_color)
            report.notes += [n for n in tex.notes if n not in d.notes]
        dropped = save_mesh(dst, V, F, attrs, filled=report.filled_face, new=report.new_vertex,
                            fill_color=fill_color, texture=tex)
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
    ck = report.checks
    row.update(status="ok", holes_found=len(report.holes), holes_filled=report.filled,
               holes_deformed=report.count("deformed"), holes_skipped=report.count("skipped"),
               new_vertices=report.new_vertices, seconds=round(time.perf_counter() - t0, 3),
               removed_faces="; ".join([f"{k}: {v}" for k, v in report.removed.items()] + (
                   [f"crossed by a fill: {report.crossed['faces']} (area "
                    f"{report.crossed['area']:.4g})"] if report.crossed.get("faces") else []) + (
                   [f"joining {report.crossed['joined_parts']} parts: "
                    f"{report.crossed['joined_faces']}"]
                   if report.crossed.get("joined_faces") else [])),
               crossed=report.crossed,
               defect_holes=report.defect_holes, removed=report.removed,
               checked="ok" if ck.get("manifold") and ck.get("oriented") and ck.get("closed")
               else "; ".join(k for k in ("manifold", "oriented", "closed") if not ck.get(k)),
               reason="; ".join(f"hole {h['hole']}: {h['reason']}" for h in report.holes
                                if h["status"] == "skipped"),
               warnings=report.warnings, notes=list(d.notes) + report.notes + dropped,
               holes=report.holes)
    if report_dir is not None:
        from srcurvann.report import write_mesh_report

        try:
            row["report"] = str(write_mesh_report(report_dir, row, V, F, report,
                                                  fill_color=fill_color))
        except OSError as exc:
            row["warnings"].append(f"report: cannot write in {report_dir}: "
                                   f"{exc.strerror or exc}")
    return row


def paint_new(color, new, fill_color):
    """Per-vertex colors ``(n, 3|4)`` uint8 with the ``new`` vertices ``(n,)`` bool painted
    ``fill_color`` ``(r, g, b)``; ``color`` None (an uncolored input) starts all white."""
    c = np.full((len(new), 3), 255, np.uint8) if color is None else np.array(color, np.uint8)
    c[new, :3] = np.asarray(fill_color, np.uint8)
    if c.shape[1] > 3:
        c[new, 3] = 255
    return c


def read_input(item) -> tuple:
    """``(input, output, the input file's bytes or None, reason)`` of ``item = (input,
    output)``: the client's half of a repair through Dask, which ships the file's bytes, so the
    workers need none of the client's files and the client never holds the parsed mesh."""
    src, dst = Path(item[0]), Path(item[1])
    try:
        return str(src), str(dst), src.read_bytes(), None
    except OSError as exc:
        return str(src), str(dst), None, f"{src}: cannot read: {exc.strerror or exc}"


def repair_bytes(payload, **kwargs) -> tuple:
    """A worker's half of a repair through Dask: :func:`repair_file` on a :func:`read_input`
    payload in a temporary folder of the worker's, the files named by the client's names
    (errors name the client's files). Returns ``(row, the output file's bytes or None)``;
    ``kwargs`` are :func:`repair_file`'s."""
    import tempfile

    src, dst, data, why = payload
    if data is None:
        return {"file": src, "output": dst, "status": "failed", "reason": why, "error": "input",
                "warnings": [], "notes": [], "seconds": 0.0}, None
    with tempfile.TemporaryDirectory(prefix="srcurvann-") as tmp:
        tin, tout = Path(tmp) / "in" / Path(src).name, Path(tmp) / "out" / Path(dst).name
        tin.parent.mkdir()
        tout.parent.mkdir()
        tin.write_bytes(data)
        row = repair_file((tin, tout), **kwargs)
        out = tout.read_bytes() if row["status"] == "ok" else None
    for k in ("file", "output", "reason"):
        if isinstance(row.get(k), str):
            row[k] = row[k].replace(str(tin), src).replace(str(tout), dst)
    row["file"], row["output"] = src, dst
    return row, out


def write_output(item, value) -> dict:
    """The client's last half of a repair through Dask: write the worker's output bytes to the
    item's output file atomically (temp file, then rename) and return the summary row."""
    from srcurvann.core.atomic import write_bytes

    row, out = value
    if out is None or row["status"] != "ok":
        return row
    dst = Path(item[1])
    try:
        write_bytes(dst, out)
    except OSError as exc:
        row.update(status="failed", reason=f"{dst}: cannot write: {exc.strerror or exc}",
                   error="write")
    return row

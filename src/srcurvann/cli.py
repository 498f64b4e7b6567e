"""The ``srcurvann`` console script.

``srcurvann STAGE [--opt PATH] [key=value ...]`` runs a pipeline stage exactly as ``dvc repro``
does (same params, same library call; the ``repair`` stage is ``srcurvann repair-benchmark``);
``srcurvann repair IN -o OUT [--inpainter NAME] [--max-hole-edges N] ...`` repairs the holes of
one mesh, and ``srcurvann repair A.ply B.obj DIR ... -o OUTDIR`` of many (through the executor,
``summary.csv`` in OUTDIR); ``srcurvann holes FILE`` lists a mesh's holes before any work;
``srcurvann check FILE ...`` says for each mesh file whether ``select`` would accept it, and
why not, and whether ``repair`` would take it. ``repair``, ``holes`` and ``check`` read the
package's bundled params (the same from any folder) unless ``--params`` names a file.

Every failure is one line on stderr naming the file and the reason, never a traceback; exit
codes (:data:`EXIT_CODES`): 0 done, 1 a mesh was rejected (``check``) or its repair failed, 2 bad
input or arguments (unreadable or unrepairable mesh, bad output path, bad params), 3 an internal
error (a bug: please report the line), 130 interrupted.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from srcurvann.inpaint.base import VIEWS
from srcurvann.pipeline import STAGES, add_stage_arguments, format_stage_times, run_stage, stage_times

EXIT_CODES = {0: "done", 1: "rejected mesh or failed repair", 2: "bad input, output path or params",
              3: "internal error", 130: "interrupted"}
# formats a repair can be written in with every original coordinate exact (float64 text or
# binary); STL and GLB hold float32 triangle soups, so a repair refuses them
REPAIR_OUTPUTS = (".ply", ".obj", ".off")
# ... and GLB for a GLB input, whose coordinates are float32 already (so they stay exact)
GLB_INPUTS = (".glb", ".gltf")


class UsageError(Exception):
    """A one-line error for the user (exit code 2)."""


def _count(text: str) -> int:
    """An argparse type: a whole number of at least 0."""
    import argparse

    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got '{text}'") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"expected 0 or more, got {n}")
    return n


def _rgb(text: str) -> tuple:
    """An argparse type: ``R,G,B``, three whole numbers 0..255."""
    import argparse

    parts = text.replace(" ", "").split(",")
    try:
        rgb = tuple(int(p) for p in parts)
    except ValueError:
        rgb = ()
    if len(rgb) != 3 or not all(0 <= c <= 255 for c in rgb):
        raise argparse.ArgumentTypeError(f"expected R,G,B with each 0..255, got '{text}'")
    return rgb


def _config(args, what: str):
    """The params of ``repair``, ``holes`` and ``check`` (``--params`` or the package's), or
    None after printing why they do not load (exit code 2)."""
    from srcurvann.api import load_config
    from srcurvann.core.config import ConfigError

    try:
        return load_config(args.params, args.overrides)
    except ConfigError as exc:
        print(f"{what}: {exc}", file=sys.stderr)
        return None


def _check(args) -> int:
    from srcurvann.core.config import to_kwargs
    from srcurvann.dataset.clean import Rejected, clean_for_repair, clean_mesh
    from srcurvann.mesh.io import MeshError, load_mesh

    cfg = _config(args, "check")
    if cfg is None:
        return 2
    sel = to_kwargs(cfg.select)
    sel.pop("extensions")
    s = cfg.select
    cleaning = dict(repair_winding=s.repair_winding, merge_tolerance=s.merge_tolerance,
                    min_face_area=s.min_face_area)
    bad = 0
    for path in args.files:
        try:
            V, F = load_mesh(path)
            res = clean_mesh(V, F, **sel)
            extra = f" ({'; '.join(res.notes)})" if res.notes else ""
            print(f"{path}: ok, {len(res.V)} vertices, {len(res.F)} faces, genus {res.genus}{extra}")
        except MeshError as exc:
            bad += 1
            print(f"{path}: rejected: {exc.reason}")
        except Rejected as exc:
            bad += 1
            can = _what_repair_does(V, F, cleaning, strict=args.strict)
            if can.startswith("srcurvann repair refuses") or args.strict:
                print(f"{path}: rejected: {exc}; {can}")
            else:
                bad -= 1
                print(f"{path}: not selectable ({exc}); {can}")
    return 1 if bad else 0


def _what_repair_does(V, F, cleaning: dict, *, strict: bool) -> str:
    """What ``srcurvann repair`` will do with a mesh ``select`` refuses, in a phrase."""
    from srcurvann.dataset.clean import Rejected, clean_for_repair
    from srcurvann.mesh import topology as topo
    from srcurvann.repair.defects import make_repairable

    try:
        if strict:
            c = clean_for_repair(V, F, **cleaning)
            removed = {}
        else:
            c = make_repairable(V, F, merge_tolerance=cleaning["merge_tolerance"],
                                min_face_area=cleaning["min_face_area"])
            removed = c.removed
    except Rejected as why:
        return f"srcurvann repair refuses it: {'; '.join(why.reasons)}"
    loops = len(topo.boundary_loops(c.F))
    gone = ", ".join(f"{v} {k}" for k, v in removed.items())
    return (f"srcurvann repair takes it: " + (f"removes {gone} faces, then " if gone else "")
            + f"fills {loops} hole{'s' if loops != 1 else ''}")


def _holes(args) -> int:
    from srcurvann.api import RepairError, holes_of, settings_for

    cfg = _config(args, "holes")
    if cfg is None:
        return 2
    try:
        settings = settings_for(cfg)
    except RepairError as exc:
        print(f"holes: {exc}", file=sys.stderr)
        return 2
    bad = 0
    for path in args.files:
        try:
            rows, notes = holes_of(path, settings)
        except RepairError as exc:
            bad += 1
            print(f"holes: {exc}", file=sys.stderr)
            continue
        for note in notes:
            print(f"holes: {path}: {note}", file=sys.stderr)
        print(f"{path}: {len(rows)} hole{'s' if len(rows) != 1 else ''}")
        if rows:
            print(f"{'hole':>6} {'edges':>7} {'diameter':>11} {'area':>11} {'diam/diag':>10} "
                  f"{'area/diag^2':>12}")
        for r in sorted(rows, key=lambda r: (-r["edges"], -r["diameter"], r["hole"])):
            print(f"{r['hole']:>6} {r['edges']:>7} {r['diameter']:>11.5g} {r['area']:>11.5g} "
                  f"{r['diameter_rel']:>10.4g} {r['area_rel']:>12.4g}")
    return 1 if bad else 0


def check_output(output: Path, input_path: Path) -> None:
    """Refuse, before any work, an output path the repair could not be written to."""
    import os

    same_kind = output.suffix.lower() == ".glb" and input_path.suffix.lower() in GLB_INPUTS
    if output.suffix.lower() not in REPAIR_OUTPUTS and not same_kind:
        what = f"'{output.suffix}'" if output.suffix else "no extension"
        hint = " (STL and GLB store float32 triangle soups, which would move the original " \
               "vertices; a GLB input may be written as GLB)" \
            if output.suffix.lower() in (".stl", ".glb", ".gltf") else ""
        raise UsageError(f"{output}: unsupported output format {what}{hint}; use one of "
                         f"{', '.join(REPAIR_OUTPUTS)}")
    if output.is_dir():
        raise UsageError(f"{output}: is a directory; give a file name (to repair into a "
                         f"folder, give several inputs or a folder of meshes)")
    parent = output.parent if str(output.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise UsageError(f"{output}: its folder {parent} is a file")
    if not parent.exists():
        raise UsageError(f"{output}: folder {parent} does not exist")
    same = output.resolve() == input_path.resolve() or (        # hard links too
        input_path.exists() and output.exists() and os.path.samefile(output, input_path))
    if same:
        raise UsageError(f"{output}: is the input file; write the repair to another path")
    _probe(parent, output.name)


def _probe(folder: Path, name: str) -> None:
    import os
    import tempfile

    try:                                                   # a real probe: permissions, read-only FS
        fd, probe = tempfile.mkstemp(prefix=f".{name}.", suffix=".probe", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UsageError(f"{folder / name}: cannot write in {folder}: {exc.strerror or exc}") \
            from exc


def batch_items(inputs, outdir: Path, fmt: str | None):
    """``[(input file, output file)]`` for inputs that are files or folders (every mesh file
    under a folder, recursively, its relative path kept under ``outdir``)."""
    from srcurvann.mesh.io import MESH_EXTENSIONS

    items = []
    for inp in inputs:
        if inp.is_dir():
            files = sorted(p for p in inp.rglob("*")
                           if p.is_file() and p.suffix.lower().lstrip(".") in MESH_EXTENSIONS)
            if not files:
                raise UsageError(f"{inp}: no mesh files ({', '.join(MESH_EXTENSIONS)}) in it")
            items += [(p, p.relative_to(inp)) for p in files]
        else:
            items.append((inp, Path(inp.name)))
    out, seen = [], {}
    for src, rel in items:
        kind = rel.suffix.lower()
        ext = fmt or (kind if kind in REPAIR_OUTPUTS else ".glb" if kind in GLB_INPUTS
                      else ".ply")
        ext = ext if ext.startswith(".") else f".{ext}"
        dst = outdir / rel.with_suffix(ext)
        if dst in seen:
            raise UsageError(f"{src} and {seen[dst]} would both be written to {dst}; repair "
                             f"them into different folders, or give --format")
        seen[dst] = src
        out.append((src, dst))
    return out


def _print_row(row, verbose: bool) -> None:
    if row["status"] != "ok":
        print(f"repair: {row['reason']}", file=sys.stderr)
        return
    if verbose:
        print(f"repair: image source {row['source']}", file=sys.stderr)
    for note in row["notes"]:
        print(f"repair: {row['file']}: {note}", file=sys.stderr)
    removed = sum(row.get("removed", {}).values())
    defects = (f"{removed} defective faces removed ({row['removed_faces']}) into "
               f"{row['defect_holes']} holes, " if removed else "")
    crossed = row.get("crossed", {}).get("faces", 0)
    if crossed:
        joined = row["crossed"].get("joined_faces", 0)
        defects += (f"{crossed} input faces that fills crossed removed (area "
                    f"{row['crossed']['area']:.4g}" + (
                        f"; {joined} of them cut by joining {row['crossed']['joined_parts']} "
                        f"parts" if joined else "") + "), ")
    print(f"repair: {row['file']} -> {row['output']}: {defects}{row['holes_found']} holes, "
          f"{row['holes_deformed']} deformed with {row['source'].split(' ')[0]}, "
          f"{row['holes_filled'] - row['holes_deformed']} with the coarse fill kept, "
          f"{row['holes_skipped']} left open, {row['new_vertices']} new vertices, "
          f"output {'checked' if row['checked'] == 'ok' else 'NOT ' + row['checked']}, "
          f"{row['seconds']:.2f} s", file=sys.stderr)
    if verbose:
        for h in row.get("holes", []):
            if h["status"] == "skipped":
                print(f"  skipped hole {h['hole']} ({h['edges']} edges): {h['reason']}",
                      file=sys.stderr)
        for w in row["warnings"]:
            print(f"  warning: {w}", file=sys.stderr)


def _repair(args) -> int:
    from srcurvann.api import (SUMMARY_COLUMNS, RepairError, image_source, read_input,
                               repair_bytes, repair_file, settings_for, write_output)
    from srcurvann.roi.source import check_render
    from srcurvann.core.atomic import write_csv
    from srcurvann.core.executor import SchedulerError, map_client_io, map_items

    cfg = _config(args, "repair")
    if cfg is None:
        return 2
    fmt = f".{args.format.lstrip('.').lower()}" if args.format else None
    # one input file: -o is the output file; several inputs or a folder: -o is a folder
    single = len(args.inputs) == 1 and not args.inputs[0].is_dir()
    try:
        if fmt is not None and fmt not in REPAIR_OUTPUTS:
            raise UsageError(f"--format {args.format}: use one of {', '.join(REPAIR_OUTPUTS)}")
        for inp in args.inputs:
            if not inp.exists():
                raise UsageError(f"{inp}: no such file or folder")
        if single:
            check_output(args.output, args.inputs[0])
            items = [(args.inputs[0], args.output, args.report)]
        else:
            from srcurvann.mesh.io import MESH_EXTENSIONS

            folder = next((p for p in args.inputs if p.is_dir()), None)
            if not args.output.is_dir() and \
                    args.output.suffix.lower().lstrip(".") in MESH_EXTENSIONS:
                what = f"{folder}: is a directory, not a mesh file; to repair the meshes in it" \
                    if folder is not None else f"{len(args.inputs)} inputs: to repair them"
                raise UsageError(f"{what}, give an output folder (-o OUTDIR), not "
                                 f"{args.output}")
            if args.output.exists() and not args.output.is_dir():
                raise UsageError(f"{args.output}: is a file; with several inputs or a folder, "
                                 f"-o names an output folder")
            args.output.mkdir(parents=True, exist_ok=True)
            _probe(args.output, "summary.csv")
            items = batch_items(args.inputs, args.output, fmt)
            inputs = {Path(s).resolve() for s, _ in items}
            clash = [d for _, d in items if d.resolve() in inputs]
            if clash:
                raise UsageError(f"{clash[0]}: is an input file; write the repairs to another "
                                 f"folder")
            # each mesh's report in a folder of its own, named as its output is under -o
            items = [(s_, d, None if args.report is None else
                      args.report / d.relative_to(args.output).with_suffix(""))
                     for s_, d in items]
        if args.report is not None:
            if args.report.exists() and not args.report.is_dir():
                raise UsageError(f"--report {args.report}: is a file; give a folder")
            if cfg.run.scheduler not in (None, "local") and not cfg.run.shared_fs:
                raise UsageError(f"--report {args.report}: the workers write the pictures, so "
                                 f"--report needs run.shared_fs: true (or a local run)")
            args.report.mkdir(parents=True, exist_ok=True)
            _probe(args.report, "report.html")
    except UsageError as exc:
        print(f"repair: {exc}", file=sys.stderr)
        return 2
    try:                     # settings and the image source once here: a bad one is exit 2
        settings = settings_for(cfg, deform=args.deform, max_hole_edges=args.max_hole_edges,
                                max_hole_diameter=args.max_hole_diameter,
                                keep_border=True if args.keep_border else None, probe=args.probe,
                                adapt=args.adapt, views=args.views,
                                strict=True if args.strict else None,
                                min_component_faces=args.min_component_faces)
    except RepairError as exc:
        print(f"repair: {args.inputs[0]}: {exc}", file=sys.stderr)
        return 2
    opts = dict(inpainter=args.inpainter, checkpoint=args.checkpoint, models=args.models)
    try:
        src = image_source(settings, **opts)
        desc = src[1]
    except Exception as exc:
        print(f"repair: inpainter '{args.inpainter or 'default'}': {exc}", file=sys.stderr)
        return 2
    try:                     # the model's render contract against the params: exit 2, up front
        check_render(src[0], settings.render)
    except ValueError as exc:
        print(f"repair: {exc}", file=sys.stderr)
        return 2
    if single:
        row = repair_file(items[0], settings=settings, progress=True, source=src,
                          fill_color=args.fill_color, touching=args.holes_touching)
        _print_row(row, verbose=True)
        if row.get("report"):
            print(f"repair: report in {row['report']}", file=sys.stderr)
        return 0 if row["status"] == "ok" else (1 if row.get("error") == "repair" else 2)
    print(f"repair: image source {desc}", file=sys.stderr)
    names = [str(it[0]) for it in items]
    remote = cfg.run.scheduler not in (None, "local")
    try:
        if remote and not cfg.run.shared_fs:      # the client reads and writes every file
            res = map_client_io(repair_bytes, items, prepare=read_input, finish=write_output,
                                scheduler=cfg.run.scheduler, names=names,
                                workers=cfg.run.workers, desc="repair", settings=settings,
                                fill_color=args.fill_color, touching=args.holes_touching,
                                **opts)
        else:
            res = map_items(repair_file, items, names=names, workers=cfg.run.workers,
                            scheduler=cfg.run.scheduler, desc="repair", settings=settings,
                            fill_color=args.fill_color, touching=args.holes_touching, **opts)
    except SchedulerError as exc:
        print(f"repair: {exc}", file=sys.stderr)
        return 2
    rows = []
    for (src, dst, _), r in zip(items, res):
        row = r.value if r.ok else {"file": str(src), "output": str(dst), "status": "failed",
                                    "reason": f"{src}: {r.error}", "notes": [], "warnings": []}
        if row["status"] == "ok" and not Path(dst).is_file():     # shared_fs that is not shared
            row.update(status="failed", reason=f"{dst}: not written where this machine sees "
                       f"it (the workers' file system is not this one: set run.shared_fs: "
                       f"false)")
        _print_row(row, verbose=False)
        rows.append(row)
    write_csv(args.output / "summary.csv", rows, SUMMARY_COLUMNS)
    if args.report is not None:
        from srcurvann.report import write_index

        page = write_index(args.report, rows, [r.get("report") for r in rows])
        print(f"repair: report in {page}", file=sys.stderr)
    failed = sum(r["status"] != "ok" for r in rows)
    print(f"repair: {len(rows) - failed} of {len(rows)} meshes repaired into {args.output}; "
          f"summary in {args.output / 'summary.csv'}" + (f"; {failed} failed" if failed else ""),
          file=sys.stderr)
    return 1 if failed else 0


def _curve(args) -> int:
    """Learning curve of a run's snapshots on perforated meshes; optionally pick the best."""
    import shutil

    from srcurvann.core.atomic import write_json
    from srcurvann.core.config import package_params
    from srcurvann.repair.ratios import format_table, learning_curve

    cks = []
    for p in args.checkpoints:
        cks += sorted(p.glob("*.pt")) if p.is_dir() else [p]
    if not cks:
        print("curve: no checkpoints given", file=sys.stderr)
        return 2
    res = learning_curve(cks, args.data, arch=args.arch, mode=args.mode, modes=args.modes,
                         params=args.params or package_params(), models=args.models,
                         workers=args.workers, overrides=list(args.overrides))
    t = res["table"]
    for n, why in t["failed"].items():
        print(f"curve: {n}: {why}", file=sys.stderr)
    print(format_table(t))
    print(f"\n{'checkpoint':>40} " + " ".join(f"{m + ' median/better/worst':>26}"
                                             for m in args.modes))
    for row in res["curve"]:
        cells = " ".join(f"{row[m][0]:>12.3f} {row[m][1]:>5}/{len(t['names']):<3} {row[m][2]:>6.3f}"
                         for m in args.modes)
        print(f"{Path(row['checkpoint']).name:>40} {cells}")
    print(f"best by the {args.mode} median: {res['best']}")
    if args.json:
        write_json(args.json, {"curve": res["curve"], "best": res["best"], "mode": args.mode,
                               "names": t["names"], "rows": t["rows"],
                               "per_mesh": t["per_mesh"], "data": str(args.data)})
    if args.pick:
        args.pick.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(res["best"], args.pick)
        print(f"curve: copied {res['best']} to {args.pick}", file=sys.stderr)
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="srcurvann", description=__doc__.splitlines()[0],
        epilog="exit codes: " + ", ".join(f"{k} {v}" for k, v in EXIT_CODES.items()))
    sub = parser.add_subparsers(dest="command", required=True)
    for name, stage in STAGES.items():
        cmd = "repair-benchmark" if name == "repair" else name
        add_stage_arguments(sub.add_parser(cmd, help=stage.help), name)
    rp = sub.add_parser("repair", help="repair the holes of meshes (OBJ/OFF/PLY/STL/GLB in; "
                                       "PLY/OBJ/OFF out)")
    rp.add_argument("inputs", type=Path, nargs="+", metavar="INPUT",
                    help="mesh files or folders (every mesh file under a folder)")
    rp.add_argument("-o", "--output", type=Path, required=True,
                    help="the output file for one input file, else an output folder")
    rp.add_argument("--format", default=None, help="output format in a folder: ply, obj or off "
                    "(default: the input's, PLY for STL)")
    rp.add_argument("--inpainter", default=None,
                    help="curvunet, lama, aot, comodgan, crfill, tfill, biharmonic, telea, ns, "
                         "identity, or none: the coarse fill alone (default: curvunet)")
    rp.add_argument("--checkpoint", type=Path, default=None,
                    help="a model file for the inpainter (default: the shipped weights)")
    rp.add_argument("--deform", choices=["fairing", "paper"], default=None)
    rp.add_argument("--max-hole-edges", type=int, default=None, metavar="N",
                    help="leave holes with more than N boundary edges open")
    rp.add_argument("--max-hole-diameter", type=float, default=None, metavar="D",
                    help="leave holes wider than D times the bounding-box diagonal open")
    rp.add_argument("--keep-border", action="store_true",
                    help="leave the longest boundary loop (an open scan's border) open")
    rp.add_argument("--probe", "--probes", dest="probe", type=_count, default=None, metavar="N",
                    help="self-check probes per probed hole (repair.probe; 0: no probe gate)")
    rp.add_argument("--adapt", type=_count, default=None, metavar="N",
                    help="fine-tune the prior N steps on holes cut from the mesh's own surface "
                         "before repairing it (repair.adapt; 0: off)")
    rp.add_argument("--views", type=int, choices=VIEWS, default=None,
                    help="average the prior's completion over this many dihedral views of each "
                         "image (repair.views; 1: off; default: the model file's own)")
    rp.add_argument("--min-component-faces", type=_count, default=None, metavar="N",
                    help="drop components of fewer than N faces (repair.min_component_faces; "
                         "default: keep every one)")
    rp.add_argument("--strict", action="store_true",
                    help="refuse a mesh with defects other than holes (repair.strict) instead of "
                         "removing what a manifold surface cannot keep and filling its holes")
    rp.add_argument("--fill-color", type=_rgb, default=None, metavar="R,G,B",
                    help="paint the new vertices this color (0..255 each; the input's vertices "
                         "keep theirs, white where it had none), for viewers that show colors "
                         "only; also the OBJ fill material's color")
    rp.add_argument("--report", type=Path, default=None, metavar="DIR",
                    help="write report.html and pictures of every hole before and after, and "
                         "its curvature images, into DIR (a page per mesh and one for all)")
    rp.add_argument("--holes-touching", default=None, metavar="NAME",
                    help="repair only the holes whose boundary touches a vertex where the "
                         "input's per-vertex property NAME (a PLY property) is nonzero, such "
                         "as a selection; the others stay open")
    rp.add_argument("--models", type=Path, default=None,
                    help="a folder of trained models (NAME/model.pt or NAME.pt) to take the "
                         "inpainter's from, instead of the shipped weights")
    rp.add_argument("--params", type=Path, default=None,
                    help="a params file (default: the package's defaults)")
    rp.add_argument("--set", dest="overrides", action="append", default=[], metavar="key=value")
    ho = sub.add_parser("holes", help="list the holes of meshes (id, edges, diameter, area), "
                                      "largest first")
    ho.add_argument("files", nargs="+", type=Path)
    ho.add_argument("--params", type=Path, default=None)
    ho.add_argument("--set", dest="overrides", action="append", default=[], metavar="key=value")
    chk = sub.add_parser("check", help="say whether select would accept each mesh file, and why "
                                       "not, and what srcurvann repair will do with it")
    chk.add_argument("files", nargs="+", type=Path)
    chk.add_argument("--strict", action="store_true",
                     help="as repair --strict: a mesh with defects other than holes is refused")
    chk.add_argument("--params", type=Path, default=None)
    chk.add_argument("--set", dest="overrides", action="append", default=[], metavar="key=value")
    cv = sub.add_parser("curve", help="a training run's snapshots judged by repair quality "
                                      "against Liepa on perforated meshes (a validation split)")
    cv.add_argument("checkpoints", nargs="+", type=Path, help="model files or snapshot folders")
    cv.add_argument("--data", type=Path, required=True,
                    help="a folder with selected/ and perforated/ (e.g. train-real's val split)")
    cv.add_argument("--arch", default="curvunet")
    cv.add_argument("--mode", default="c2f", choices=["fine", "c2f"], help="the mode to pick by")
    cv.add_argument("--modes", nargs="+", default=["fine", "c2f"], choices=["fine", "c2f"])
    cv.add_argument("--workers", type=int, default=2)
    cv.add_argument("--models", type=Path, default=None)
    cv.add_argument("--json", type=Path, default=None)
    cv.add_argument("--pick", type=Path, default=None, help="copy the best checkpoint here")
    cv.add_argument("--params", type=Path, default=None)
    cv.add_argument("--set", dest="overrides", action="append", default=[], metavar="key=value")
    tm = sub.add_parser("times", help="print the wall time of each stage's last run (timings/)")
    tm.add_argument("--since", type=float, default=None,
                    help="only runs started after this Unix time (e.g. the start of a dvc repro)")
    tm.add_argument("--total", type=float, default=None, help="the whole command's wall seconds")
    args = parser.parse_args(argv)
    try:
        if args.command == "times":
            rows = stage_times(args.since)
            print(format_stage_times(rows, args.total) if rows else "no stage ran")
            return 0
        if args.command == "check":
            return _check(args)
        if args.command == "holes":
            return _holes(args)
        if args.command == "curve":
            from srcurvann.core.extras import require

            require("srcurvann curve")
            return _curve(args)
        if args.command == "repair":
            return _repair(args)
        return run_stage("repair" if args.command == "repair-benchmark" else args.command, args)
    except KeyboardInterrupt:
        print("srcurvann: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:           # never a traceback: one line, naming the input
        from srcurvann.core.extras import hint

        why = hint(exc)                # an extra's package missing: how to install it
        if why is not None:
            print(f"srcurvann {args.command}: {why}", file=sys.stderr)
            return 2
        where = " ".join(str(p) for p in getattr(args, "inputs", None) or [])
        print(f"srcurvann {args.command}: {where}{': ' if where else ''}internal error: "
              f"{type(exc).__name__}: {str(exc).strip().splitlines()[0] if str(exc).strip() else ''}"
              f" (please report this line)", file=sys.stderr)
        return 3


if __name__ == "__main__":
    raise SystemExit(main())

"""The ``srcurvann`` console script.

``srcurvann STAGE [--opt PATH] [key=value ...]`` runs a pipeline stage exactly as ``dvc repro``
does (same params, same library call; the ``repair`` stage is ``srcurvann repair-benchmark``);
``srcurvann repair IN -o OUT [--inpainter NAME] [--checkpoint PATH]`` repairs the holes of one
mesh; ``srcurvann check FILE ...`` says for each mesh file whether ``select`` would accept it, and
why not, and whether ``repair`` would take it.

Every failure is one line on stderr naming the file and the reason, never a traceback; exit
codes (:data:`EXIT_CODES`): 0 done, 1 a mesh was rejected (``check``) or its repair failed, 2 bad
input or arguments (unreadable or unrepairable mesh, bad output path, bad params), 3 an internal
error (a bug: please report the line), 130 interrupted.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from srcurvann.pipeline import STAGES, add_stage_arguments, format_stage_times, run_stage, stage_times

EXIT_CODES = {0: "done", 1: "rejected mesh or failed repair", 2: "bad input, output path or params",
              3: "internal error", 130: "interrupted"}
# formats a repair can be written in with every original coordinate exact (float64 text or
# binary); STL and GLB hold float32 triangle soups, so a repair refuses them
REPAIR_OUTPUTS = (".ply", ".obj", ".off")


class UsageError(Exception):
    """A one-line error for the user (exit code 2)."""


def _cleaning(cfg) -> dict:
    s = cfg.select
    return dict(repair_winding=s.repair_winding, merge_tolerance=s.merge_tolerance,
                min_face_area=s.min_face_area)


def _check(args) -> int:
    from srcurvann.core.config import ConfigError, load_params, to_kwargs
    from srcurvann.dataset.clean import Rejected, clean_mesh
    from srcurvann.mesh.io import MeshError, load_mesh

    from srcurvann.dataset.clean import clean_for_repair

    try:
        cfg = load_params(_params_path(args.params), args.overrides)
    except ConfigError as exc:
        print(f"check: {exc}", file=sys.stderr)
        return 2
    sel = to_kwargs(cfg.select)
    sel.pop("extensions")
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
            try:
                clean_for_repair(V, F, **_cleaning(cfg))
                can = "srcurvann repair takes it"
            except Rejected as why:
                can = f"srcurvann repair refuses it: {'; '.join(why.reasons)}"
            print(f"{path}: rejected: {exc}; {can}")
    return 1 if bad else 0


def _params_path(path: Path) -> Path:
    """``path`` if it exists, else the package's ``params.yaml`` (the repository's, when running
    outside it): ``check`` and ``repair`` follow the same rule."""
    if path.is_file():
        return path
    repo = Path(__file__).resolve().parents[2] / "params.yaml"
    return repo if repo.is_file() else path


def check_output(output: Path, input_path: Path) -> None:
    """Refuse, before any work, an output path the repair could not be written to."""
    import os
    import tempfile

    if output.suffix.lower() not in REPAIR_OUTPUTS:
        what = f"'{output.suffix}'" if output.suffix else "no extension"
        hint = " (STL and GLB store float32 triangle soups, which would move the original " \
               "vertices)" if output.suffix.lower() in (".stl", ".glb", ".gltf") else ""
        raise UsageError(f"{output}: unsupported output format {what}{hint}; use one of "
                         f"{', '.join(REPAIR_OUTPUTS)}")
    if output.is_dir():
        raise UsageError(f"{output}: is a directory; give a file name")
    parent = output.parent if str(output.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise UsageError(f"{output}: its folder {parent} is a file")
    if not parent.exists():
        raise UsageError(f"{output}: folder {parent} does not exist")
    same = output.resolve() == input_path.resolve() or (        # hard links too
        input_path.exists() and output.exists() and os.path.samefile(output, input_path))
    if same:
        raise UsageError(f"{output}: is the input file; write the repair to another path")
    try:                                                   # a real probe: permissions, read-only FS
        fd, probe = tempfile.mkstemp(prefix=f".{output.name}.", suffix=".probe", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UsageError(f"{output}: cannot write in {parent}: {exc.strerror or exc}") from exc


# Without a model of the user's: the shipped learned prior (CurvUNet, srcurvann/models/; its model
# card has the dev-set table: it beats the identity source there), else the identity source, the
# best classical one that measured no worse than Liepa on the dev set (benchmarks/repair_oracle.py:
# identity 0.960x fine-only, 0.944x coarse to fine, never worse on any of 21 meshes; biharmonic
# 1.04x / 1.22x, Telea 1.22x / 1.48x).
DEFAULT_SOURCE = "identity"


def best_inpainter(models: Path, metrics: Path):
    """``(name, checkpoint)``: the user's trained CurvUNet prior in ``models/`` if any, else the
    trained RGB model with the lowest hole L1 in ``metrics/inpainting.json`` (or any trained
    model), else the shipped prior, else ``(DEFAULT_SOURCE, None)``."""
    import json

    from srcurvann.inpaint.base import shipped_model

    if (models / "curvunet" / "model.pt").is_file():
        return "curvunet", models / "curvunet" / "model.pt"
    trained = sorted(p.parent.name for p in models.glob("*/model.pt"))
    if not trained:
        ship = shipped_model("curvunet")
        return ("curvunet", ship) if ship is not None else (DEFAULT_SOURCE, None)
    if metrics.is_file():
        res = json.loads(metrics.read_text()).get("methods", {})
        scored = sorted((res[m]["l1_hole"], m) for m in trained if m in res)
        if scored:
            return scored[0][1], models / scored[0][1] / "model.pt"
    return trained[0], models / trained[0] / "model.pt"


def _repair(args) -> int:
    import time

    from srcurvann.core.config import ConfigError, load_params
    from srcurvann.dataset.clean import Rejected, clean_for_repair
    from srcurvann.mesh.io import MeshError, load_mesh, save_mesh
    from srcurvann.repair.core import repair_mesh
    from srcurvann.repair.run import make_source, repair_kwargs

    try:
        cfg = load_params(_params_path(args.params), args.overrides)
    except ConfigError as exc:
        print(f"repair: {exc}", file=sys.stderr)
        return 2
    try:
        check_output(args.output, args.input)
        V, F = load_mesh(args.input)
    except UsageError as exc:
        print(f"repair: {exc}", file=sys.stderr)
        return 2
    except MeshError as exc:
        print(f"repair: {exc}", file=sys.stderr)
        return 2
    # the cleaning `check` applies (weld, re-orient, split pinches); holes and several components
    # are what repair handles; anything else is refused with check's reason
    try:
        c = clean_for_repair(V, F, **_cleaning(cfg))
    except Rejected as exc:
        print(f"repair: {args.input}: {exc}; only holes in a manifold, consistently oriented "
              f"mesh can be repaired (see `srcurvann check`)", file=sys.stderr)
        return 2
    V, F = c.V, c.F
    for note in c.notes:
        print(f"repair: {args.input}: {note}", file=sys.stderr)
    name, ck = args.inpainter, args.checkpoint
    if name is None:
        name, ck = best_inpainter(args.models, args.metrics)
        print(f"repair: image source {name}" + (f" ({ck})" if ck else
              f" (no trained model in {args.models}/)"), file=sys.stderr)
    elif ck is None:               # a named network: the user's trained one, else the shipped one
        from srcurvann.inpaint.base import model_file, shipped_model

        if not model_file(args.models, name).is_file() and shipped_model(name) is not None:
            ck = shipped_model(name)
            print(f"repair: image source {name} (shipped weights {ck})", file=sys.stderr)
    try:
        source = make_source(name, cfg, checkpoint=ck, models=args.models)
    except Exception as exc:
        print(f"repair: inpainter '{name}': {exc}", file=sys.stderr)
        return 2
    kw = repair_kwargs(cfg)
    if args.deform:
        kw["deform"] = args.deform
    t0 = time.perf_counter()
    try:
        r = repair_mesh(V, F, source, **kw)
    except (ValueError, RuntimeError) as exc:
        print(f"repair: {args.input}: {exc}", file=sys.stderr)
        return 1
    try:
        save_mesh(args.output, r.V, r.F)
    except OSError as exc:
        print(f"repair: {args.output}: cannot write: {exc.strerror or exc}", file=sys.stderr)
        return 2
    deformed = sum(1 for h in r.holes if h.get("deformed"))
    print(f"repair: {args.input} -> {args.output}: {len(r.holes)} holes, {deformed} deformed with "
          f"{name} + {kw['deform']}, {len(r.V) - r.n_original} new vertices, "
          f"{time.perf_counter() - t0:.2f} s", file=sys.stderr)
    for w in r.warnings:
        print(f"  warning: {w}", file=sys.stderr)
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="srcurvann", description=__doc__.splitlines()[0],
        epilog="exit codes: " + ", ".join(f"{k} {v}" for k, v in EXIT_CODES.items()))
    sub = parser.add_subparsers(dest="command", required=True)
    for name, stage in STAGES.items():
        cmd = "repair-benchmark" if name == "repair" else name
        add_stage_arguments(sub.add_parser(cmd, help=stage.help), name)
    rp = sub.add_parser("repair", help="repair the holes of one mesh (OBJ/OFF/PLY/STL)")
    rp.add_argument("input", type=Path)
    rp.add_argument("-o", "--output", type=Path, required=True)
    rp.add_argument("--inpainter", default=None,
                    help="curvunet, lama, aot, comodgan, crfill, tfill, biharmonic, telea, ns, "
                         "identity (default: a trained model in --models, else the shipped "
                         "curvunet prior, else identity)")
    rp.add_argument("--checkpoint", type=Path, default=None, help="a model.pt for the inpainter")
    rp.add_argument("--deform", choices=["fairing", "paper"], default=None)
    rp.add_argument("--models", type=Path, default=Path("models"))
    rp.add_argument("--metrics", type=Path, default=Path("metrics/inpainting.json"))
    rp.add_argument("--params", type=Path, default=Path("params.yaml"))
    rp.add_argument("--set", dest="overrides", action="append", default=[], metavar="key=value")
    chk = sub.add_parser("check", help="say whether select would accept each mesh file, and why not")
    chk.add_argument("files", nargs="+", type=Path)
    chk.add_argument("--params", type=Path, default=Path("params.yaml"))
    chk.add_argument("--set", dest="overrides", action="append", default=[], metavar="key=value")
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
        if args.command == "repair":
            return _repair(args)
        return run_stage("repair" if args.command == "repair-benchmark" else args.command, args)
    except KeyboardInterrupt:
        print("srcurvann: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:           # never a traceback: one line, naming the input
        where = getattr(args, "input", None) or ""
        print(f"srcurvann {args.command}: {where}{': ' if where else ''}internal error: "
              f"{type(exc).__name__}: {str(exc).strip().splitlines()[0] if str(exc).strip() else ''}"
              f" (please report this line)", file=sys.stderr)
        return 3


if __name__ == "__main__":
    raise SystemExit(main())

"""The ``srcurvann`` console script.

``srcurvann STAGE [--opt PATH] [key=value ...]`` runs a pipeline stage exactly as ``dvc repro``
does (same params, same library call; the ``repair`` stage is ``srcurvann repair-benchmark``);
``srcurvann repair IN -o OUT [--inpainter NAME] [--checkpoint PATH]`` repairs the holes of one
mesh; ``srcurvann check FILE ...`` says for each mesh file whether ``select`` would accept it, and
why not.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from srcurvann.pipeline import STAGES, add_stage_arguments, run_stage


def _check(args) -> int:
    from srcurvann.core.config import ConfigError, load_params, to_kwargs
    from srcurvann.dataset.clean import Rejected, clean_mesh
    from srcurvann.mesh.io import MeshError, load_mesh

    try:
        sel = to_kwargs(load_params(args.params, args.overrides).select)
    except ConfigError as exc:
        print(f"check: {exc}", file=sys.stderr)
        return 2
    sel.pop("extensions")
    bad = 0
    for path in args.files:
        try:
            V, F = load_mesh(path)
            res = clean_mesh(V, F, **sel)
            extra = f" ({'; '.join(res.notes)})" if res.notes else ""
            print(f"{path}: ok, {len(res.V)} vertices, {len(res.F)} faces, genus {res.genus}{extra}")
        except (MeshError, Rejected) as exc:
            bad += 1
            print(f"{path}: rejected: {exc.reason if isinstance(exc, MeshError) else exc}")
    return 1 if bad else 0


def _params_path(path: Path) -> Path:
    """``path`` if it exists, else the repository's ``params.yaml`` (running outside the repo)."""
    if path.is_file():
        return path
    repo = Path(__file__).resolve().parents[2] / "params.yaml"
    return repo if repo.is_file() else path


# Without a trained model: the identity source, the best one that measured no worse than Liepa on
# the dev set (benchmarks/repair_oracle.py: identity 0.960x fine-only, 0.944x coarse to fine,
# never worse on any of 21 meshes; biharmonic 1.04x / 1.22x, Telea 1.22x / 1.48x).
DEFAULT_SOURCE = "identity"


def best_inpainter(models: Path, metrics: Path):
    """``(name, checkpoint)`` of the trained model with the lowest hole L1 in
    ``metrics/inpainting.json`` (or any trained model), else ``(DEFAULT_SOURCE, None)``."""
    import json

    trained = sorted(p.parent.name for p in models.glob("*/model.pt"))
    if not trained:
        return DEFAULT_SOURCE, None
    if metrics.is_file():
        res = json.loads(metrics.read_text()).get("methods", {})
        scored = sorted((res[m]["l1_hole"], m) for m in trained if m in res)
        if scored:
            return scored[0][1], models / scored[0][1] / "model.pt"
    return trained[0], models / trained[0] / "model.pt"


def _repair(args) -> int:
    import time

    from srcurvann.core.config import ConfigError, load_params
    from srcurvann.dataset.clean import defects
    from srcurvann.mesh import topology as topo
    from srcurvann.mesh.io import MeshError, load_mesh, save_mesh
    from srcurvann.repair.core import repair_mesh
    from srcurvann.repair.run import make_source, repair_kwargs

    try:
        cfg = load_params(_params_path(args.params), args.overrides)
    except ConfigError as exc:
        print(f"repair: {exc}", file=sys.stderr)
        return 2
    try:
        V, F = load_mesh(args.input)
    except MeshError as exc:
        print(f"repair: {exc}", file=sys.stderr)
        return 2
    # holes and several components are what repair handles; anything else is refused
    why = [d for d in defects(topo.topology_report(F, len(V)), F)
           if not d.startswith(("open:", "several components"))]
    if why:
        print(f"repair: {args.input}: {', '.join(why)}; only holes in a manifold, consistently "
              f"oriented mesh can be repaired (see `srcurvann check`)", file=sys.stderr)
        return 2
    name, ck = args.inpainter, args.checkpoint
    if name is None:
        name, ck = best_inpainter(args.models, args.metrics)
        print(f"repair: image source {name}" + (f" ({ck})" if ck else
              f" (no trained model in {args.models}/)"), file=sys.stderr)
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
    save_mesh(args.output, r.V, r.F)
    deformed = sum(1 for h in r.holes if h.get("deformed"))
    print(f"repair: {args.input} -> {args.output}: {len(r.holes)} holes, {deformed} deformed with "
          f"{name} + {kw['deform']}, {len(r.V) - r.n_original} new vertices, "
          f"{time.perf_counter() - t0:.2f} s", file=sys.stderr)
    for w in r.warnings:
        print(f"  warning: {w}", file=sys.stderr)
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="srcurvann", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name, stage in STAGES.items():
        cmd = "repair-benchmark" if name == "repair" else name
        add_stage_arguments(sub.add_parser(cmd, help=stage.help), name)
    rp = sub.add_parser("repair", help="repair the holes of one mesh (OBJ/OFF/PLY/STL)")
    rp.add_argument("input", type=Path)
    rp.add_argument("-o", "--output", type=Path, required=True)
    rp.add_argument("--inpainter", default=None,
                    help="lama, aot, comodgan, crfill, tfill, biharmonic, telea, ns, identity "
                         "(default: the best trained model, else identity)")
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
    args = parser.parse_args(argv)
    if args.command == "check":
        return _check(args)
    if args.command == "repair":
        return _repair(args)
    return run_stage("repair" if args.command == "repair-benchmark" else args.command, args)


if __name__ == "__main__":
    raise SystemExit(main())

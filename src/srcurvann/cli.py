"""The ``srcurvann`` console script.

``srcurvann generate|select|perforate|patches|augment|train|evaluate_images [--opt PATH] [key=value ...]`` runs a pipeline stage exactly
as ``dvc repro`` does (same params, same library call); ``srcurvann check FILE ...`` says for each
mesh file whether ``select`` would accept it, and why not.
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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="srcurvann", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name, stage in STAGES.items():
        add_stage_arguments(sub.add_parser(name, help=stage.help), name)
    chk = sub.add_parser("check", help="say whether select would accept each mesh file, and why not")
    chk.add_argument("files", nargs="+", type=Path)
    chk.add_argument("--params", type=Path, default=Path("params.yaml"))
    chk.add_argument("--set", dest="overrides", action="append", default=[], metavar="key=value")
    args = parser.parse_args(argv)
    if args.command == "check":
        return _check(args)
    return run_stage(args.command, args)


if __name__ == "__main__":
    raise SystemExit(main())

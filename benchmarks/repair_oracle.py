"""Hole-region error of the repair methods against Liepa alone, per perforated mesh, side by side.

    python benchmarks/repair_oracle.py --data /tmp/devrun [--methods liepa oracle identity ...]
                                       [--modes fine c2f] [--set damping=0.01 ...]

``--data`` holds ``selected/`` and ``perforated/`` (the outputs of those stages, e.g. of
``../shared/meshes/dev`` with ``split.test_fraction=1``). A method is ``liepa`` or
``SOURCE[@CHECKPOINT[+CHECKPOINT...]][:DEFORM]`` (see :mod:`srcurvann.repair.ratios`: several
snapshots of one training run give its learning curve in one call; ``a.pt+b.pt`` is their
ensemble). Per row: the median over meshes of the per-mesh ratio to ``liepa``, how many meshes
are better than Liepa, the worst ratio, and seconds per mesh (whole repair). The identity rows
are the floor, the oracle rows the ceiling.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from srcurvann.repair.ratios import format_table, ratio_table


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--methods", nargs="+", default=["liepa", "identity", "oracle", "biharmonic"])
    ap.add_argument("--modes", nargs="+", default=["fine", "c2f"], choices=["fine", "c2f"])
    ap.add_argument("--set", nargs="*", default=[], help="repair.* overrides, e.g. damping=0.01")
    ap.add_argument("--limit", type=int, default=None)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--models", type=Path, default=None,
                    help="a folder of trained models (default: the shipped weights)")
    ap.add_argument("--params", type=Path, default=Path("params.yaml"))
    ap.add_argument("--json", type=Path, default=None, help="also write the per-mesh errors here")
    args = ap.parse_args()
    overrides = [f"repair.{s}" for s in args.set]
    t = ratio_table(args.data, args.methods, modes=args.modes, params=args.params,
                    overrides=overrides, models=args.models, workers=args.workers,
                    limit=args.limit)
    for n, why in t["failed"].items():
        print(f"FAILED {n}: {why}")
    for n in t["names"]:
        e = t["per_mesh"][n]["err"]
        print(f"{n:>20} " + " ".join(f"{row}={e[row] / e['liepa']:.3f}" for row in t["rows"]))
    print(f"\n{len(t['names'])} meshes from {args.data}; c2f density {t['c2f_density']}; "
          f"overrides {args.set or 'none'}")
    print(format_table(t))
    if args.json:
        args.json.write_text(json.dumps({"rows": t["rows"], "per_mesh": t["per_mesh"]}, indent=1))


if __name__ == "__main__":
    main()

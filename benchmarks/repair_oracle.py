"""Hole-region error of the repair methods against Liepa alone, per perforated mesh, side by side.

    python benchmarks/repair_oracle.py --data /tmp/devrun [--methods liepa oracle:fairing ...]
                                       [--set damping=0.01 ...]

``--data`` holds ``selected/`` and ``perforated/`` (the outputs of those stages, e.g. of
``../shared/meshes/dev`` with ``split.test_fraction=1``). A method is ``liepa`` or
``SOURCE:DEFORM`` with SOURCE ``oracle`` or any inpainter name (``biharmonic``, ``lama``, ...)
and DEFORM ``fairing`` or ``paper``. The error is the mean distance from points sampled on the
ground truth's hole faces to the repaired surface (units of the bounding-box diagonal); the
figure is the median over meshes of the per-mesh ratio to ``liepa``. Also prints seconds per
mesh (whole repair) against face count.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from srcurvann.core.config import load_params
from srcurvann.evaluate.metrics import hole_distance
from srcurvann.mesh.io import load_mesh
from srcurvann.repair.run import make_source, repair_kwargs
from srcurvann.repair.core import repair_mesh


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--methods", nargs="+", default=["liepa", "oracle:fairing", "oracle:paper",
                                                     "biharmonic:fairing"])
    ap.add_argument("--set", nargs="*", default=[], help="repair.* overrides, e.g. damping=0.01")
    ap.add_argument("--limit", type=int, default=None)
    ap.add_argument("--params", type=Path, default=Path("params.yaml"))
    args = ap.parse_args()
    cfg = load_params(args.params, [f"repair.{s}" for s in args.set])
    names = sorted(p.stem for p in (args.data / "perforated" / "meshes").glob("*.ply"))[: args.limit]
    err = {m: {} for m in args.methods}
    secs = {m: {} for m in args.methods}
    faces = {}
    for name in names:
        Vp, Fp = load_mesh(args.data / "perforated" / "meshes" / f"{name}.ply")
        Vg, Fg = load_mesh(args.data / "selected" / "meshes" / f"{name}.ply")
        rec = json.loads((args.data / "perforated" / "holes" / f"{name}.json").read_text())
        faces[name] = len(Fp)
        for m in args.methods:
            src, _, deform = m.partition(":")
            kw = repair_kwargs(cfg) | ({"deform": deform} if deform else {})
            source = None if src == "liepa" else make_source(src, cfg, gt=(Vg, Fg, rec))
            t0 = time.perf_counter()
            r = repair_mesh(Vp, Fp, source, **kw)
            secs[m][name] = time.perf_counter() - t0
            err[m][name] = hole_distance(Vg, Fg, rec["removed_faces"], r.V, r.F)["mean"]
        print(name, " ".join(f"{m}={err[m][name] / err['liepa'][name]:.3f}" for m in args.methods),
              flush=True)
    print(f"\n{len(names)} meshes from {args.data}; overrides {args.set or 'none'}")
    print(f"{'method':>22} {'median ratio':>12} {'better on':>9} {'median s':>9} {'max s':>7}")
    for m in args.methods:
        ratios = np.array([err[m][n] / err["liepa"][n] for n in names])
        print(f"{m:>22} {np.median(ratios):>12.3f} {int((ratios < 1).sum()):>5}/{len(names):<3} "
              f"{np.median(list(secs[m].values())):>9.2f} {max(secs[m].values()):>7.2f}")
    print("\nseconds per mesh against faces:")
    for n in sorted(names, key=faces.get):
        print(f"{n:>20} {faces[n]:>7} " + " ".join(f"{m}={secs[m][n]:.2f}" for m in args.methods))


if __name__ == "__main__":
    main()

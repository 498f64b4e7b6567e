"""Hole-region error of the repair methods against Liepa alone, per perforated mesh, side by side.

    python benchmarks/repair_oracle.py --data /tmp/devrun [--methods liepa oracle identity ...]
                                       [--modes fine c2f] [--set damping=0.01 ...]

``--data`` holds ``selected/`` and ``perforated/`` (the outputs of those stages, e.g. of
``../shared/meshes/dev`` with ``split.test_fraction=1``). A method is ``liepa`` or
``SOURCE[@CHECKPOINT][:DEFORM]`` with SOURCE ``oracle``, ``identity`` or any inpainter name
(``biharmonic``, ``curvunet``, ``lama``, ...; learned ones from ``--models``, or from CHECKPOINT,
so several snapshots of one training run give its learning curve in one call) and DEFORM
``fairing`` or ``paper`` (default: the params'). Every method but ``liepa`` runs in each of ``--modes``: ``fine`` (fine only,
``repair.coarse_density: null``) and ``c2f`` (coarse to fine at the params' density, or 0.8 when
the params say null). The error is the mean distance from points sampled on the ground truth's
hole faces to the repaired surface (units of the bounding-box diagonal); the table gives, per
row, the median over meshes of the per-mesh ratio to ``liepa``, how many meshes are better than
Liepa, the worst ratio, and seconds per mesh (whole repair). The identity rows are the floor
(the machinery around the network must cost nothing), the oracle rows the ceiling.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from srcurvann.core.config import load_params
from srcurvann.core.executor import map_items
from srcurvann.evaluate.metrics import hole_distance
from srcurvann.mesh.io import load_mesh
from srcurvann.repair.core import repair_mesh
from srcurvann.repair.run import make_source, repair_kwargs


def rows_of(methods, modes):
    """Row names: ``liepa`` once, every other method once per mode (``SOURCE:DEFORM/MODE``)."""
    out = []
    for m in methods:
        if m == "liepa":
            out.append("liepa")
        else:
            out += [f"{m}/{mode}" for mode in modes]
    return out


def one_mesh(name, *, data, rows, params, overrides, models, c2f_density):
    cfg = load_params(params, overrides)
    Vp, Fp = load_mesh(Path(data) / "perforated" / "meshes" / f"{name}.ply")
    Vg, Fg = load_mesh(Path(data) / "selected" / "meshes" / f"{name}.ply")
    rec = json.loads((Path(data) / "perforated" / "holes" / f"{name}.json").read_text())
    err, secs = {}, {}
    for row in rows:
        m, mode = (row, "") if row == "liepa" else row.rsplit("/", 1)
        src, _, deform = m.partition(":")
        src, _, ck = src.partition("@")
        kw = repair_kwargs(cfg) | ({"deform": deform} if deform else {})
        kw["coarse_density"] = None if mode in ("", "fine") else c2f_density
        source = None if src == "liepa" else make_source(src, cfg, gt=(Vg, Fg, rec), models=models,
                                                         checkpoint=ck or None)
        t0 = time.perf_counter()
        r = repair_mesh(Vp, Fp, source, **kw)
        secs[row] = time.perf_counter() - t0
        err[row] = hole_distance(Vg, Fg, rec["removed_faces"], r.V, r.F)["mean"]
    return {"err": err, "secs": secs, "faces": len(Fp)}


def summarize(err, names, rows):
    """Per row: (median ratio to liepa, count better, worst ratio)."""
    out = {}
    for row in rows:
        ratios = np.array([err[n][row] / err[n]["liepa"] for n in names])
        out[row] = (float(np.median(ratios)), int((ratios < 1 - 1e-9).sum()), float(ratios.max()))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--methods", nargs="+", default=["liepa", "identity", "oracle", "biharmonic"])
    ap.add_argument("--modes", nargs="+", default=["fine", "c2f"], choices=["fine", "c2f"])
    ap.add_argument("--set", nargs="*", default=[], help="repair.* overrides, e.g. damping=0.01")
    ap.add_argument("--limit", type=int, default=None)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--models", type=Path, default=Path("models"))
    ap.add_argument("--params", type=Path, default=Path("params.yaml"))
    ap.add_argument("--json", type=Path, default=None, help="also write the per-mesh errors here")
    args = ap.parse_args()
    if "liepa" not in args.methods:
        args.methods = ["liepa", *args.methods]
    overrides = [f"repair.{s}" for s in args.set]
    cfg = load_params(args.params, overrides)
    c2f = cfg.repair.coarse_density if cfg.repair.coarse_density is not None else 0.8
    rows = rows_of(args.methods, args.modes)
    names = sorted(p.stem for p in (args.data / "perforated" / "meshes").glob("*.ply"))[: args.limit]
    res = map_items(one_mesh, names, workers=args.workers, desc="repair_oracle",
                    data=str(args.data), rows=rows, params=str(args.params), overrides=overrides,
                    models=str(args.models), c2f_density=c2f)
    bad = [r for r in res if not r.ok]
    for r in bad:
        print(f"FAILED {r.name}: {r.error}")
    ok = {n: r.value for n, r in zip(names, res) if r.ok}
    names = [n for n in names if n in ok]
    err = {n: ok[n]["err"] for n in names}
    for n in names:
        print(f"{n:>20} " + " ".join(f"{row}={err[n][row] / err[n]['liepa']:.3f}" for row in rows))
    print(f"\n{len(names)} meshes from {args.data}; c2f density {c2f}; overrides {args.set or 'none'}")
    print(f"{'method':>26} {'median ratio':>12} {'better on':>9} {'worst':>6} {'median s':>9} "
          f"{'max s':>7}")
    summ = summarize(err, names, rows)
    for row in rows:
        med, better, worst = summ[row]
        s = [ok[n]["secs"][row] for n in names]
        print(f"{row:>26} {med:>12.3f} {better:>5}/{len(names):<3} {worst:>6.3f} "
              f"{np.median(s):>9.2f} {max(s):>7.2f}")
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "per_mesh": ok}, indent=1))


if __name__ == "__main__":
    main()

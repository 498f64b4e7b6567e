"""The coarse fill against CGAL's own: the repair's local Liepa fill (each hole on its
neighbourhood, in the normalized frame) beside plain ``triangulate_refine_and_fair_hole`` on the
whole mesh, scored by the hole-region mean distance to the truth, per perforated mesh.

    python benchmarks/coarse_fill.py --data /tmp/dev [--variants local whole ...] [--workers 2]

``--data`` holds ``selected/`` and ``perforated/`` (the outputs of those stages). Variants:

- ``local``: the repair's fill (``repair_mesh`` with no source: what every table's Liepa row is);
- ``whole``: :func:`srcurvann.roi.fill.whole_mesh_fill` on the mesh as it is (the reference);
- ``whole-normalized``: the same in the repair's normalized frame (the frame alone);
- ``local-raw``: the local fill in the mesh's own frame (``liepa_fill`` without normalizing);
- ``local-rings=K``: the local fill with ``K`` rings of neighbourhood.

Prints per mesh each variant's error over ``whole``'s and its new vertex count, then the median,
best and worst ratio.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np


def run_variant(name, Vp, Fp):
    from srcurvann.mesh.normalize import normalize
    from srcurvann.repair.core import repair_mesh
    from srcurvann.repair.settings import RepairSettings
    from srcurvann.roi.fill import liepa_fill, whole_mesh_fill

    if name == "local":
        r = repair_mesh(Vp, Fp, None, RepairSettings.defaults())
        return r.V, r.F
    if name == "whole":
        return whole_mesh_fill(Vp, Fp)
    if name == "whole-normalized":
        Vn, c, s = normalize(Vp)
        V2, F2 = whole_mesh_fill(Vn, Fp)
        V2 = V2 / s + c
        V2[:len(Vp)] = Vp
        return V2, F2
    if name == "local-raw":
        f = liepa_fill(Vp, Fp)
        return f.V, f.F
    if name.startswith("local-rings="):
        Vn, c, s = normalize(Vp)
        f = liepa_fill(Vn, Fp, rings=int(name.split("=")[1]))
        V2 = f.V / s + c
        V2[:len(Vp)] = Vp
        return V2, f.F
    raise ValueError(f"unknown variant {name}")


def one(name, *, data, variants):
    from srcurvann.dataset.perforate import load_case
    from srcurvann.evaluate.metrics import hole_distance

    c = load_case(data, name)
    out = {}
    for v in ["whole", *[x for x in variants if x != "whole"]]:
        t0 = time.perf_counter()
        V2, F2 = run_variant(v, c.V, c.F)
        secs = time.perf_counter() - t0
        err = hole_distance(c.Vg, c.Fg, c.record["removed_faces"], V2, F2)["mean"]
        out[v] = {"err": err, "new": int(len(V2) - len(c.V)), "secs": secs}
    return out


def main():
    from srcurvann.core.executor import map_items
    from srcurvann.dataset.perforate import case_names

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--variants", nargs="+", default=["local", "whole"])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--limit", type=int, default=None)
    args = ap.parse_args()
    names = case_names(args.data)[:args.limit]
    res = map_items(one, names, workers=args.workers, desc="coarse fill", data=str(args.data),
                    variants=list(args.variants))
    vs = [v for v in args.variants if v != "whole"]
    print(f"{'mesh':<24} {'whole err':>10} {'new':>6} " +
          " ".join(f"{v + ' / whole':>22} {'new':>6}" for v in vs))
    ratios = {v: [] for v in vs}
    for n, r in zip(names, res):
        if not r.ok:
            print(f"{n:<24} failed: {r.error}")
            continue
        o = r.value
        row = f"{n:<24} {o['whole']['err']:>10.3e} {o['whole']['new']:>6} "
        for v in vs:
            q = o[v]["err"] / o["whole"]["err"]
            ratios[v].append(q)
            row += f"{q:>22.4f} {o[v]['new']:>6} "
        print(row)
    for v in vs:
        q = np.array(ratios[v])
        print(f"{v}: median {np.median(q):.4f}, {int((q < 1).sum())} better, "
              f"{int((q > 1.01).sum())} worse by more than 1 %, worst {q.max():.4f}, "
              f"best {q.min():.4f} ({len(q)} meshes)")


if __name__ == "__main__":
    main()

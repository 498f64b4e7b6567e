"""A ratio-benchmark set at another density: the selected meshes of one split, Loop-subdivided,
perforated with many small holes.

    python benchmarks/subdivided_set.py --src /tmp/real/selected --out /tmp/real/valx4 \
        [--split val] [--levels 1] [--holes 10] [--min-fraction 0.005] [--max-fraction 0.02]

The same small hole has twice the boundary edges on a mesh subdivided once, so this set tests
what depends on the edge count rather than on the hole's size on the surface (the routing of
the shipped prior, ``srcurvann.inpaint.ensemble``). ``--min/max-fraction`` bound the vertices
removed by all the holes together, as ``perforate`` does. Writes ``OUT/selected/meshes``,
``OUT/perforated/{meshes,holes}`` for ``benchmarks/repair_oracle.py --data OUT``; seeded by
``--seed`` and the mesh's name, so a rerun writes the same files. A mesh that takes no valid
perforation is reported and left out.
"""
from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    import trimesh

    from srcurvann.core.seeding import rng_for
    from srcurvann.dataset.perforate import perforate, write_perforation
    from srcurvann.mesh.io import load_mesh, save_ply

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--src", type=Path, required=True, help="a select stage's output")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--split", default="val")
    ap.add_argument("--levels", type=int, default=1, help="Loop subdivisions")
    ap.add_argument("--holes", type=int, default=10)
    ap.add_argument("--min-fraction", type=float, default=0.005)
    ap.add_argument("--max-fraction", type=float, default=0.02)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    rows = list(csv.DictReader(open(args.src / "manifest.csv")))
    names = [r["name"] for r in rows if r["split"] == args.split and r["accepted"] == "True"]
    done = 0
    for name in names:
        V, F = load_mesh(args.src / "meshes" / f"{name}.ply")
        if args.levels:
            V, F = trimesh.remesh.subdivide_loop(V, F, iterations=args.levels)
        V, F = np.asarray(V, np.float64), np.asarray(F, np.int64)
        try:
            p = perforate(V, F, rng=rng_for(args.seed, "subdivided", name), n_holes=args.holes,
                          min_fraction=args.min_fraction, max_fraction=args.max_fraction,
                          max_retries=10)
        except Exception as exc:                     # noqa: BLE001 - report and go on
            print(f"{name}: left out: {type(exc).__name__}: {exc}")
            continue
        save_ply(args.out / "selected" / "meshes" / f"{name}.ply", V, F)
        write_perforation(args.out / "perforated", name, V, F, p, seed=args.seed)
        done += 1
        print(f"{name}: {len(F)} faces, {args.holes} holes", flush=True)
    print(f"{done} of {len(names)} {args.split} meshes in {args.out}")
    return 0 if done else 1


if __name__ == "__main__":
    raise SystemExit(main())

"""Wall time of `select` + `perforate` over a mesh folder with 1 and 2 workers (side by side).

    python benchmarks/select_perforate.py [--src ../shared/meshes/dev] [--workers 1 2]

Every model is put in the test split so that every selected mesh is perforated. Prints one row
per worker count and the speed-up against the first.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from srcurvann.core.config import load_params, to_kwargs
from srcurvann.dataset.perforate import perforate_dataset
from srcurvann.dataset.select import select_dataset


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--src", type=Path, default=Path("../shared/meshes/dev"))
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--params", type=Path, default=Path("params.yaml"))
    args = ap.parse_args()
    cfg = load_params(args.params, ["split.test_fraction=1.0", "perforate.splits=[test]"])
    rows = []
    for w in args.workers:
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            t0 = time.perf_counter()
            sel = select_dataset(args.src, tmp / "selected", tmp / "reports",
                                 select=to_kwargs(cfg.select), split=to_kwargs(cfg.split),
                                 seed=cfg.seed, workers=w)
            t1 = time.perf_counter()
            perf = perforate_dataset(tmp / "selected", tmp / "perforated", seed=cfg.seed,
                                     perforate=to_kwargs(cfg.perforate), workers=w)
            t2 = time.perf_counter()
        faces = sum(r["F"] for r in sel if r["accepted"])
        rows.append((w, sum(r["accepted"] for r in sel), sum(p["ok"] is True for p in perf),
                     faces, t1 - t0, t2 - t1, t2 - t0))
    print(f"\nsource: {args.src}")
    print(f"{'workers':>7} {'selected':>8} {'perforated':>10} {'faces':>9} {'select s':>9} "
          f"{'perforate s':>11} {'total s':>8} {'speed-up':>8}")
    base = rows[0][-1]
    for w, ns, npf, faces, ts, tp, tt in rows:
        print(f"{w:>7} {ns:>8} {npf:>10} {faces:>9} {ts:>9.2f} {tp:>11.2f} {tt:>8.2f} {base / tt:>8.2f}")


if __name__ == "__main__":
    main()

"""Throughput of `patches` (segment + parametrize + render + mask) and `augment` (shards written,
then read back through the loader), at several image sizes and worker counts, side by side.

    python benchmarks/patches_augment.py [--src ../shared/meshes/dev] [--sizes 128 256]
                                         [--workers 1 2]

The meshes are selected once (all put in the train split so every one is rendered and
augmented); each (size, workers) run then renders the whole set. Prints images/s per run and the
speed-up of each worker count over the first at the same size; then samples/s written by augment
and read by `ShardDataset` through a DataLoader at the first size.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from srcurvann.core.config import load_params, to_kwargs
from srcurvann.dataset.augment import augment_dataset
from srcurvann.dataset.patches import patches_dataset
from srcurvann.dataset.select import select_dataset


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--src", type=Path, default=Path("../shared/meshes/dev"))
    ap.add_argument("--sizes", type=int, nargs="+", default=[128, 256])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--params", type=Path, default=Path("params.yaml"))
    args = ap.parse_args()
    cfg = load_params(args.params, ["split.test_fraction=0.0", "split.val_fraction=0.0",
                                    "patches.splits=[train]"])
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        sel = select_dataset(args.src, tmp / "selected", tmp / "rs", select=to_kwargs(cfg.select),
                             split=to_kwargs(cfg.split), seed=cfg.seed, workers=max(args.workers))
        faces = sum(r["F"] for r in sel if r["accepted"])
        rows = []
        for size in args.sizes:
            for w in args.workers:
                p = to_kwargs(cfg.patches) | {"image_size": size}
                t0 = time.perf_counter()
                idx = patches_dataset(tmp / "selected", tmp / f"p{size}", tmp / "rp", seed=cfg.seed,
                                      patches=p, curvature=to_kwargs(cfg.curvature),
                                      masks=to_kwargs(cfg.masks), workers=w)
                dt = time.perf_counter() - t0
                rows.append((size, w, len(idx), dt))
        print(f"\nsource: {args.src}: {sum(r['accepted'] for r in sel)} meshes, {faces} faces")
        print(f"{'size':>5} {'workers':>7} {'images':>7} {'seconds':>8} {'images/s':>9} {'speed-up':>8}")
        for size, w, n, dt in rows:
            base = next(r[3] for r in rows if r[0] == size)
            print(f"{size:>5} {w:>7} {n:>7} {dt:>8.2f} {n / dt:>9.2f} {base / dt:>8.2f}")

        import torch

        from srcurvann.data import ShardDataset, collate

        size = args.sizes[0]
        print(f"\naugment at {size} px ({cfg.augment.mask_variants} moved masks, "
              f"{len(cfg.augment.variants)} variants):")
        print(f"{'workers':>7} {'samples':>8} {'write s':>8} {'written/s':>10} {'read/s':>8}")
        for w in args.workers:
            t0 = time.perf_counter()
            stats = augment_dataset(tmp / f"p{size}", tmp / f"s{w}", seed=cfg.seed,
                                    augment=to_kwargs(cfg.augment), workers=w)
            dt = time.perf_counter() - t0
            n = stats["splits"]["train"]["samples"]
            ds = ShardDataset(tmp / f"s{w}", "train", shuffle_buffer=1000, seed=0)
            dl = torch.utils.data.DataLoader(ds, batch_size=64, num_workers=w, collate_fn=collate)
            t1 = time.perf_counter()
            got = sum(len(b["key"]) for b in dl)
            rt = time.perf_counter() - t1
            assert got == n, (got, n)
            print(f"{w:>7} {n:>8} {dt:>8.2f} {n / dt:>10.1f} {n / rt:>8.1f}")


if __name__ == "__main__":
    main()

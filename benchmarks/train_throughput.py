"""Training throughput (images/s) of each architecture at several image sizes on this machine.

    python benchmarks/train_throughput.py [--archs lama aot ...] [--sizes 128 256] [--steps 16]

Times ``srcurvann.inpaint.train.train_step`` (one discriminator and one generator update, the
same function the train stage runs) on random batches with the sizes in ``params.yaml``, after
two warm-up steps; data loading is not included (see patches_augment.py for the loader's rate).
Runs on CUDA when available (with AMP, as training does), else the CPU.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch

from srcurvann.core.config import load_params, to_kwargs
from srcurvann.inpaint.nets import ARCHS, build
from srcurvann.inpaint.train import train_step


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--archs", nargs="+", default=None)
    ap.add_argument("--sizes", type=int, nargs="+", default=[128, 256])
    ap.add_argument("--steps", type=int, default=16)
    ap.add_argument("--batch", type=int, default=None)
    ap.add_argument("--params", type=Path, default=Path("params.yaml"))
    args = ap.parse_args()
    cfg = to_kwargs(load_params(args.params).train)
    dev = torch.device("cuda" if torch.cuda.is_available() else "cpu")
    amp = dev.type == "cuda" and cfg["amp"]
    bs = args.batch or cfg["batch_size"]
    print(f"device {dev}, threads {torch.get_num_threads()}, batch {bs}, amp {amp}")
    print(f"{'arch':>8} {'size':>5} {'G params':>9} {'images/s':>9} {'s/step':>7}")
    for arch in args.archs or cfg["archs"]:
        for size in args.sizes:
            torch.manual_seed(0)
            sizes = cfg.get(arch) or {}
            G, D, scheme, _ = build(arch, sizes.get("generator"), sizes.get("discriminator"))
            G.to(dev), D.to(dev)
            optG = torch.optim.Adam(G.parameters(), lr=cfg["lr"], betas=tuple(cfg["betas"]))
            optD = torch.optim.Adam(D.parameters(), lr=cfg["lr_d"], betas=tuple(cfg["betas"]))
            scaler = torch.amp.GradScaler("cuda", enabled=amp)
            img = torch.rand(bs, 3, size, size, device=dev)
            mask = (torch.rand(bs, 1, size // 8, size // 8, device=dev) > 0.7).float()
            mask = torch.nn.functional.interpolate(mask, size=(size, size))
            valid = torch.ones_like(mask)
            kw = dict(optG=optG, optD=optD, scaler=scaler, weights=cfg["loss"], amp=amp)
            for _ in range(2):
                train_step(G, D, scheme, img, mask, valid, **kw)
            if dev.type == "cuda":
                torch.cuda.synchronize()
            t0 = time.perf_counter()
            for i in range(args.steps):        # lazy R1 (Co-Mod-GAN) falls on step 0 of each 16
                train_step(G, D, scheme, img, mask, valid, step=i, r1_every=ARCHS[arch].r1_every,
                           **kw)
            if dev.type == "cuda":
                torch.cuda.synchronize()
            dt = (time.perf_counter() - t0) / args.steps
            n = sum(p.numel() for p in G.parameters())
            print(f"{arch:>8} {size:>5} {n / 1e6:>8.2f}M {bs / dt:>9.2f} {dt:>7.3f}")


if __name__ == "__main__":
    main()

"""`stages.train` with a conservative hole loss, the model card's experiment ("The gate's pool
and fallback ..."): L1 plus ``CONS_BETA`` times the prediction's distance outside the interval
between the input ``t`` and the target, so a correction that overshoots the truth or goes the
wrong way costs ``1 + CONS_BETA`` per unit and one that stops short costs 1. The term is patched
into :mod:`srcurvann.inpaint.train` for this process only (the library and every `dvc` stage
are untouched). Run it from the repository root with the `stages.train` arguments:

    CONS_BETA=2 python benchmarks/conservative_loss.py --arch curvunet --shards PAIRS --out DIR \
        seed=1 train.steps=400 train.curvunet.init_from=PRIOR_2025.pt ...

Judge its snapshots as any other (``benchmarks/swap_member.py``, then ``repair_oracle.py`` on
the val split).
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

import torch


def outside(pred, inp, target):
    """Per pixel, how far ``pred`` lies outside the interval between ``inp`` and ``target``."""
    lo, hi = torch.minimum(inp, target), torch.maximum(inp, target)
    return torch.relu(lo - pred) + torch.relu(pred - hi)


def patch(train_module, beta: float) -> None:
    """Add ``beta`` times the hole mean of :func:`outside` to the training L1 of
    ``train_module`` (its ``masked_l1`` with a gradient; evaluation keeps the plain L1)."""
    state = {}
    gi, ml = train_module.generator_input, train_module.masked_l1

    def generator_input(encoding, inp, mask, valid):
        state["inp"] = inp
        return gi(encoding, inp, mask, valid)

    def masked_l1(pred, target, mask, valid, *, hole, known):
        base = ml(pred, target, mask, valid, hole=hole, known=known)
        inp = state.get("inp")
        if inp is None or inp.shape != target.shape or not pred.requires_grad:
            return base
        w = valid * mask * hole
        extra = (w * outside(pred, inp, target)).sum() / (w.sum() * pred.shape[1]).clamp_min(1.0)
        return base + beta * extra

    train_module.generator_input, train_module.masked_l1 = generator_input, masked_l1


def main():
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    import srcurvann.inpaint.train as T
    from stages.train import main as train_main

    patch(T, float(os.environ.get("CONS_BETA", "2.0")))
    return train_main(sys.argv[1:])


if __name__ == "__main__":
    raise SystemExit(main())

"""Image-space figures of scalar priors on the validation pairs of a ``roi_pairs`` shard set: the
hole L1 to the truth's image, the size of the correction (mean ``|p - t|`` in the hole) and the
share of the true correction it makes (the projection of ``p - t`` on ``truth - t``), with the
identity (``p = t``) as the first row. Set beside ``benchmarks/repair_oracle.py``'s repair ratios
of the same checkpoints, it says whether a lower image loss buys a better repair (on the
train-real pairs it does not: the model card, "Retraining the large-hole member").

    python benchmarks/pair_metrics.py --shards /tmp/real/pairsL CKPT.pt [CKPT.pt ...] [--batches 16]

A checkpoint is a model file or an ensemble file (its ``state_dict``, the large-hole member).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def pair_metrics(nets: dict, shards, *, batches: int = 16, batch_size: int = 16) -> dict:
    """``{name: {"l1": ..., "correction": ..., "share": ...}}`` over the first ``batches``
    validation batches (``"identity"`` first); ``nets`` maps names to scalar generators."""
    import torch

    from srcurvann.data import ShardDataset, collate
    from srcurvann.inpaint.nets import generator_input

    dl = torch.utils.data.DataLoader(ShardDataset(shards, "val", encoding="scalar"),
                                     batch_size=batch_size, collate_fn=collate)
    sums = {k: np.zeros(4) for k in ["identity", *nets]}
    n = 0.0
    with torch.no_grad():
        for i, b in enumerate(dl):
            if i >= batches:
                break
            img, inp, mask, valid = (b[k] for k in ("image", "input", "mask", "valid"))
            hole = mask * valid
            true = img - inp
            n += float(hole.sum())
            for k in sums:
                p = inp if k == "identity" else nets[k](generator_input("scalar", inp, mask, valid))
                c = p.float() - inp
                sums[k] += [float((hole * (p - img).abs()).sum()), float((hole * c.abs()).sum()),
                            float((hole * c * true).sum()), float((hole * true * true).sum())]
    # the share: the least-squares projection of all corrections on the true ones, pooled over
    # pixels (per image it is unstable where an image's true correction is near zero)
    return {k: {"l1": s[0] / max(n, 1.0), "correction": s[1] / max(n, 1.0),
                "share": s[2] / max(s[3], 1e-12)} for k, s in sums.items()}


def load_generator(path):
    import torch

    from srcurvann.inpaint.nets import build

    ck = torch.load(path, map_location="cpu", weights_only=True)
    G = build(ck["arch"], ck.get("generator"))[0]
    G.load_state_dict(ck["state_dict"])
    return G.eval()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shards", type=Path, required=True, help="a roi_pairs output (val-*.tar)")
    ap.add_argument("checkpoints", nargs="+", type=Path)
    ap.add_argument("--batches", type=int, default=16)
    ap.add_argument("--batch-size", type=int, default=16)
    args = ap.parse_args()
    nets = {str(p): load_generator(p) for p in args.checkpoints}
    res = pair_metrics(nets, args.shards, batches=args.batches, batch_size=args.batch_size)
    print(f"{'source':>60} {'hole L1':>8} {'|p - t|':>8} {'share':>6}")
    for k, v in res.items():
        print(f"{k[-60:]:>60} {v['l1']:8.4f} {v['correction']:8.4f} {v['share']:6.3f}")


if __name__ == "__main__":
    main()

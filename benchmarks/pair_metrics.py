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
import json
from pathlib import Path

import numpy as np


def pair_metrics(nets: dict, shards, *, batches: int = 16, batch_size: int = 16,
                 transform: str = "arctan", scale: float = 8.0, resolution=None) -> dict:
    """``{name: {"l1", "correction", "share", "h_l1", "known_l1", "bias", "h_bias"}}`` over the
    first ``batches`` validation batches (``"identity"`` first); ``nets`` maps names to scalar
    generators; ``resolution`` keeps only the pairs of that ``roi_pairs`` resolution variant
    (1.0: the meshes as they are, as the val split's benchmark repairs them). ``h_l1`` is the
    hole L1 of the decoded mean curvature (``curvature.transform``, ``curvature.scale``), the
    quantity the fairing fits: the colormap's arctan makes a small ``t`` error near either end a
    large curvature error. ``known_l1``: the L1 on the known pixels (the ring around the hole),
    which a residual network should return unchanged. ``bias``, ``h_bias``: the mean over
    images of the absolute hole-mean signed error, in ``t`` and in curvature (a bias the
    fairing integrates into a bulge or a dent over the whole hole)."""
    import torch

    from srcurvann.data import ShardDataset, collate
    from srcurvann.images.colormap import unsquash
    from srcurvann.inpaint.nets import generator_input

    def decode(t):
        return torch.from_numpy(unsquash(t.double().numpy(), transform=transform, scale=scale))

    rw = None
    if resolution is not None:          # every variant the shard set holds, all but one at 0
        made = json.loads((Path(shards) / "stats.json").read_text())["resolutions"]
        rw = [[float(r), 1.0 if float(r) == resolution else 0.0] for r in set(made)]
    dl = torch.utils.data.DataLoader(ShardDataset(shards, "val", encoding="scalar",
                                                  resolution_weights=rw),
                                     batch_size=batch_size, collate_fn=collate)
    sums = {k: np.zeros(8) for k in ["identity", *nets]}
    n = nk = nimg = 0.0
    with torch.no_grad():
        for i, b in enumerate(dl):
            if i >= batches:
                break
            img, inp, mask, valid = (b[k] for k in ("image", "input", "mask", "valid"))
            hole = mask * valid
            true = img - inp
            known = (1 - mask) * valid
            n += float(hole.sum())
            nk += float(known.sum())
            area = hole.sum((1, 2, 3))
            nimg += float((area > 0).sum())
            for k in sums:
                p = inp if k == "identity" else nets[k](generator_input("scalar", inp, mask, valid))
                c = p.float() - inp
                sums[k] += [float((hole * (p - img).abs()).sum()), float((hole * c.abs()).sum()),
                            float((hole * c * true).sum()), float((hole * true * true).sum()),
                            float((hole * (decode(p) - decode(img)).abs()).sum()),
                            float((known * (p - img).abs()).sum()),
                            float(((hole * (p - img)).sum((1, 2, 3))
                                   / area.clamp_min(1)).abs().sum()),
                            float(((hole * (decode(p) - decode(img))).sum((1, 2, 3))
                                   / area.clamp_min(1)).abs().sum())]
    # the share: the least-squares projection of all corrections on the true ones, pooled over
    # pixels (per image it is unstable where an image's true correction is near zero)
    return {k: {"l1": s[0] / max(n, 1.0), "correction": s[1] / max(n, 1.0),
                "share": s[2] / max(s[3], 1e-12), "h_l1": s[4] / max(n, 1.0),
                "known_l1": s[5] / max(nk, 1.0), "bias": s[6] / max(nimg, 1.0),
                "h_bias": s[7] / max(nimg, 1.0)}
            for k, s in sums.items()}


def load_generator(path):
    """The generator of a model file, or of an ensemble file's large-hole member (its first)."""
    from srcurvann.inpaint.learned import LearnedInpainter

    net = LearnedInpainter.load(path)
    return (net.members[0] if hasattr(net, "members") else net).G


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shards", type=Path, required=True, help="a roi_pairs output (val-*.tar)")
    ap.add_argument("checkpoints", nargs="+", type=Path)
    ap.add_argument("--batches", type=int, default=16)
    ap.add_argument("--batch-size", type=int, default=16)
    ap.add_argument("--resolution", type=float, default=None,
                    help="only the pairs of this roi_pairs resolution variant (1.0: as they are)")
    args = ap.parse_args()
    nets = {str(p): load_generator(p) for p in args.checkpoints}
    res = pair_metrics(nets, args.shards, batches=args.batches, batch_size=args.batch_size,
                       resolution=args.resolution)
    print(f"{'source':>40} {'hole L1':>8} {'|p - t|':>8} {'share':>6} {'H L1':>7} "
          f"{'known L1':>9} {'|bias|':>7} {'|H bias|':>8}")
    for k, v in res.items():
        print(f"{k[-40:]:>40} {v['l1']:8.4f} {v['correction']:8.4f} {v['share']:6.3f} "
              f"{v['h_l1']:7.3f} {v['known_l1']:9.4f} {v['bias']:7.4f} {v['h_bias']:8.3f}")


if __name__ == "__main__":
    main()

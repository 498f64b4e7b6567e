"""Is the prior's predicted scale its real error? A reliability table of a model with a scale
head (or several members) on the repair-time pairs of one split.

    python benchmarks/calibration.py --shards prior/data/pairs_base --split val \
        --model prior/models/scale/model.pt [--json out.json]
    python benchmarks/calibration.py --shards prior/data/pairs_base --split train val \
        --folds prior/data/folds.csv --fold 0 --model prior/cv/conf/fold0/model.pt

With ``--folds`` and ``--fold`` only the pairs of that fold's models are read (a cross-validation
fold's model on the meshes it never saw). A network of offsets reads offset shards
(``prior/data/pairs_offset``); its identity is the offset 0 in place of ``t`` below.

Over the hole's pixels of every pair it compares the predicted Laplace scale ``b`` (the
expected absolute error, :func:`srcurvann.inpaint.ensemble.combined_scale` for an ensemble)
with the error the prediction makes against the truth, ``|p - o|``:

- **pixels**: deciles of ``b``; per decile the mean ``b`` and the mean ``|p - o|`` (calibrated:
  equal), and the share of pixels inside the central 50 % and 90 % intervals (a Laplace law puts
  ``|e| <= b ln 2`` and ``b ln 10`` at those shares);
- **holes**: per image the RMS ``b`` against the RMS error, their Spearman correlation, the
  same quintile table (a Laplace error of scale ``b`` has RMS ``sqrt(2) b``: the table's ratio
  is divided by it, so 1 is calibrated), and whether the hole's signal-to-noise ``snr = RMS(p - t) / RMS(sqrt2 b)``
  (what :class:`srcurvann.roi.source.Confident`'s gate reads) separates the holes where the
  prediction is nearer the truth than the identity (``t``, the fill's own curvature) from those
  where it is not (AUC);
- **shrinkage**: the hole L1 of the prediction, of the identity and of the per-pixel shrunk
  correction ``t + w (p - t)`` at a few ``k`` (``w = r^2 / (r^2 + k 2 b^2)``).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy import stats

LN2, LN10 = np.log(2.0), np.log(10.0)


def collect(model, shards, splits, *, only=None, limit: int | None = None, batch: int = 32):
    """Per hole pixel ``b``, ``|p - o|``, ``r = p - t`` and ``d = t - o``, and per image its
    ``(start, stop)`` range of pixels."""
    import torch

    from srcurvann.data import ShardDataset, collate
    from srcurvann.inpaint.factory import load_model

    inp = load_model(model, device="cpu")
    cols, images = {k: [] for k in ("b", "err", "r", "d")}, []
    n = 0

    def batches():
        for split in splits:
            ds = ShardDataset(shards, split, encoding="scalar")
            if only is not None:
                ds = ShardDataset(shards, split, encoding="scalar",
                                  exclude=set(_models(ds)) - set(only))
            yield from torch.utils.data.DataLoader(ds, batch_size=batch, collate_fn=collate)

    for b in batches():
        t = b["input"][:, 0].numpy().astype(np.float64)
        o = b["image"][:, 0].numpy().astype(np.float64)
        mask, valid = b["mask"][:, 0].numpy() > 0.5, b["valid"][:, 0].numpy() > 0.5
        if inp.field == "offset":                     # one image at a time; the identity is 0
            got = [(inp.complete_field(t[i], mask[i] & valid[i], valid[i]), inp.last_scale)
                   for i in range(len(t))]
            p = np.stack([g[0] for g in got]).astype(np.float64)
            scales = None if got[0][1] is None else np.stack([g[1] for g in got])
            t = np.zeros_like(t)
        else:
            p = inp.complete_t(t, mask, valid)
            scales = inp.last_scale
        if scales is None:
            raise SystemExit(f"{model}: the model predicts no scale (no scale head, one member)")
        s = np.asarray(scales, np.float64)
        for i in range(len(t)):
            h = mask[i] & valid[i]
            if not h.any():
                continue
            start = sum(len(c) for c in cols["b"])
            cols["b"].append(s[i][h])
            cols["err"].append(np.abs(p[i][h] - o[i][h]))
            cols["r"].append(p[i][h] - t[i][h])
            cols["d"].append(t[i][h] - o[i][h])
            images.append((start, start + int(h.sum())))
            n += 1
            if limit and n >= limit:
                break
        if limit and n >= limit:
            break
    return {k: np.concatenate(v) for k, v in cols.items()}, images


def _models(ds):
    """The model names of a pair-shard dataset's shards (one shard per model)."""
    from srcurvann.data import shard_model

    return [shard_model(ds.split, k) for k in ds.shards]


def reliability(b, err, q: int):
    """Rows of ``(mean b, mean err, n)`` over the ``q``-quantile bins of ``b``."""
    edges = np.quantile(b, np.linspace(0, 1, q + 1))
    idx = np.clip(np.searchsorted(edges, b, side="right") - 1, 0, q - 1)
    return [(float(b[idx == k].mean()), float(err[idx == k].mean()), int((idx == k).sum()))
            for k in range(q) if (idx == k).any()]


def auc(pos, neg):
    """P(a positive's score > a negative's), ties half."""
    if not len(pos) or not len(neg):
        return float("nan")
    u = stats.mannwhitneyu(pos, neg, alternative="two-sided").statistic
    return float(u / (len(pos) * len(neg)))


def summarize(cols, images, shrinks=(0.5, 1.0, 2.0)):
    b, err, r, d = cols["b"], cols["err"], cols["r"], cols["d"]
    e_id = np.abs(d)
    out = {"pixels": int(len(b)), "images": len(images),
           "nll": float(np.mean(err / b + np.log(2 * b))),
           "cover50": float(np.mean(err <= b * LN2)), "cover90": float(np.mean(err <= b * LN10)),
           "pixel_bins": reliability(b, err, 10)}
    rb = np.array([np.sqrt(np.mean(b[a:z] ** 2)) for a, z in images])
    re = np.array([np.sqrt(np.mean(err[a:z] ** 2)) for a, z in images])
    snr = np.array([np.sqrt(np.mean(r[a:z] ** 2)) / (np.sqrt(2) * rb_) for (a, z), rb_ in
                    zip(images, rb)])
    l1p = np.array([err[a:z].mean() for a, z in images])
    l1i = np.array([e_id[a:z].mean() for a, z in images])
    better = l1p < l1i
    out |= {"hole_spearman": float(stats.spearmanr(rb, re).statistic),
            "hole_bins": reliability(rb, re, 5),
            "pred_better_than_identity": int(better.sum()),
            "snr_auc": auc(snr[better], snr[~better]),
            "snr_quintiles": [(float(np.median(snr[(snr >= lo) & (snr <= hi)])),
                               float(better[(snr >= lo) & (snr <= hi)].mean()))
                              for lo, hi in zip(np.quantile(snr, [0, .2, .4, .6, .8]),
                                                np.quantile(snr, [.2, .4, .6, .8, 1]))]}
    l1 = {"prediction": float(err.mean()), "identity": float(e_id.mean())}
    for k in shrinks:
        w = r * r / np.maximum(r * r + k * 2 * b * b, 1e-12)
        l1[f"shrunk_k{k:g}"] = float(np.abs(d + w * r).mean())
    out["l1"] = l1
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shards", type=Path, required=True)
    ap.add_argument("--model", type=Path, required=True)
    ap.add_argument("--split", nargs="+", default=["val"])
    ap.add_argument("--folds", type=Path, default=None, help="the folds table (with --fold)")
    ap.add_argument("--fold", type=int, default=None)
    ap.add_argument("--limit", type=int, default=None, help="at most this many images")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    only = None
    if args.folds is not None:
        from srcurvann.data import fold_models

        only = fold_models(args.folds, args.fold)
    cols, images = collect(args.model, args.shards, args.split, only=only, limit=args.limit)
    s = summarize(cols, images)
    print(f"{args.model} on {args.shards} ({args.split}): {s['images']} holes, {s['pixels']} "
          f"hole pixels; NLL {s['nll']:.3f}; inside the 50 % interval {s['cover50']:.3f}, "
          f"the 90 % {s['cover90']:.3f}")
    print("\n| predicted b (decile mean) | actual mean abs error | ratio | pixels |\n|---|---|---|---|")
    for mb, me, n in s["pixel_bins"]:
        print(f"| {mb:.4f} | {me:.4f} | {me / mb:.2f} | {n} |")
    print(f"\nper hole: Spearman(RMS b, RMS error) {s['hole_spearman']:.3f}")
    print("\n| predicted RMS b (hole quintile) | actual RMS error | ratio / sqrt 2 | holes |\n"
          "|---|---|---|---|")
    for mb, me, n in s["hole_bins"]:           # a Laplace error of scale b has RMS sqrt(2) b
        print(f"| {mb:.4f} | {me:.4f} | {me / (np.sqrt(2) * mb):.2f} | {n} |")
    print(f"\nprediction nearer the truth than the identity on {s['pred_better_than_identity']} of "
          f"{s['images']} holes; snr AUC {s['snr_auc']:.3f}")
    print("| snr quintile median | share where the prediction beats the identity |\n|---|---|")
    for m, sh in s["snr_quintiles"]:
        print(f"| {m:.2f} | {sh:.2f} |")
    print("\nhole L1: " + ", ".join(f"{k} {v:.4f}" for k, v in s["l1"].items()))
    if args.json:
        args.json.write_text(json.dumps(s, indent=1))


if __name__ == "__main__":
    main()

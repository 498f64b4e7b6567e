"""Image-domain evaluation of inpainters on the test shards (paper, Table "inpainting").

Per method, over every test sample (composites, so known pixels are exact):

- ``l1_hole``: mean absolute error over the hole pixels and channels, colors in [0, 1];
- ``l1_image``: the same over every pixel inside the patch;
- ``psnr``: peak signal-to-noise ratio of the patch (inside pixels, peak 1), in dB, averaged over
  images;
- ``ssim``: structural similarity of the whole image (scikit-image, RGB, data range 1);
- ``curv_mae_hole``: mean absolute difference of the curvature decoded from the colors
  (:func:`colormap.color_to_curvature`, nearest point on the rainbow), over the hole, in inverse
  bounding-box diagonals; the quantity the repair stage consumes.

FID and LPIPS need pretrained backbones that cannot be downloaded here; they are reported as not
computed rather than estimated.
"""
from __future__ import annotations

import time

import numpy as np

from srcurvann.images.colormap import color_to_curvature

NOT_COMPUTED = "not computed (needs pretrained backbone weights)"


def image_metrics(pred, truth, hole, valid, *, transform: str, scale: float) -> dict:
    """Metrics of one (H,W,3) uint8 prediction against the truth (see module notes)."""
    from skimage.metrics import structural_similarity

    p, t = pred.astype(np.float64) / 255.0, truth.astype(np.float64) / 255.0
    d = np.abs(p - t)
    inside = valid.astype(bool)
    h = hole.astype(bool) & inside
    mse = float((d[inside] ** 2).mean()) if inside.any() else 0.0
    out = {
        "l1_hole": float(d[h].mean()) if h.any() else 0.0,
        "l1_image": float(d[inside].mean()) if inside.any() else 0.0,
        "psnr": float(10 * np.log10(1.0 / max(mse, 1e-10))),
        "ssim": float(structural_similarity(p, t, channel_axis=-1, data_range=1.0)),
    }
    if h.any():
        cp = color_to_curvature(pred[h], transform=transform, scale=scale)
        ct = color_to_curvature(truth[h], transform=transform, scale=scale)
        out["curv_mae_hole"] = float(np.abs(cp - ct).mean())
    else:
        out["curv_mae_hole"] = 0.0
    return out


def evaluate_methods(samples, inpainters: dict, *, batch: int = 32, keep: int = 0):
    """Evaluate each ``name -> Inpainter`` on ``samples`` (dicts with uint8 ``curv``, bool
    ``mask``, bool ``valid`` and ``meta``). Returns ``{name: {metric: mean, ..., n}}`` (seconds
    per image go to ``timings/evaluate_images.json``, out of the tracked metrics), and with
    ``keep > 0`` also ``{name: the first keep predictions}``."""
    from srcurvann.core.timings import write_timings

    speed = {}
    results, kept = {}, {}
    imgs = np.stack([s["curv"] for s in samples])
    masks = np.stack([s["mask"] for s in samples])
    valid = np.stack([s["valid"] for s in samples])
    for name, inp in inpainters.items():
        t0 = time.perf_counter()
        preds = np.concatenate([inp(imgs[i:i + batch], masks[i:i + batch], valid[i:i + batch])
                                for i in range(0, len(imgs), batch)])
        dt = time.perf_counter() - t0
        rows = [image_metrics(p, s["curv"], s["mask"], s["valid"], transform=s["meta"]["transform"],
                              scale=s["meta"]["curv_scale"]) for p, s in zip(preds, samples)]
        res = {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
        res |= {"n": len(rows), "fid": NOT_COMPUTED, "lpips": NOT_COMPUTED}
        speed[name] = {"seconds_per_image": dt / len(rows), "images": len(rows)}
        results[name] = res
        kept[name] = preds[:keep]
    write_timings("evaluate_images", speed)
    return (results, kept) if keep else results


def inpainting_grid(samples, preds: dict, path) -> None:
    """One row per sample: input with the hole in white, mask, each method's output, truth."""
    from srcurvann.images.render import save_image

    rows = []
    k = min(len(v) for v in preds.values()) if preds else 0
    for i in range(k):
        s = samples[i]
        hole = s["mask"][..., None]
        tiles = [np.where(hole, 255, s["curv"]), np.repeat(hole * 255, 3, axis=2).astype(np.uint8)]
        tiles += [preds[m][i] for m in preds] + [s["curv"]]
        pad = np.full((s["curv"].shape[0], 3, 3), 128, np.uint8)
        rows.append(np.concatenate([x for t in tiles for x in (t.astype(np.uint8), pad)], 1))
    if rows:
        save_image(path, np.concatenate(rows, 0))


def markdown_table(results: dict) -> str:
    """The paper's layout: one row per method."""
    lines = ["| Method | L1 hole | L1 image | PSNR (dB) | SSIM | curvature MAE (hole) |",
             "|---|---:|---:|---:|---:|---:|"]
    for name, r in results.items():
        lines.append(f"| {name} | {r['l1_hole']:.4f} | {r['l1_image']:.4f} | {r['psnr']:.2f} | "
                     f"{r['ssim']:.4f} | {r['curv_mae_hole']:.3f} |")
    lines.append("")
    lines.append(f"FID, LPIPS: {NOT_COMPUTED}.")
    return "\n".join(lines) + "\n"


def load_test_samples(shards, split: str = "test", limit: int | None = None):
    """Decoded samples of a shard split as numpy arrays (for the classical methods)."""
    from srcurvann.data import ShardDataset

    out = []
    for i, it in enumerate(ShardDataset(shards, split)):
        if limit is not None and i >= limit:
            break
        out.append({"curv": np.rint(it["image"].numpy().transpose(1, 2, 0) * 255).astype(np.uint8),
                    "mask": it["mask"][0].numpy() > 0.5, "valid": it["valid"][0].numpy() > 0.5,
                    "meta": it["meta"], "key": it["key"]})
    return out

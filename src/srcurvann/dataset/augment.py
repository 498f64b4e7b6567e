"""The ``augment`` stage: patch images -> WebDataset shards of (curvature, mask, validity) samples.

Augmentation (paper, "Curvature images for training"):

- **geometric variants**: the identity, rotations by 90, 180 and 270 degrees, and horizontal and
  vertical flips (``VARIANTS``), applied to the curvature image, the mask and the validity mask
  together;
- **moved masks**: ``mask_variants`` extra masks per variant, made by rigidly moving the white
  region: rotated by a uniform random angle about its centroid and translated so that the
  centroid lands on a uniformly drawn pixel inside the patch, nearest-neighbour resampled, then
  clipped to the patch's valid area. A draw covering less than ``min_coverage`` of the valid
  pixels is redrawn (up to ``max_tries``, then the variant's own mask is used and counted in
  ``stats.json``). Each draw has its own stream ``rng_for(seed, "augment", key, variant, j)``,
  so samples do not depend on the order or the machine that writes them.

Splits come from ``select``'s manifest (by model, so no model is in two splits). Splits listed in
``augment.augment_splits`` get the full ``6 x (1 + mask_variants)`` samples per patch; the others
(the test images, used only for evaluation) get the identity with the patch's own mask.

Shards: ``SPLIT-000000.tar``, ... of ``shard_size`` samples, in a fixed pseudo-random order per
split (``rng_for(seed, "augment-order", split)``) so that a streaming shuffle buffer sees many
models at once. Every member has mtime 0, uid/gid 0 and mode 0644, so equal inputs give equal
bytes. Sample ``KEY`` has ``KEY.curv.png`` (RGB), ``KEY.mask.png`` (255 = hole),
``KEY.valid.png`` (255 = inside) and ``KEY.json`` (``model``, ``split``, ``patch``, ``variant``,
``mask``, ``mask_fraction``, ``transform``, ``curv_scale``). ``stats.json`` lists per split the
models, patches, samples and shards with their sample counts (the paper's data-set table).
"""
from __future__ import annotations

import io
import json
import sys
import tarfile
from functools import lru_cache
from pathlib import Path

import numpy as np

from srcurvann.core.atomic import staged_dir, write_bytes, write_json
from srcurvann.core.executor import map_items
from srcurvann.core.seeding import rng_for
from srcurvann.images.render import load_image, png_bytes

VARIANTS = ("id", "r90", "r180", "r270", "fliph", "flipv")


def apply_variant(img, variant: str):
    """One of ``VARIANTS`` on an ``(h,w)`` or ``(h,w,c)`` array (rotations counterclockwise)."""
    if variant == "id":
        return img
    if variant in ("r90", "r180", "r270"):
        return np.rot90(img, k={"r90": 1, "r180": 2, "r270": 3}[variant], axes=(0, 1))
    if variant == "fliph":
        return img[:, ::-1]
    if variant == "flipv":
        return img[::-1]
    raise ValueError(f"unknown augmentation variant '{variant}' (expected one of {VARIANTS})")


def move_mask(mask, valid, rng, *, min_coverage: float, max_tries: int):
    """Rigidly move the white region of ``mask`` inside ``valid`` (see module notes).

    Returns
    -------
    moved : (h,w) uint8 array, 255 = hole, or ``None`` when no draw reached ``min_coverage``.
    """
    from scipy.ndimage import affine_transform

    hole = mask > 0
    inside = valid > 0
    n_in = int(inside.sum())
    if not hole.any() or n_in == 0:
        return None
    rr, cc = np.nonzero(hole)
    centroid = np.array([rr.mean(), cc.mean()])
    vr, vc = np.nonzero(inside)
    for _ in range(max_tries):
        theta = rng.uniform(0.0, 2.0 * np.pi)
        j = int(rng.integers(len(vr)))
        target = np.array([vr[j], vc[j]], dtype=np.float64)
        R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
        # output pixel p reads input R^T (p - target) + centroid
        out = affine_transform(hole.astype(np.uint8), R.T, offset=centroid - R.T @ target, order=0,
                               mode="constant", cval=0) > 0
        out &= inside
        if out.sum() >= min_coverage * n_in:
            return np.where(out, 255, 0).astype(np.uint8)
    return None


@lru_cache(maxsize=1024)
def _patch(root: str, key: str):
    r = Path(root)
    return (load_image(r / "curv" / f"{key}.png"), load_image(r / "mask" / f"{key}.png"),
            load_image(r / "valid" / f"{key}.png"))


def make_sample(root, row: dict, variant: str, j: int, *, seed: int, min_coverage: float,
                max_tries: int):
    """One sample: ``(key, curv, mask, valid, meta)``; ``j = 0`` is the variant's own mask."""
    curv, mask, valid = (apply_variant(a, variant) for a in _patch(str(root), row["key"]))
    fell_back = False
    if j > 0:
        moved = move_mask(mask, valid, rng_for(seed, "augment", row["key"], variant, j),
                          min_coverage=min_coverage, max_tries=max_tries)
        fell_back = moved is None
        mask = mask if moved is None else moved
    n_in = max(int((valid > 0).sum()), 1)
    meta = {"model": row["model"], "split": row["split"], "patch": row["key"], "method": row["method"],
            "k": int(row["k"]), "variant": variant, "mask": j,
            "mask_fraction": round(float((mask > 0).sum()) / n_in, 6),
            "transform": row["transform"], "curv_scale": float(row["curv_scale"]),
            "moved_fallback": fell_back}
    return f"{row['key']}_{variant}_m{j}", curv, mask, valid, meta


def tar_member(tar, name: str, data: bytes):
    """Add ``data`` as member ``name`` with fixed metadata (mtime 0, root, 0644): equal bytes in,
    equal tar out."""
    info = tarfile.TarInfo(name)
    info.size = len(data)
    info.mtime = 0
    info.mode = 0o644
    info.uid = info.gid = 0
    info.uname = info.gname = ""
    tar.addfile(info, io.BytesIO(data))


def shard_bytes(samples) -> bytes:
    """A WebDataset tar of ``(key, curv, mask, valid, meta)`` samples, byte-reproducible."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w", format=tarfile.USTAR_FORMAT) as tar:
        for key, curv, mask, valid, meta in samples:
            tar_member(tar, f"{key}.curv.png", png_bytes(curv))
            tar_member(tar, f"{key}.mask.png", png_bytes(mask))
            tar_member(tar, f"{key}.valid.png", png_bytes(valid))
            tar_member(tar, f"{key}.json", json.dumps(meta, sort_keys=True).encode())
    return buf.getvalue()


def write_shard(item, *, root, out_dir, seed, min_coverage, max_tries):
    """Build and write one shard; returns ``(name, samples, fallbacks)``."""
    name, specs = item
    samples = [make_sample(root, row, v, j, seed=seed, min_coverage=min_coverage,
                           max_tries=max_tries) for row, v, j in specs]
    write_bytes(Path(out_dir) / name, shard_bytes(samples))
    return name, len(samples), sum(s[4]["moved_fallback"] for s in samples)


def plan(rows, *, split: str, seed: int, augmented: bool, mask_variants: int, variants):
    """The split's samples ``(row, variant, j)`` in their fixed shuffled order."""
    specs = [(r, v, j) for r in rows
             for v in (variants if augmented else ("id",))
             for j in range(1 + (mask_variants if augmented else 0))]
    order = rng_for(seed, "augment-order", split).permutation(len(specs))
    return [specs[i] for i in order]


def augment_dataset(src, out, *, seed: int, augment: dict, workers: int = 1, scheduler=None) -> dict:
    """Write the shard set of ``src`` (the patches output) into ``out``; returns ``stats``."""
    from srcurvann.dataset.patches import read_index

    src = Path(src)
    a = dict(augment)
    index = read_index(src / "index.parquet").to_dict("records")
    variants = tuple(a["variants"])
    for v in variants:
        apply_variant(np.zeros((1, 1)), v)                 # reject unknown names early
    splits = sorted({r["split"] for r in index}, key=["train", "val", "test"].index)
    items, stats = [], {"seed": seed, "shard_size": a["shard_size"], "variants": list(variants),
                        "mask_variants": a["mask_variants"], "splits": {}}
    for split in splits:
        rows = [r for r in index if r["split"] == split]
        specs = plan(rows, split=split, seed=seed, augmented=split in a["augment_splits"],
                     mask_variants=a["mask_variants"], variants=variants)
        size = a["shard_size"]
        shards = [(f"{split}-{i // size:06d}.tar", specs[i:i + size]) for i in range(0, len(specs), size)]
        items += shards
        stats["splits"][split] = {"models": len({r["model"] for r in rows}),
                                  "model_names": sorted({r["model"] for r in rows}),
                                  "patches": len(rows), "samples": len(specs),
                                  "masks": len(specs), "shards": {}}
    with staged_dir(out) as stage:
        res = map_items(write_shard, items, names=[n for n, _ in items], workers=workers,
                        scheduler=scheduler, desc="augment", root=str(src), out_dir=stage, seed=seed,
                        min_coverage=a["min_coverage"], max_tries=a["max_tries"])
        bad = [r for r in res if not r.ok]
        if bad:
            raise RuntimeError("augment: shards failed: " + "; ".join(f"{r.name}: {r.error}" for r in bad))
        fallbacks = 0
        for r in res:
            name, n, fb = r.value
            stats["splits"][name.split("-")[0]]["shards"][name] = n
            fallbacks += fb
        stats["moved_mask_fallbacks"] = fallbacks
        write_json(stage / "stats.json", stats)
    for split, s in stats["splits"].items():
        print(f"augment: {split}: {s['models']} models, {s['patches']} patches -> {s['samples']} "
              f"samples in {len(s['shards'])} shards", file=sys.stderr)
    return stats

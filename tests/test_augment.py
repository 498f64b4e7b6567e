"""Augmentation, the shard set and the streaming loader."""
import warnings

import numpy as np
import pytest
import torch

from srcurvann.data import CorruptShardError, ShardDataset, collate, read_stats
from srcurvann.dataset.augment import VARIANTS, apply_variant, augment_dataset, move_mask
from conftest import AUG, tree_digest


def test_four_rotations_are_the_identity_and_flips_are_involutions():
    img = np.random.default_rng(0).integers(0, 255, (7, 7, 3)).astype(np.uint8)
    x = img
    for _ in range(4):
        x = apply_variant(x, "r90")
    assert (x == img).all()
    assert (apply_variant(apply_variant(img, "r90"), "r90") == apply_variant(img, "r180")).all()
    assert (apply_variant(apply_variant(img, "r180"), "r90") == apply_variant(img, "r270")).all()
    for f in ("fliph", "flipv"):
        assert (apply_variant(apply_variant(img, f), f) == img).all()
        assert not (apply_variant(img, f) == img).all()
    with pytest.raises(ValueError, match="unknown augmentation variant"):
        apply_variant(img, "shear")


def test_variants_keep_mask_coverage_and_moved_masks_stay_inside(patch_dir):
    from srcurvann.images.render import load_image

    key = sorted((patch_dir / "mask").glob("*.png"))[0].stem
    mask = load_image(patch_dir / "mask" / f"{key}.png")
    valid = load_image(patch_dir / "valid" / f"{key}.png")
    for v in VARIANTS:
        assert (apply_variant(mask, v) > 0).sum() == (mask > 0).sum()
        assert ((apply_variant(mask, v) > 0) <= (apply_variant(valid, v) > 0)).all()
    rng = np.random.default_rng(1)
    for _ in range(10):
        moved = move_mask(mask, valid, rng, min_coverage=0.05, max_tries=20)
        assert moved is not None
        assert ((moved > 0) <= (valid > 0)).all()
        assert (moved > 0).sum() >= 0.05 * (valid > 0).sum()
        # a rigid motion never grows the hole (nearest-neighbour resampling: within rounding)
        assert (moved > 0).sum() <= 1.15 * (mask > 0).sum() + 4


def test_stats_match_the_loader_and_no_model_is_in_two_splits(shard_dir):
    stats = read_stats(shard_dir)
    seen = {}
    for split, s in stats["splits"].items():
        ds = ShardDataset(shard_dir, split)
        items = list(ds)
        assert len(items) == s["samples"] == len(ds) == sum(s["shards"].values())
        assert len({it["key"] for it in items}) == len(items)
        seen[split] = {it["meta"]["model"] for it in items}
        assert seen[split] == set(s["model_names"])
        for it in items[:5]:
            assert it["image"].shape == (3, 32, 32) and it["mask"].shape == (1, 32, 32)
            assert float(it["mask"].sum()) > 0
            assert bool(((it["mask"] > 0) <= (it["valid"] > 0)).all())
    names = list(seen)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            assert not seen[a] & seen[b], (a, b)
    s = stats["splits"]
    assert s["train"]["samples"] == s["train"]["patches"] * 6 * 3       # 6 variants x (1 + 2)
    assert s["test"]["samples"] == s["test"]["patches"]                  # identity, own mask


def test_augment_is_byte_identical(patch_dir, shard_dir, tmp_path):
    augment_dataset(patch_dir, tmp_path / "again", seed=0, augment=AUG, workers=2)
    assert tree_digest(tmp_path / "again") == tree_digest(shard_dir)


def test_loader_is_deterministic_per_seed_and_workers_read_each_sample_once(shard_dir):
    def keys(seed, workers):
        ds = ShardDataset(shard_dir, "train", shuffle_buffer=40, seed=seed)
        dl = torch.utils.data.DataLoader(ds, batch_size=8, num_workers=workers, collate_fn=collate)
        return [k for b in dl for k in b["key"]]

    a, b = keys(0, 2), keys(0, 2)
    assert a == b
    assert keys(1, 2) != a
    assert sorted(a) == sorted(keys(0, 0)) and len(set(a)) == len(a)


def test_truncated_shard_raises_a_named_error_or_is_skipped(shard_dir, tmp_path):
    import shutil

    bad = tmp_path / "bad"
    shutil.copytree(shard_dir, bad)
    name = sorted(bad.glob("train-*.tar"))[0]
    data = name.read_bytes()
    name.write_bytes(data[: len(data) // 2])
    with pytest.raises(CorruptShardError, match=name.name):
        list(ShardDataset(bad, "train"))
    stats = read_stats(bad)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        items = list(ShardDataset(bad, "train", skip_corrupt=True))
    assert any(name.name in str(x.message) for x in w)
    assert len(items) < stats["splits"]["train"]["samples"]
    name.write_bytes(b"not a tar at all" * 10)
    with pytest.raises(CorruptShardError, match=name.name):
        list(ShardDataset(bad, "train"))

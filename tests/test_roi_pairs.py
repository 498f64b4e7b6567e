"""The roi_pairs stage: repair-time pairs are what the repair renders, the oracle's answer differs
only in the hole, shards are split by model, byte-reproducible, and read by the loader."""
import numpy as np
import pytest

from srcurvann.core.config import load_params
from srcurvann.data import ShardDataset, fold_models, read_stats
from srcurvann.dataset.roi_pairs import mesh_pairs, roi_pairs_dataset
from srcurvann.dataset.select import manifest_text
from srcurvann.mesh.io import save_ply
from srcurvann.repair.settings import RepairSettings
from srcurvann.roi.context import RoiSettings
from srcurvann.roi.image import RenderSettings
from conftest import REPO, FnSource, tree_digest
from test_repair import bumpy_sphere

PERF = dict(n_holes=3, min_fraction=0.03, max_fraction=0.06, max_retries=10)


def _cfg(image_size=48, perforations=2):
    return load_params(REPO / "params.yaml", [f"patches.image_size={image_size}",
                                              f"roi_pairs.perforations={perforations}",
                                              "perforate.n_holes=3", "perforate.min_fraction=0.03",
                                              "perforate.max_fraction=0.06"])


def test_pairs_are_what_the_repair_renders_and_the_target_differs_only_in_the_hole():
    import dataclasses

    from srcurvann.repair.core import repair_mesh
    from srcurvann.dataset.perforate import perforate
    from srcurvann.core.seeding import rng_for

    V, F = bumpy_sphere(subdiv=4, seed=5)
    cfg = _cfg()
    rkw = dict(render=RenderSettings.from_config(cfg), rois=RoiSettings.from_config(cfg))
    pairs, failed = mesh_pairs(V, F, rng=(0, "roi_pairs", "m"), perforations=1,
                               densities=[0.8, None], perforate=PERF, **rkw)
    assert failed == 0 and pairs
    assert {d for _, d, *_ in pairs} == {0.8, None}
    for k, density, hole, t_in, t_out, mask, valid, info in pairs:
        assert info["resolution"] == 1.0 and info["hole_set"] == 0 and info["edges"] >= 3
        assert t_in.shape == t_out.shape == mask.shape == valid.shape == (48, 48)
        assert np.array_equal(t_in[~mask], t_out[~mask])           # known surface untouched
        assert np.abs(t_in - t_out)[mask & valid].max() > 1e-3      # the truth is not the fill
        assert (mask <= valid).all()
    # the fine-pass inputs are exactly the images a fine-only repair shows its source
    seen = []

    def record(img):
        seen.append(img.t.copy())
        return img.t

    p = perforate(V, F, rng=rng_for(0, "roi_pairs", "m", 0), **PERF)
    s = RepairSettings.from_config(cfg)
    s = dataclasses.replace(s, coarse_density=None, target="residual", probe=0)
    repair_mesh(p.V, p.F, FnSource(record), s)        # (probes would show it their own holes)
    fine = [t_in for _, d, _, t_in, *_ in pairs if d is None]
    assert len(fine) == len(seen)
    for a, b in zip(fine, seen):
        assert np.array_equal(a, b)


@pytest.fixture(scope="module")
def selected_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("selected")
    (root / "meshes").mkdir()
    rows = []
    for i, split in enumerate(["train", "train", "val", "test"]):
        V, F = bumpy_sphere(subdiv=3, seed=10 + i)
        V = V / np.ptp(V, 0).max()
        save_ply(root / "meshes" / f"b{i}.ply", V, F)
        rows.append({"name": f"b{i}", "source": f"b{i}.ply", "V": len(V), "F": len(F), "genus": 0,
                     "scale": 1.0, "center_x": 0, "center_y": 0, "center_z": 0, "accepted": True,
                     "split": split, "reason": "", "notes": ""})
    (root / "manifest.csv").write_text(manifest_text(rows))
    return root


def test_stage_splits_by_model_is_reproducible_and_feeds_the_loader(selected_dir, tmp_path):
    cfg = _cfg(image_size=32, perforations=1)
    stats = roi_pairs_dataset(selected_dir, tmp_path / "a", seed=0, cfg=cfg, workers=1)
    assert stats["format"] == "pairs" and set(stats["splits"]) == {"train", "val"}   # no test
    names = {s: set(v["model_names"]) for s, v in stats["splits"].items()}
    assert names["train"] == {"b0", "b1"} and names["val"] == {"b2"}
    roi_pairs_dataset(selected_dir, tmp_path / "b", seed=0, cfg=cfg, workers=2)
    assert tree_digest(tmp_path / "a") == tree_digest(tmp_path / "b")
    assert read_stats(tmp_path / "a") == stats
    for split in ("train", "val"):
        for enc, ch in (("scalar", 1), ("rainbow", 3)):
            items = list(ShardDataset(tmp_path / "a", split, encoding=enc))
            assert len(items) == stats["splits"][split]["samples"]
            assert {it["meta"]["model"] for it in items} == names[split]
            for it in items:
                assert it["image"].shape == it["input"].shape == (ch, 32, 32)
                keep = (it["mask"] == 0).expand_as(it["image"])
                assert np.array_equal(it["image"][keep].numpy(), it["input"][keep].numpy())
    # a cross-validation fold's models are never read, in either split
    folds = tmp_path / "folds.csv"
    folds.write_text("name,group,fold,split\nb0,b,0,train\nb1,b,1,train\nb2,b,1,val\n")
    assert fold_models(folds, 1) == {"b1", "b2"}
    with pytest.raises(ValueError, match="no model in fold 2"):
        fold_models(folds, 2)
    kept = list(ShardDataset(tmp_path / "a", "train", exclude=fold_models(folds, 0)))
    assert {it["meta"]["model"] for it in kept} == {"b1"} and 0 < len(kept) < stats["splits"]["train"]["samples"]
    assert len(ShardDataset(tmp_path / "a", "val", exclude={"b2"})) == 0
    # the training stream flips the pairs (dihedral draws) but keeps input and target aligned
    items = list(ShardDataset(tmp_path / "a", "train", shuffle_buffer=4, seed=1, encoding="scalar"))
    assert len(items) == stats["splits"]["train"]["samples"]
    for it in items:
        keep = it["mask"] == 0
        assert np.array_equal(it["image"][keep].numpy(), it["input"][keep].numpy())


def test_pairs_cycle_resolutions_and_hole_sets():
    V, F = bumpy_sphere(subdiv=4, seed=2)
    cfg = _cfg(image_size=32)
    kw = dict(render=RenderSettings.from_config(cfg), rois=RoiSettings.from_config(cfg))
    sets = [{}, {"n_holes": 12, "min_fraction": 0.01, "max_fraction": 0.03}]
    pairs, failed = mesh_pairs(V, F, rng=(0, "roi_pairs", "v"), perforations=4, densities=[None],
                               perforate=PERF, hole_sets=sets, resolutions=[1.0, 0.5], **kw)
    assert failed == 0
    seen = {(k, info["resolution"], info["hole_set"]) for k, *_, info in pairs}
    assert {(0, 1.0, 0), (1, 1.0, 1), (2, 0.5, 0), (3, 0.5, 1)} <= seen
    edges = {s: [info["edges"] for *_, info in pairs if info["hole_set"] == s] for s in (0, 1)}
    assert len(edges[1]) > 2 * len(edges[0]) and np.median(edges[1]) < np.median(edges[0])


def test_resampling_keeps_a_closed_manifold_surface():
    from srcurvann.mesh import topology as topo
    from srcurvann.mesh.resample import ResampleError, resample

    V, F = bumpy_sphere(subdiv=4)
    for ratio, lo, hi in ((0.5, 0.45, 0.55), (0.25, 0.2, 0.3), (4, 4, 4)):
        V2, F2 = resample(V, F, ratio)
        rep = topo.topology_report(F2, len(V2))
        assert rep.closed_manifold and rep.components == 1 and rep.genus == 0
        assert lo <= len(F2) / len(F) <= hi and topo.signed_volume(V2, F2) > 0
    with pytest.raises(ResampleError, match="powers of 4"):
        resample(V, F, 2)
    with pytest.raises(ResampleError, match="more than"):
        resample(V, F, 4, max_faces=len(F))


def small_pairs(selected_dir, out, *overrides):
    """Pairs of two small perforations per model (3 holes each), with ``overrides``."""
    cfg = load_params(REPO / "params.yaml", [
        "patches.image_size=32", "roi_pairs.perforations=2", "perforate.n_holes=3",
        "perforate.min_fraction=0.03", "perforate.max_fraction=0.06", *overrides])
    roi_pairs_dataset(selected_dir, out, seed=0, cfg=cfg, workers=1)


def test_hole_set_weights_rebalance_the_training_stream(selected_dir, tmp_path):
    small_pairs(selected_dir, tmp_path / "p",
                "roi_pairs.hole_sets=[{}, {n_holes: 12, min_fraction: 0.01, max_fraction: 0.03}]")

    def sets(w, epoch=0):
        ds = ShardDataset(tmp_path / "p", "train", seed=3, encoding="scalar", hole_set_weights=w)
        ds.set_epoch(epoch)
        return [it["meta"]["hole_set"] for it in ds]

    full = sets(None)
    assert full.count(1) > 0 and full.count(0) > 0
    assert sets([1.0, 0.0]) == [0] * full.count(0)            # weight 0: none of them
    half = sets([1.0, 0.5])
    assert half.count(0) == full.count(0) and 0 < half.count(1) < full.count(1)
    assert half == sets([1.0, 0.5]) and half != sets([1.0, 0.5], epoch=1) or len(half) < 4
    with pytest.raises(ValueError, match="hole_set_weights"):
        ShardDataset(tmp_path / "p", "train", hole_set_weights=[0.0, 0.0])


def test_resolution_weights_keep_only_the_chosen_variants(selected_dir, tmp_path):
    small_pairs(selected_dir, tmp_path / "p", "roi_pairs.resolutions=[1.0, 0.5]")

    def res(rw, hw=None):
        ds = ShardDataset(tmp_path / "p", "train", seed=3, encoding="scalar",
                          resolution_weights=rw, hole_set_weights=hw)
        return [it["meta"]["resolution"] for it in ds]

    full = res(None)
    assert full.count(1.0) > 0 and full.count(0.5) > 0
    assert res([[1.0, 1.0], [0.5, 0.0]]) == [1.0] * full.count(1.0)
    assert res([[0.5, 2.0]]) == full                           # unlisted ratios weigh as much
    assert res([[1.0, 1.0], [0.5, 0.0]], hw=[0.0, 1.0]) == []  # the two weights multiply
    with pytest.raises(ValueError, match="resolution_weights"):
        ShardDataset(tmp_path / "p", "train", resolution_weights=[[1.0, 0.0]])

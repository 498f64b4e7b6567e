"""The offset target: the truth's offset along the fill's normals as a second thing to learn.
Its pairs are scale-free and put the truth where it is, the loader reads them, an offset network
starts as the identity, and the repair moves only new vertices by what it predicts."""
import numpy as np
import pytest
import torch
import trimesh

from conftest import REPO, settings, tree_digest
from srcurvann.core.config import load_params
from srcurvann.core.seeding import rng_for
from srcurvann.data import ShardDataset, read_stats
from srcurvann.dataset.perforate import perforate
from srcurvann.dataset.roi_pairs import mesh_pairs, roi_pairs_dataset
from srcurvann.images.curvature import mean_curvature, vertex_normals
from srcurvann.inpaint.nets import build
from srcurvann.roi.context import RoiSettings, hole_rois
from srcurvann.roi.fill import liepa_fill
from srcurvann.roi.image import (RenderSettings, roi_image, roi_radius, sample_field,
                                 scale_free_t)
from srcurvann.roi.source import LearnedOffset, OffsetOracle
from test_repair import bumpy_sphere
from test_roi_pairs import selected_dir  # noqa: F401  (the fixture: 4 bumpy spheres, 3 splits)

PERF = dict(n_holes=3, min_fraction=0.03, max_fraction=0.06, max_retries=10)
SMALL = {"ch": 4, "max_ch": 8, "levels": 2}


def _cfg(image_size=48):
    return load_params(REPO / "params.yaml", [f"patches.image_size={image_size}",
                                              "roi_pairs.perforations=1", "roi_pairs.target=offset",
                                              "perforate.n_holes=3", "perforate.min_fraction=0.03",
                                              "perforate.max_fraction=0.06"])


def _rois(V, F, cfg):
    p = perforate(V, F, rng=rng_for(0, "offset"), **PERF)
    fill = liepa_fill(p.V, p.F)
    out = [roi for _, roi in hole_rois(fill, fill.V, len(p.V), RoiSettings.from_config(cfg))
           if roi is not None]
    return p, fill, out


def _one_image():
    """The first ROI image of a perforated, filled bumpy sphere, with its render settings."""
    render = RenderSettings.from_config(_cfg(64))
    V, F = bumpy_sphere(subdiv=4, seed=3)
    p, fill, rois = _rois(V, F, _cfg(64))
    return roi_image(rois[0], fill.V, render, H=mean_curvature(fill.V, fill.F)), render, p


def test_the_network_input_and_the_offset_over_the_radius_do_not_change_with_scale():
    cfg = _cfg()
    render = RenderSettings.from_config(cfg)
    V, F = bumpy_sphere(subdiv=4, seed=3)
    seen = []
    for k in (1.0, 3.0):
        p, fill, rois = _rois(V * k, F, cfg)
        H = mean_curvature(fill.V, fill.F)
        oracle = OffsetOracle(V * k, F, p.kept, p.removed_faces, render)
        row = []
        truth = trimesh.Trimesh(V * k, F, process=False)
        for roi in rois:
            img = roi_image(roi, fill.V, render, H=H)
            R = roi_radius(roi)
            o = oracle(img)
            row.append((img.t, R, scale_free_t(img.t, R, render), o / R, img.mask))
            # the offset decoded at a new vertex moves it onto the truth along its normal
            P = roi.V[roi.free]
            Q = P + sample_field(o, img.uv[roi.free])[:, None] * vertex_normals(roi.V, roi.F)[roi.free]
            before = np.abs(trimesh.proximity.signed_distance(truth, P))
            after = np.abs(trimesh.proximity.signed_distance(truth, Q))
            assert np.median(after) < 0.2 * np.median(before)
        seen.append(row)
    assert len(seen[0]) == len(seen[1]) >= 2
    for (t1, R1, x1, o1, m1), (t3, R3, x3, o3, m3) in zip(*seen):
        assert R3 == pytest.approx(3 * R1, rel=1e-9)
        assert np.abs(t1 - t3)[m1].max() > 1e-3                  # the rendering is not scale-free
        # the network's input is, but for the rendering's interpolation in t between vertices
        assert np.abs(x1 - x3).max() < 5e-3
        assert np.abs(o1 - o3).max() < 1e-6 * max(1.0, np.abs(o1).max())
        assert np.abs(o1)[m1].max() > 1e-3                        # and there is something to learn


def test_offset_pairs_are_the_curvature_pairs_holes_read_scale_free():
    """The same perforations, fills and holes as the curvature pairs: the same masks, the input
    the curvature input made scale-free, nothing outside the hole."""
    cfg = _cfg()
    render = RenderSettings.from_config(cfg)
    V, F = bumpy_sphere(subdiv=4, seed=5)
    kw = dict(rng=(0, "roi_pairs", "m"), perforations=1, densities=[0.8, None], perforate=PERF,
              render=render, rois=RoiSettings.from_config(cfg))
    curv, _ = mesh_pairs(V, F, **kw)
    off, failed = mesh_pairs(V, F, **kw, target="offset")
    assert failed == 0 and len(off) == len(curv) >= 4
    for a, b in zip(curv, off):
        assert a[:3] == b[:3] and np.array_equal(a[5], b[5]) and np.array_equal(a[6], b[6])
        R = b[7]["radius"]
        assert R > 0 and np.abs(b[3] - scale_free_t(a[3], R, render)).max() < 1e-6
        o, mask, valid = b[4], b[5], b[6]
        assert o.dtype == np.float32 and np.all(o[~mask] == 0)
        assert np.abs(o[mask & valid]).max() > 1e-3
    with pytest.raises(ValueError, match="unknown target"):
        mesh_pairs(V, F, **kw, target="normals")


def test_the_stage_writes_offset_shards_the_loader_reads_byte_reproducibly(selected_dir, tmp_path):
    cfg = _cfg()
    a, b = tmp_path / "a", tmp_path / "b"
    roi_pairs_dataset(selected_dir, a, seed=0, cfg=cfg)
    roi_pairs_dataset(selected_dir, b, seed=0, cfg=cfg)
    assert tree_digest(a) == tree_digest(b)
    stats = read_stats(a)
    assert stats["format"] == "offsets" and stats["splits"]["train"]["samples"] > 0
    items = list(ShardDataset(a, "train", encoding="scalar"))
    assert len(items) == stats["splits"]["train"]["samples"]
    for it in items:
        img, mask = it["image"].numpy(), it["mask"].numpy() > 0
        assert img.shape == it["input"].shape == (1, 48, 48) and img.dtype == np.float32
        assert np.all(img[~mask] == 0) and np.abs(img[mask]).max() > 0
        assert it["meta"]["target"] == "offset" and it["meta"]["radius"] > 0
    with pytest.raises(ValueError, match="scalar networks only"):
        ShardDataset(a, "train", encoding="rainbow")


def test_an_untrained_offset_network_predicts_no_offset_and_its_output_is_unbounded():
    torch.manual_seed(0)
    G, _, _, gkw = build("curvunet", SMALL | {"output": "offset"})
    assert gkw["output"] == "offset"
    x = torch.rand(2, 3, 20, 28)
    assert torch.equal(G(x), torch.zeros(2, 1, 20, 28))
    torch.nn.init.constant_(G.head.bias, -2.5)
    assert torch.allclose(G(x), torch.full((2, 1, 20, 28), -2.5))    # no t + r, no clamp
    with pytest.raises(ValueError, match="unknown output"):
        build("curvunet", SMALL | {"output": "normal"})


class _Const:
    """An offset network that predicts ``c`` (in ROI radii) everywhere."""
    name, field, render, source_file, scalar = "const", "offset", None, None, True

    def __init__(self, c):
        self.c, self.inputs = c, []

    def complete_field(self, x, hole, valid):
        self.inputs.append(x)
        return np.full(x.shape, self.c)


def test_a_learned_offset_moves_the_new_vertices_by_its_prediction_times_the_radius():
    from srcurvann.mesh import topology as topo
    from srcurvann.repair.core import repair_mesh

    img, render, p = _one_image()
    net = _Const(0.05)
    src = LearnedOffset(net, render)
    assert src.field == "offset" and not src.probe_ok
    out = src(img)
    R = roi_radius(img.roi)
    hole = img.mask & img.valid
    assert np.allclose(out[hole], 0.05 * R) and np.all(out[~hole] == 0)
    assert np.array_equal(net.inputs[-1], scale_free_t(img.t, R, render))
    with pytest.raises(ValueError, match="not offsets"):
        LearnedOffset(type("C", (), {"name": "c", "field": "curvature"})(), render)
    # through the repair: the original vertices stay, the fill moves outward, the mesh is closed
    s = settings(image_size=64, margin=3, band_smooth_iters=0, coarse_density=None, probe=0)
    base = repair_mesh(p.V, p.F, None, s)
    r = repair_mesh(p.V, p.F, LearnedOffset(_Const(0.05), render), s)
    assert np.array_equal(r.V[: len(p.V)], p.V) and np.array_equal(r.F, base.F)
    moved = np.linalg.norm(r.V, axis=1)[len(p.V):] - np.linalg.norm(base.V, axis=1)[len(p.V):]
    assert np.median(moved) > 0                                      # outward, on a sphere
    rep = topo.topology_report(r.F, len(r.V))
    assert rep.boundary_edges == 0 and rep.nonmanifold_edges == 0


def test_an_offset_source_takes_one_fine_pass_whatever_coarse_density_says():
    from srcurvann.repair.core import repair_mesh

    _, render, p = _one_image()
    fine = settings(image_size=64, margin=3, band_smooth_iters=0, coarse_density=None, probe=0)
    c2f = settings(image_size=64, margin=3, band_smooth_iters=0, coarse_density=0.8, probe=0)
    one, two = _Const(0.05), _Const(0.05)
    a = repair_mesh(p.V, p.F, LearnedOffset(one, render), fine)
    b = repair_mesh(p.V, p.F, LearnedOffset(two, render), c2f)
    holes = sum(r["deformed"] for r in b.holes)
    assert holes and len(one.inputs) == len(two.inputs) == holes    # one image per hole
    assert np.array_equal(a.F, b.F) and np.array_equal(a.V, b.V)
    assert not any("coarse" in r for r in b.holes)                  # no coarse pass ran


def test_an_offset_model_file_becomes_an_offset_source_and_no_ensemble_member(tmp_path):
    from srcurvann.inpaint.ensemble import Ensemble
    from srcurvann.inpaint.factory import load_model
    from srcurvann.repair.run import make_source

    G, _, _, gkw = build("curvunet", SMALL | {"output": "offset"})
    path = tmp_path / "offset.pt"
    torch.save({"arch": "curvunet", "generator": gkw, "state_dict": G.state_dict()}, path)
    render = RenderSettings.from_config(_cfg())
    src = make_source("curvunet", render, checkpoint=path)
    assert isinstance(src, LearnedOffset) and src.source_file == str(path)
    with pytest.raises(ValueError, match="must predict curvature"):
        Ensemble([load_model(path)])


def test_a_gain_scales_an_offset_and_gain_zero_moves_nothing():
    from srcurvann.roi.source import Scaled

    img, render, _ = _one_image()
    src = LearnedOffset(_Const(0.05), render)
    full = src(img)
    half = Scaled(src, 0.5)
    assert half.field == "offset" and np.allclose(half(img), 0.5 * full)
    zero = Scaled(LearnedOffset(net := _Const(0.05), render), 0.0)
    assert np.all(zero(img) == 0) and not net.inputs                  # never called


class _Unsure(_Const):
    """An offset network sure of itself on the left half of the image, unsure on the right."""

    def complete_field(self, x, hole, valid):
        out = super().complete_field(x, hole, valid)
        b = np.full(x.shape, 1e-4)
        b[:, x.shape[1] // 2:] = 10.0
        self.last_scale = b
        return out


def test_the_confidence_shrinks_an_offset_toward_zero_where_the_network_is_unsure():
    from srcurvann.roi.source import Confident

    img, render, _ = _one_image()
    src = LearnedOffset(_Unsure(0.05), render)
    full = src(img)
    assert src.scale is not None and np.allclose(src.scale[:, :2], 1e-4 * roi_radius(img.roi))
    out = Confident(src, 1.0)(img)
    hole = img.mask & img.valid
    left, right = hole.copy(), hole.copy()
    left[:, 32:], right[:, :32] = False, False
    assert np.allclose(out[left], full[left], rtol=1e-3)              # sure: kept
    assert np.abs(out[right]).max() < 1e-3 * np.abs(full[right]).max()   # unsure: back to 0
    assert np.all(out[~hole] == 0)
    plain = LearnedOffset(_Const(0.05), render)                       # no head: unchanged
    assert np.array_equal(Confident(plain, 1.0)(img), full) and plain.scale is None


def test_views_average_an_offset_network_over_the_disk_s_rotations_and_mirrors(tmp_path):
    from srcurvann.inpaint.factory import load_model
    from srcurvann.inpaint.views import DihedralViews
    from srcurvann.repair.core import with_views

    img, render, _ = _one_image()
    torch.manual_seed(0)
    G, _, _, gkw = build("curvunet", SMALL | {"output": "offset", "scale": True})
    torch.nn.init.normal_(G.head.weight, std=0.3)                     # predict something
    path = tmp_path / "offset.pt"
    torch.save({"arch": "curvunet", "generator": gkw, "state_dict": G.state_dict()}, path)
    net = load_model(path)
    one = LearnedOffset(net, render)
    assert with_views(one, 1) is one
    four = with_views(one, 4)
    assert isinstance(four, LearnedOffset) and isinstance(four.inpainter, DihedralViews)
    R, hole = roi_radius(img.roi), img.mask & img.valid
    x = scale_free_t(img.t, R, render)
    # the mean of the network's own predictions on each transformed input, transformed back
    from srcurvann.data import dihedral
    from srcurvann.inpaint.views import ORDER, undo_dihedral
    preds = []
    for k in ORDER[:4]:
        preds.append(undo_dihedral(net.complete_field(dihedral(x, k), dihedral(hole, k),
                                                      dihedral(img.valid, k)), k))
    out = four(img)
    assert np.allclose(out[hole], np.mean(preds, 0)[hole] * R, atol=1e-4)   # float32 batches
    assert np.all(out[~hole] == 0)
    # the views' disagreement widens the scale beyond the network's own: 2 b^2 = own + var
    spread = np.var(preds, 0) * R * R
    one(img)
    assert four.scale.shape == hole.shape
    assert np.all(four.scale[hole] ** 2 >= 0.5 * spread[hole] - 1e-9)
    assert (four.scale[hole] > one.scale[hole]).mean() > 0.5


def test_an_offset_network_is_packed_alone_as_a_model_file_with_its_provenance(tmp_path):
    from srcurvann.inpaint.modelfile import pack, read
    from srcurvann.repair.run import make_source

    G, _, _, gkw = build("curvunet", SMALL | {"output": "offset"})
    path = tmp_path / "offset.pt"
    torch.save({"arch": "curvunet", "generator": gkw, "state_dict": G.state_dict(), "step": 7},
               path)
    out = tmp_path / "packed.pt"
    pack([path], out, provenance={"commit": "abc", "params": "123"})
    ck = read(out)
    assert "members" not in ck and ck["step"] == 7 and ck["provenance"]["commit"] == "abc"
    assert all(torch.equal(ck["state_dict"][k], v) for k, v in G.state_dict().items())
    src = make_source("curvunet", RenderSettings.from_config(_cfg()), checkpoint=out)
    assert isinstance(src, LearnedOffset)
    for bad in ({"small": [path]}, {"gain": 2.0}):
        with pytest.raises(ValueError, match="packed alone"):
            pack([path], tmp_path / "no.pt", **bad)
    with pytest.raises(ValueError, match="packed alone"):
        pack([path, path], tmp_path / "no.pt")


def test_a_packed_file_s_views_are_what_a_repair_takes_when_repair_views_is_null(tmp_path):
    from srcurvann.inpaint.modelfile import pack, read
    from srcurvann.inpaint.views import DihedralViews
    from srcurvann.repair.core import repair_mesh, with_views
    from srcurvann.repair.run import make_source

    _, render, p = _one_image()
    torch.manual_seed(0)
    G, _, _, gkw = build("curvunet", SMALL | {"output": "offset"})
    torch.nn.init.normal_(G.head.weight, std=0.3)                     # predict something
    bare = tmp_path / "offset.pt"
    torch.save({"arch": "curvunet", "generator": gkw, "state_dict": G.state_dict()}, bare)
    out = tmp_path / "packed.pt"
    pack([bare], out, views=4)
    assert read(out)["views"] == 4
    src = make_source("curvunet", render, checkpoint=out)
    four = with_views(src, None)
    assert isinstance(four.inpainter, DihedralViews) and four.inpainter.views == 4
    assert with_views(src, 1) is src                                  # an explicit number wins
    plain = make_source("curvunet", render, checkpoint=bare)          # a file recording none: 1
    assert with_views(plain, None) is plain
    with pytest.raises(ValueError, match="views must be one of"):
        pack([bare], tmp_path / "no.pt", views=3)
    # through the repair: null takes the file's 4 views, the same vertices as asking for 4
    kw = dict(image_size=64, margin=3, band_smooth_iters=0, coarse_density=None, probe=0)
    got = {v: repair_mesh(p.V, p.F, make_source("curvunet", render, checkpoint=out),
                          settings(views=v, **kw)).V for v in (None, 4, 1)}
    assert np.array_equal(got[None], got[4]) and not np.allclose(got[None], got[1])
    assert np.array_equal(got[None][: len(p.V)], p.V)


def test_settings_an_offset_source_cannot_use_are_reported_not_ignored():
    from srcurvann.repair.core import repair_mesh

    _, render, p = _one_image()
    kw = dict(image_size=64, margin=3, band_smooth_iters=0, coarse_density=None)
    quiet = repair_mesh(p.V, p.F, LearnedOffset(_Const(0.05), render), settings(probe=0, **kw))
    assert not any("not applied" in w for w in quiet.warnings)
    r = repair_mesh(p.V, p.F, LearnedOffset(_Const(0.05), render),
                    settings(probe=3, clip=0.02, **kw))
    said = [w for w in r.warnings if "not applied" in w]
    assert len(said) == 1 and "repair.probe, repair.clip" in said[0]
    assert np.array_equal(r.V, quiet.V)                  # and the repair is the same

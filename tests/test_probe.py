"""The probe gate: holes cut from the known surface next to a hole, repaired and measured."""
import numpy as np
import pytest
import trimesh

from srcurvann.inpaint import get_inpainter
from srcurvann.mesh import topology as topo
from srcurvann.prior import fairing as fl
from srcurvann.repair.core import repair_mesh
from srcurvann.repair.gate import decide, gate_threshold
from srcurvann.repair.probe import (make_probe, pool_ratios, pooled_scale, probe_error,
                                    probe_seeds, spread)
from srcurvann.roi.context import CURVATURE_RINGS
from srcurvann.roi.fill import liepa_fill
from srcurvann.roi.image import RoiImage
from srcurvann.roi.source import ImageInpainting, ImageSource, Oracle, RangeClipped, Scaled
from conftest import REPO, settings
from test_repair import KW, bumpy_sphere, perforated


class Bumper:
    """A harmful scalar source: it raises the curvature image by 0.3 over every hole."""
    scalar = True
    name = "bumper"
    probe_ok, last, render = True, None, None

    def __init__(self):
        self.calls = 0

    def set_frame(self, center, s):
        pass

    def __call__(self, img):
        self.calls += 1
        return np.where(img.mask, np.clip(img.t + 0.3, 0.0, 1.0), img.t)


def _img():
    t = np.linspace(0.2, 0.6, 16).reshape(4, 4)
    mask = np.zeros((4, 4), bool)
    mask[1:3, 1:3] = True
    return RoiImage(rgb=np.zeros((4, 4, 3), np.uint8), mask=mask, valid=np.ones((4, 4), bool),
                    uv=np.zeros((0, 2)), roi=None, t=t)


def test_scaled_source_scales_the_correction_and_gain_zero_is_the_identity():
    img, src = _img(), Bumper()
    assert Scaled(src, 0.0)(img) is img.t and src.calls == 0        # never calls the source
    one = Scaled(src, 1.0)(img)
    assert np.array_equal(one, src(img))
    two = Scaled(src, 2.0)(img)
    assert np.allclose(two - img.t, 2.0 * (one - img.t))
    assert np.array_equal(two[~img.mask], img.t[~img.mask])


def test_range_clipped_keeps_the_hole_within_the_known_pixels_range():
    img, src = _img(), Bumper()
    known = img.t[~img.mask]
    out = RangeClipped(src, 0.0)(img)
    assert np.array_equal(out[~img.mask], img.t[~img.mask])             # known pixels untouched
    assert out[img.mask].max() <= known.max() and out[img.mask].min() >= known.min()
    raised = src(img)[img.mask]                                          # some values were cut
    assert (raised > known.max()).any() and np.array_equal(out[img.mask], np.minimum(raised,
                                                                                      known.max()))
    inner = RangeClipped(src, 0.25)(img)[img.mask]                       # a narrower range
    assert inner.max() <= np.quantile(known, 0.75) + 1e-12
    for bad in (0.5, -0.1, float("nan")):
        with pytest.raises(ValueError, match="quantile"):
            RangeClipped(src, bad)


def _one_hole():
    V, F = bumpy_sphere(subdiv=5, bumps=6, seed=1)
    p = perforated(V, F, seed=4, n_holes=1)
    fill = liepa_fill(p.V, p.F)
    return V, F, p, fill, topo.vertex_faces(fill.F, len(fill.V))


def test_probe_seeds_lie_on_the_known_surface_at_the_probe_distance():
    _, _, p, fill, vf = _one_hole()
    hole = fill.holes[0]
    seeds = probe_seeds(fill, vf, hole, distance=2.5, count=4)
    assert len(seeds) == 4 and len(np.unique(seeds)) == 4
    assert (seeds < fill.n_original).all()                          # original vertices only
    r = np.sqrt(topo.face_areas(fill.V, fill.F[hole["faces"]]).sum() / np.pi)
    d = np.linalg.norm(fill.V[seeds] - fill.V[hole["vertices"]].mean(0), axis=1)
    assert (np.abs(d - 2.5 * r) <= 0.5 * r + 1e-12).all()
    assert np.array_equal(seeds, probe_seeds(fill, vf, hole, distance=2.5, count=4))


def test_probe_is_a_local_hole_of_the_same_size_cut_from_the_original_surface():
    V, F, p, fill, vf = _one_hole()
    hole = fill.holes[0]
    rings = KW["max_rings"] + CURVATURE_RINGS
    for seed in probe_seeds(fill, vf, hole, distance=2.5, count=3):
        pr, why = make_probe(fill, vf, hole, int(seed), coarse_density=0.8, rings=rings,
                             fill_kw={})
        assert pr is not None, why
        # the truth is the original surface, away from the real hole's fill
        gt = trimesh.Trimesh(p.V, p.F, process=False)
        _, d, _ = trimesh.proximity.closest_point(gt, pr.truth)
        assert d.max() < 1e-9
        near = np.linalg.norm(pr.truth[:, None] - fill.V[hole["vertices"]][None], axis=2)
        assert near.min() > 0
        # about as many new vertices as the hole's, on a cut much smaller than the mesh
        n_truth = len(pr.truth)
        assert 0.3 * len(hole["vertices"]) < len(pr.fine.free) < 3 * len(hole["vertices"])
        assert len(pr.fine.V) < 0.5 * len(fill.V) and n_truth > 0
        assert pr.coarse is not None and len(pr.coarse.free) < len(pr.fine.free)
        # Liepa's own positions give Liepa's error: the ratio's denominator
        assert probe_error(pr.fine, pr.fine.V[pr.fine.free], pr.truth) == pr.liepa_error > 0


def test_spread_picks_evenly_and_all_when_few():
    assert spread(3, 10).tolist() == [0, 1, 2]
    assert spread(10, 3).tolist() == [0, 4, 9]


def test_probe_gate_gives_a_harmful_source_the_identity_and_never_moves_originals():
    V, F = bumpy_sphere(subdiv=5, bumps=6, seed=1)
    p = perforated(V, F, seed=4, n_holes=3)
    kw = KW | {"coarse_density": 0.8}
    gated = repair_mesh(p.V, p.F, Bumper(), settings(probe=2, probe_holes=3, probe_fallback="identity", **kw))
    assert gated.probe["gain"] == 0.0 and gated.probe["probes"] >= 2
    assert gated.probe["ratios"][1.0] > 1.0
    assert np.array_equal(gated.V[: len(p.V)], p.V)
    ident = repair_mesh(p.V, p.F, ImageInpainting(get_inpainter("identity")), settings(**kw))
    assert np.array_equal(gated.V, ident.V) and np.array_equal(gated.F, ident.F)
    # with no threshold the gain is the probes' choice, and the record holds every gain's ratio
    free = repair_mesh(p.V, p.F, Bumper(), settings(probe=1, probe_holes=2, probe_gains=[0.5, 1.0], probe_threshold=99.0, **kw))
    r = free.probe["ratios"]
    assert set(r) == {0.5, 1.0} and free.probe["gain"] == min(r, key=r.get)


def test_the_liepa_fallback_keeps_liepas_fill_of_every_hole_the_gate_fails():
    V, F = bumpy_sphere(subdiv=5, bumps=6, seed=1)
    p = perforated(V, F, seed=4, n_holes=3)
    kw = KW | {"coarse_density": 0.8}
    liepa = repair_mesh(p.V, p.F, None, settings(**kw))
    src = Bumper()
    gated = repair_mesh(p.V, p.F, src, settings(probe=2, probe_holes=3, **kw))     # the default: liepa
    calls = src.calls                                # the probes' only: no real hole is shown
    assert gated.probe["gain"] is None and gated.probe["ratios"][1.0] > 1.0
    assert np.array_equal(gated.V, liepa.V) and np.array_equal(gated.F, liepa.F)
    assert not any(h["deformed"] for h in gated.holes)
    assert all("probe gate" in h["reason"] for h in gated.holes if h["new_vertices"] >= 5)
    assert calls == gated.probe["probes"] * 2        # one coarse, one fine image per probe
    # probed: the identity is probed too; it keeps the identity where those probes pass
    both = repair_mesh(p.V, p.F, Bumper(), settings(probe=2, probe_holes=3, probe_fallback="probed", **kw))
    r0 = both.probe["ratios"][0.0]
    ident = repair_mesh(p.V, p.F, ImageInpainting(get_inpainter("identity")), settings(**kw))
    tau = both.probe["threshold"]
    assert both.probe["gain"] == (0.0 if r0 <= tau else None)
    assert np.array_equal(both.V, ident.V if r0 <= tau else liepa.V)
    # a threshold the source passes: the fallback does not matter
    free = repair_mesh(p.V, p.F, Bumper(), settings(probe=1, probe_holes=2, probe_threshold=99.0, probe_fallback="liepa", **kw))
    assert free.probe["gain"] == 1.0 and any(h["deformed"] for h in free.holes)
    with pytest.raises(ValueError, match="probe_fallback"):
        repair_mesh(p.V, p.F, Bumper(), settings(probe=2, probe_fallback="blend", **kw))


def test_the_gate_margin_is_counted_in_squared_hole_radii_of_error_over_liepas():
    # two probes: 300 points of a hole of radius 0.1, 100 of one of radius 0.2
    each = [{"points": 300, "liepa": 1e-3, "radius": 0.1}, {"points": 100, "liepa": 3e-3,
                                                              "radius": 0.2}]
    sc = pooled_scale(each)
    assert sc["liepa"] == pytest.approx((300 * 1e-3 + 100 * 3e-3) / 400)
    assert sc["radius2"] == pytest.approx((300 * 0.01 + 100 * 0.04) / 400)
    assert pooled_scale([]) == {"liepa": None, "radius2": None}
    # Liepa's probe error of 0.1 R^2: a margin of 0.02 R^2 asks for a ratio of 0.8
    assert gate_threshold(1.0, 0.02, 0.01, 1e-3) == pytest.approx(0.8)
    assert gate_threshold(1.0, 0.02, 0.01, 1e-2) == pytest.approx(0.98)   # 1 R^2: about 1
    assert gate_threshold(0.95, 0.0, 0.01, 1e-3) == 0.95
    assert gate_threshold(1.0, 0.02, None, None) == 1.0                   # no probe
    # in errors: the source's total must be below Liepa's by margin R^2 per truth point
    tau = gate_threshold(1.0, 0.02, sc["radius2"], sc["liepa"])
    liepa_total = 300 * 1e-3 + 100 * 3e-3
    assert tau * liepa_total == pytest.approx(liepa_total - 0.02 * (300 * 0.01 + 100 * 0.04))


def test_a_source_whose_probe_gain_is_inside_the_margin_keeps_liepas_fill():
    V, F = bumpy_sphere(subdiv=5, bumps=6, seed=1)
    p = perforated(V, F, seed=4, n_holes=3)
    kw = KW | {"coarse_density": 0.8}
    liepa = repair_mesh(p.V, p.F, None, settings(**kw))
    # a threshold of 99 passes the source without a margin ...
    free = repair_mesh(p.V, p.F, Bumper(), settings(probe=1, probe_holes=2, probe_threshold=99.0, probe_margin=0.0, **kw))
    assert free.probe["gain"] == 1.0 and free.probe["threshold"] == 99.0
    # ... and the threshold it is held to drops by margin * radius2 / liepa
    rec = free.probe
    assert {k: rec[k] for k in ("liepa", "radius2")} == pooled_scale(rec["each"])
    assert 0 < rec["liepa"] < rec["radius2"] < 0.25    # the normalized frame's holes
    m = 50.0 * rec["liepa"] / rec["radius2"]           # a margin of 50 Liepa errors: threshold 49
    half = repair_mesh(p.V, p.F, Bumper(), settings(probe=1, probe_holes=2, probe_threshold=99.0, probe_margin=m, **kw))
    assert half.probe["threshold"] == pytest.approx(49.0) and half.probe["gain"] == 1.0
    # a margin beyond what the source's probes show: rejected, and the result is Liepa's exactly
    big = repair_mesh(p.V, p.F, Bumper(), settings(probe=1, probe_holes=2, probe_threshold=99.0, probe_margin=1.0e4 * m, **kw))
    assert big.probe["threshold"] < big.probe["ratios"][1.0] and big.probe["gain"] is None
    assert np.array_equal(big.V, liepa.V) and np.array_equal(big.F, liepa.F)
    assert np.array_equal(big.V[: len(p.V)], p.V)
    # a bad margin is an error up front, with the gate on or off (a NaN too)
    for probe, margin in ((1, -0.1), (0, -0.1), (0, float("nan"))):
        with pytest.raises(ValueError, match="probe_margin"):
            repair_mesh(p.V, p.F, Bumper(), settings(probe=probe, probe_margin=margin, **kw))


def test_sources_that_read_the_truth_are_never_probed():
    V, F = bumpy_sphere(subdiv=4, bumps=4, seed=3)
    p = perforated(V, F, seed=2, n_holes=2)
    oracle = Oracle(V, F, p.kept, p.removed_faces, settings(image_size=64, margin=3).render)
    assert repair_mesh(p.V, p.F, oracle, settings(probe=2, **KW)).probe is None


def test_matched_probe_seeds_sit_on_surface_curved_like_the_holes_surroundings():
    from srcurvann.images.curvature import mean_curvature

    _, _, p, fill, vf = _one_hole()
    hole = fill.holes[0]
    anywhere = probe_seeds(fill, vf, hole, distance=2.5, count=40)
    matched = probe_seeds(fill, vf, hole, distance=2.5, count=4, match=0.25)
    assert len(matched) == 4 and (matched < fill.n_original).all()
    assert np.array_equal(matched, probe_seeds(fill, vf, hole, distance=2.5, count=4, match=0.25))
    H = np.abs(mean_curvature(fill.V, fill.F))
    loop = np.asarray(hole["loops"][0])
    A = topo.vertex_adjacency(fill.F, len(fill.V))
    on = np.zeros(len(fill.V), bool)
    on[loop] = True
    near = ((A @ on.astype(float)) > 0) & ~on
    near[fill.n_original:] = False
    ref = np.log(np.median(H[near]))
    assert np.median(np.abs(np.log(H[matched]) - ref)) <= np.median(np.abs(np.log(H[anywhere]) - ref))


def test_the_total_pool_is_the_probes_error_over_liepas_as_the_benchmark_pools_holes():
    # two probes: a large one the source halves, a nearly exact planar one it makes 10^4 worse
    ratios, liepa, points = [0.5, 1.0e4], [2.0e-3, 1.0e-9], [400, 30]
    total = pool_ratios(ratios, liepa, points, "total")
    err = np.asarray(ratios) * liepa                    # each probe's error with the source
    n = np.asarray(points)
    assert total == pytest.approx((n * err).sum() / (n * np.asarray(liepa)).sum())
    assert 0.5 < total < 0.51                           # the planar probe barely counts
    assert pool_ratios(ratios, liepa, points, "median") == pytest.approx(5000.25)
    assert pool_ratios([], [], [], "total") is None
    with pytest.raises(ValueError, match="probe pooling"):
        pool_ratios(ratios, liepa, points, "mean")


def test_the_probe_record_pools_every_probe_it_lists():
    V, F = bumpy_sphere(subdiv=5, bumps=6, seed=1)
    p = perforated(V, F, seed=4, n_holes=3)
    kw = KW | {"coarse_density": 0.8}
    for pool in ("total", "median"):
        res = repair_mesh(p.V, p.F, Bumper(), settings(probe=2, probe_holes=3, probe_pool=pool, **kw))
        each = res.probe["each"]
        assert len(each) == res.probe["probes"] >= 2
        assert {e["hole"] for e in each} <= set(res.probe["holes"])
        assert all(e["liepa"] > 0 and e["points"] > 0 and e["radius"] > 0 for e in each)
        r = [e["ratios"][1.0] for e in each]
        assert res.probe["ratios"][1.0] == pool_ratios(
            r, [e["liepa"] for e in each], [e["points"] for e in each], pool)
        assert res.probe["gain"] is None                # harmful by either pool: Liepa's fill
    with pytest.raises(ValueError, match="probe_pool"):
        repair_mesh(p.V, p.F, Bumper(), settings(probe=2, probe_pool="mean", **kw))


def test_the_gate_decides_from_the_pooled_ratios_alone():
    """:func:`decide`, the policy the repair and the replay tools share."""
    assert decide({1.0: 0.8}, 1.0, "liepa", [1.0]) == 1.0                 # passes
    assert decide({0.5: 0.7, 1.0: 0.7}, 1.0, "liepa", [0.5, 1.0]) == 0.5  # ties: the lower gain
    assert decide({1.0: 1.2}, 1.0, "identity", [1.0]) == 0.0
    assert decide({1.0: 1.2}, 1.0, "liepa", [1.0]) is None
    assert decide({1.0: 1.2, 0.0: 0.95}, 1.0, "probed", [1.0]) == 0.0     # the identity passes
    assert decide({1.0: 1.2, 0.0: 1.05}, 1.0, "probed", [1.0]) is None
    assert decide({1.0: None}, 1.0, "liepa", [1.0]) == 1.0                # no probe: the source
    assert decide({1.0: 1.2}, 1.3, "liepa", [1.0]) == 1.0                 # a looser threshold


def test_the_sources_satisfy_the_image_source_protocol():
    img_src = ImageInpainting(get_inpainter("identity"))
    for src in (img_src, Scaled(img_src, 0.5), Bumper(), fl.Recorder(img_src)):
        assert isinstance(src, ImageSource), type(src).__name__
    assert not img_src.probe_ok and Bumper().probe_ok


def _recorded_rois(fair_iters=0):
    """The ROI records of a perforated bumpy sphere (:func:`srcurvann.prior.fairing.collect_mesh`)."""
    V, F = bumpy_sphere(subdiv=4, bumps=5, seed=5)
    p = perforated(V, F, seed=3, n_holes=2)
    oracle = Oracle(V, F, p.kept, p.removed_faces, settings(image_size=64, margin=3).render)
    rec = fl.Recorder(oracle)
    repair_mesh(p.V, p.F, rec, settings(**{**KW, "fair_iters": fair_iters}))
    gt = trimesh.Trimesh(oracle.Vg, oracle.Fg, process=False)
    return fl, [fl.roi_record(img, ot, gt, damping=KW["damping"]) for img, ot in rec.images]


def test_the_linear_fairing_step_is_the_repairs_first_step_and_the_decoding_its_sampling():
    import torch

    from srcurvann.roi.image import sample_curvature
    from srcurvann.repair.deform import _operators, fair_to_curvature

    fl, recs = _recorded_rois()
    assert len(recs) == 2
    for r in recs:
        V, F = r["V"].numpy().astype(np.float64), r["F"].numpy()
        free, ring = r["free"].numpy(), r["ring"].numpy()
        rows = np.concatenate([free, ring])
        t = np.where(r["hole"].numpy(), r["oracle"].numpy(), r["t"].numpy()).astype(np.float64)
        H = sample_curvature(t, r["uv"].numpy().astype(np.float64), settings().render)
        Ht = fl.decode_rows(torch.from_numpy(t).float(), r["uv"], scale=8.0).double().numpy()
        assert np.allclose(Ht, H, rtol=1e-3, atol=1e-3 * np.abs(H).max())
        # a target near the current curvature keeps the step inside the trust region
        from srcurvann.images.curvature import mean_curvature

        H0 = mean_curvature(V, F)[rows]
        Hs = H0 + 0.05 * (H - H0)
        V1 = fair_to_curvature(V, F, free, rows, Hs, iters=1, damping=KW["damping"])
        N = _operators(V, F)[2][free]
        step = ((V1[free] - V[free]) * N).sum(1)
        lin = r["delta0"].double().numpy() + r["M"].double().numpy() @ Hs
        assert np.abs(lin - step).max() < 1e-2 * np.abs(step).max()    # (float32 storage)
        # the truth's offsets: a vertex moved by d along its normal lands on the true surface
        assert np.abs(r["d"].numpy()).max() > 0 and _liepa_scores_its_own_offsets(fl, r)


def _liepa_scores_its_own_offsets(fl, r):
    """Liepa's fill (no offset) scores its own |d| in the proxy."""
    import torch

    zero = fl.proxy_error({**r, "delta0": torch.zeros_like(r["delta0"]),
                           "M": torch.zeros_like(r["M"])}, r["t"], scale=8.0)
    return abs(float(zero) - fl.liepa_error(r)) < 1e-6


def test_the_fitted_loss_is_the_fairings_error_and_its_gradient_lowers_it():
    import torch

    from srcurvann.core.config import load_params

    fl, recs = _recorded_rois()
    cfg = load_params(REPO / "params.yaml", [])
    gained = 0
    for r in recs:
        p = r["t"].clone().requires_grad_(True)                      # start from the identity
        e = fl.fitted_error(r, p, scale=8.0, cfg=cfg)
        assert abs(float(e.detach()) - fl.exact_error(r, p.detach(), scale=8.0, cfg=cfg)) < 1e-6
        e.backward()
        g = p.grad
        assert g[~r["hole"]].abs().max() == 0                        # known pixels do not count
        assert g.abs().max() > 0
        step = 0.002 / float(g.abs().max())
        after = fl.exact_error(r, (p - step * g).detach().clamp(0, 1), scale=8.0, cfg=cfg)
        gained += after < float(e.detach())
    assert gained == len(recs)


def test_on_policy_collect_shows_the_coarse_pass_to_the_model_and_records_the_fine_pass():
    """``collect --coarse-model``: each hole's coarse ROI goes to the model, its fine ROI (one
    per hole, at the fine density, starting where the carried coarse pass left it) to the
    recorder, told apart by the pass each image says it comes from (``RoiImage.stage``)."""
    V, F = bumpy_sphere(subdiv=4, bumps=5, seed=5)
    p = perforated(V, F, seed=3, n_holes=2)
    oracle = Oracle(V, F, p.kept, p.removed_faces, settings(image_size=64, margin=3).render)

    class Counting:
        name, probe_ok, last, render = "counting", False, None, None

        def __init__(self):
            self.images = []

        def set_frame(self, center, s):
            oracle.set_frame(center, s)

        def __call__(self, img):
            self.images.append(img)
            return oracle(img)                           # a coarse pass that moves the fill

    coarse, rec = Counting(), fl.Recorder(oracle)
    repair_mesh(p.V, p.F, fl.ByPass(coarse, rec), settings(**{**KW, "coarse_density": 0.8,
                                                              "fair_iters": 0}))
    liepa = fl.Recorder(oracle)
    repair_mesh(p.V, p.F, liepa, settings(**{**KW, "fair_iters": 0}))   # fine only, from Liepa
    assert all(c.stage == "coarse" for c in coarse.images)
    assert all(f.stage == "fine" for f, _ in rec.images)
    assert len(coarse.images) == len(rec.images) == len(liepa.images) == 2
    for c, (f, _), (l, _) in zip(coarse.images, rec.images, liepa.images):
        assert len(c.roi.free) < len(f.roi.free) == len(l.roi.free)      # coarse, then fine
        moved = np.linalg.norm(f.roi.V[f.roi.free] - l.roi.V[l.roi.free], axis=1)
        assert moved.max() > 1e-4                    # the fine pass starts from the coarse one
        assert np.allclose(f.roi.V[f.roi.ring], l.roi.V[l.roi.ring])   # the ring is original

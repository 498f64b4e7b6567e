"""The prior's confidence: CurvUNet's scale head, its likelihood training, the combined scale of
ensembles and views, and the repair's per-pixel shrinkage and per-hole gate."""
import numpy as np
import pytest
import torch

from conftest import FnSource, icosphere, settings
from srcurvann.inpaint.ensemble import combined_scale
from srcurvann.inpaint.modelfile import CheckpointError, load_state
from srcurvann.inpaint.nets import build
from srcurvann.inpaint.train import train
from srcurvann.roi.source import Confident

SMALL = {"ch": 4, "max_ch": 8, "levels": 2}


def _net(scale: bool, seed: int = 0):
    torch.manual_seed(seed)
    G, _, _, gkw = build("curvunet", SMALL | {"scale": scale})
    torch.nn.init.normal_(G.head.weight, std=0.5)           # a net that changes its input
    return G, gkw


def test_the_scale_head_never_changes_the_prediction_nor_trains_the_trunk():
    G, _ = _net(True)
    x = torch.rand(2, 3, 20, 28)                            # not a multiple of the levels' stride
    mu, log_b = G(x, scale=True)
    assert torch.equal(mu, G(x)) and log_b.shape == mu.shape == (2, 1, 20, 28)
    assert torch.allclose(log_b, torch.full_like(log_b, -3.0))      # b = e^-3 before training
    log_b.sum().backward()
    trunk = [p.grad for n, p in G.named_parameters() if not n.startswith("scale_")]
    assert all(g is None or not g.any() for g in trunk)              # the trunk is detached
    assert G.scale_head.bias.grad is not None and G.scale_head.bias.grad.abs().sum() > 0
    with pytest.raises(ValueError, match="no scale head"):
        _net(False)[0](x, scale=True)


def test_a_file_without_the_head_loads_into_a_net_with_it_and_nothing_else_may_be_missing():
    G0, _ = _net(False, seed=1)
    G, _ = _net(True, seed=2)
    load_state(G, G0.state_dict(), "old.pt", "generator", optional=("scale_",))
    x = torch.rand(1, 3, 16, 16)
    assert torch.equal(G(x), G0(x))
    partial = {k: v for k, v in G0.state_dict().items() if not k.startswith("head.")}
    with pytest.raises(CheckpointError, match="old.pt.*missing keys"):
        load_state(G, partial, "old.pt", "generator", optional=("scale_",))


def test_scale_only_training_fits_the_scale_and_keeps_the_mean_bit_for_bit(shard_dir, tmp_path):
    from test_inpaint import tiny_cfg

    G0, gkw = _net(False, seed=3)
    init = tmp_path / "mean.pt"
    torch.save({"arch": "curvunet", "generator": gkw, "state_dict": G0.state_dict()}, init)
    loss = dict(l1_hole=0.0, l1_known=0.0, adv=0.0, fm=0.0, r1=0.0, perceptual=0.0, aux=0.0,
                nll=1.0)
    cfg = tiny_cfg(steps=6, lr=1e-2, loss=loss, scale_only=True,
                   curvunet={"generator": SMALL | {"scale": True}, "discriminator": {},
                             "init_from": str(init)})
    s = train("curvunet", shard_dir, tmp_path / "run", cfg=cfg, seed=0)
    ck = torch.load(tmp_path / "run" / "model.pt", weights_only=True)
    assert ck["generator"]["scale"] is True and np.isfinite(s["nll"])
    for k, v in G0.state_dict().items():
        assert torch.equal(ck["state_dict"][k], v), k                   # the mean network as given
    assert not torch.equal(ck["state_dict"]["scale_head.bias"], torch.tensor([-3.0]))
    bad = dict(cfg, curvunet={"generator": SMALL, "discriminator": {}, "init_from": str(init)})
    with pytest.raises(CheckpointError, match="scale_only needs a network with a scale head"):
        train("curvunet", shard_dir, tmp_path / "bad", cfg=bad, seed=0)


def test_the_combined_scale_is_the_law_of_total_variance():
    p = np.stack([np.zeros((1, 2, 2)), np.full((1, 2, 2), 2.0)])   # members 0 and 2: var 1
    b = [np.full((1, 2, 2), 0.5), np.full((1, 2, 2), 1.5)]
    got = combined_scale(b, p)
    assert np.allclose(got, np.sqrt((0.25 + 2.25) / 2 + 0.5))
    assert np.allclose(combined_scale([None, None], p), np.sqrt(0.5))  # disagreement alone
    assert combined_scale([None], p[:1]) is None


def test_a_loaded_scale_model_reports_its_scale_through_ensembles_and_views(tmp_path):
    from srcurvann.inpaint.factory import load_model
    from srcurvann.inpaint.modelfile import pack
    from srcurvann.inpaint.views import DihedralViews

    G, gkw = _net(True)
    p = tmp_path / "s.pt"
    torch.save({"arch": "curvunet", "generator": gkw, "state_dict": G.state_dict()}, p)
    pack([p], tmp_path / "pack.pt")
    t = np.random.default_rng(0).random((2, 16, 16))
    hole = np.zeros_like(t, bool)
    hole[:, 4:10, 4:10] = True
    valid = np.ones_like(hole)
    for inp in (load_model(p), load_model(tmp_path / "pack.pt")):
        inp.complete_t(t, hole, valid)
        assert inp.last_scale.shape == t.shape and np.allclose(inp.last_scale, np.exp(-3.0), rtol=1e-5)
    views = DihedralViews(load_model(p), 4)
    views.complete_t(t, hole, valid)
    assert views.last_scale.shape == t.shape and (views.last_scale >= np.exp(-3.0) - 1e-6).all()


def _img(t, rgb=None):
    from types import SimpleNamespace

    hole = np.zeros(t.shape, bool)
    hole[2:6, 2:6] = True
    return SimpleNamespace(t=t, rgb=rgb, mask=hole, valid=np.ones_like(hole))


class _ScaledSource(FnSource):
    """A source that predicts the scale ``b`` (an array, or one value for every pixel)."""

    def __init__(self, fn, b):
        super().__init__(fn)
        self.b, self.scale = b, None

    def __call__(self, img):
        self.scale = np.broadcast_to(self.b, img.t.shape)
        return self.fn(img)


def test_confident_shrinks_each_pixel_by_its_noise_and_its_gate_keeps_the_identity():
    t = np.zeros((8, 8))
    img = _img(t)
    r = np.zeros((8, 8))
    r[2:6, 2:4], r[2:6, 4:6] = 0.4, 0.01                # a sure correction and a tiny one
    b = np.full((8, 8), 0.02)
    src = _ScaledSource(lambda im: im.t + r, b)
    out = Confident(src, 1.0)(img)
    w = r ** 2 / (r ** 2 + 2 * b ** 2)
    assert np.allclose(out[img.mask], (w * r)[img.mask])
    assert out[2, 2] > 0.39 and out[2, 5] < 0.002           # kept above its noise, gone within
    assert np.array_equal(out[~img.mask], t[~img.mask])
    gated = Confident(src, 0.0, gate=100.0)
    assert np.array_equal(gated(img), t) and gated.last["weight"] == 0.0
    snr = np.sqrt((r[img.mask] ** 2).mean() / (2 * 0.02 ** 2))
    assert gated.last["snr"] == pytest.approx(snr, rel=1e-3)
    plain = FnSource(lambda im: im.t + r)                    # no scale: passed through
    assert np.array_equal(Confident(plain, 1.0)(img), t + r)
    with pytest.raises(ValueError, match="0 or more"):
        Confident(src, float("nan"))


def test_a_repair_with_confidence_never_moves_an_original_vertex_and_records_the_snr():
    import trimesh

    from srcurvann.repair.core import repair_mesh

    V, F = icosphere(3)
    keep = np.ones(len(F), bool)
    keep[np.argsort(np.linalg.norm(V[F].mean(1) - V[0], axis=1))[:20]] = False
    src = _ScaledSource(lambda im: np.clip(im.t + 0.1 * im.mask, 0, 1), 1.0)
    res = repair_mesh(V, F[keep], source=src, settings=settings(confidence=1.0,
                                                                confidence_gate=2.0))
    assert np.array_equal(res.V[:len(V)], V)
    m = trimesh.Trimesh(res.V, res.F, process=False)
    assert m.is_watertight and m.is_winding_consistent
    gates = [h.get("gate") for h in res.holes if h.get("gate")]
    assert gates and all(g["weight"] == 0.0 and g["snr"] < 2.0 for g in gates)
    with pytest.raises(ValueError, match="repair.confidence"):
        settings(confidence=-1.0)

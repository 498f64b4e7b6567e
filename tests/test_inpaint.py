"""Inpainting architectures, the Inpainter interface, training, resumption, DDP and metrics."""
import os
import socket
from pathlib import Path

import numpy as np
import pytest
import torch

from srcurvann.images.colormap import curvature_to_color
from srcurvann.inpaint import available, get_inpainter
from srcurvann.inpaint.evaluate import (
    evaluate_methods,
    image_metrics,
    load_test_samples,
)
from srcurvann.inpaint.nets import ARCHS, build, split_output
from srcurvann.inpaint.nets.common import net_input
from conftest import REPO
from srcurvann.inpaint.nets.crfill import contextual_reconstruction
from srcurvann.inpaint.modelfile import CheckpointError
from srcurvann.inpaint.train import _d_in, train

TINY_SIZES = {"lama": {"generator": {"ngf": 8, "n_down": 2, "n_blocks": 1},
                       "discriminator": {"ndf": 8, "n_layers": 2}},
              "aot": {"generator": {"dim": 16, "n_blocks": 1},
                      "discriminator": {"ndf": 8, "n_layers": 2}},
              "comodgan": {"generator": {"ngf": 8, "max_ch": 16, "n_down": 3, "latent": 16,
                                         "n_mapping": 1},
                           "discriminator": {"ndf": 8, "max_ch": 16, "n_down": 3}},
              "crfill": {"generator": {"cnum": 8}, "discriminator": {"ndf": 8, "n_layers": 2}},
              "tfill": {"generator": {"dim": 16, "n_layers": 1, "heads": 2, "patch": 4, "ngf": 8,
                                      "n_res": 1},
                        "discriminator": {"ndf": 8, "n_layers": 2}},
              "curvunet": {"generator": {"ch": 8, "max_ch": 16, "levels": 3}, "discriminator": {}}}
RAINBOW_ARCHS = sorted(a for a in ARCHS if ARCHS[a].encoding == "rainbow")


def tiny_cfg(**kw):
    cfg = dict(archs=list(ARCHS), steps=4, batch_size=4, lr=1e-3, lr_d=1e-4, betas=[0.5, 0.999],
               loss=dict(l1_hole=1.0, l1_known=0.1, adv=0.01, fm=1.0, r1=0.001, perceptual=0.0,
                         aux=1.0),
               perceptual_weights=None, workers=0, shuffle_buffer=20, log_every=1, eval_every=2,
               eval_batches=1, ckpt_every=2, init_from=None, resume=True, amp=True, **TINY_SIZES)
    cfg.update(kw)
    return cfg


@pytest.mark.parametrize("arch", RAINBOW_ARCHS)
@pytest.mark.parametrize("size", [64, 60])
def test_architectures_output_images_in_range(arch, size):
    torch.manual_seed(0)
    G, D, scheme, _ = build(arch, **TINY_SIZES[arch])
    x = torch.rand(2, 3, size, size)
    m = (torch.rand(2, 1, size, size) > 0.7).float()
    y, extras = split_output(G(net_input(x, m)))
    for img in [y, *extras]:
        assert img.shape == (2, 3, size, size)
        assert float(img.detach().min()) >= 0 and float(img.detach().max()) <= 1
    assert len(extras) == {"crfill": 2, "tfill": 1}.get(arch, 0)
    logits, feats = D(_d_in(scheme, torch.cat([y, x]), m))
    assert logits.shape[:2] == (4, 1) and len(feats) >= 2
    (y.mean() + sum(e.mean() for e in extras)).backward()
    assert all(p.grad is not None for p in G.parameters() if p.requires_grad)
    G.eval()                     # inference: the image alone, deterministic (Co-Mod-GAN: w_avg)
    with torch.no_grad():
        a, b = G(net_input(x, m)), G(net_input(x, m))
    assert isinstance(a, torch.Tensor) and torch.equal(a, b)


def test_contextual_reconstruction_copies_the_matching_known_patch():
    """CR-Fill's auxiliary branch: where a hole location's feature patch equals that of a known
    location, the reconstruction there is that location's 4x4 pixel patch."""
    torch.manual_seed(0)
    h = w = 6
    feat = torch.randn(1, 8, h, w)
    feat[..., 2:5, 2:5] = feat[..., 0:3, 0:3]          # 3x3 context around (3,3) == around (1,1)
    image = torch.rand(1, 3, 4 * h, 4 * w)
    mask = torch.zeros(1, 1, 4 * h, 4 * w)
    mask[..., 12:16, 12:16] = 1                         # location (3, 3) is the hole
    out = contextual_reconstruction(feat, image, mask, scale=200.0)
    assert torch.allclose(out[..., 12:16, 12:16], image[..., 4:8, 4:8], atol=1e-3)
    # every output patch is a convex mix of known pixels only: never the hole's own content
    image2 = image.clone()
    image2[..., 12:16, 12:16] = 7.0
    assert float(contextual_reconstruction(feat, image2, mask).max()) <= 1.0
    # no known location at all: the input comes back
    assert torch.equal(contextual_reconstruction(feat, image, torch.ones_like(mask)), image)


def test_comodgan_samples_latents_in_training_and_tracks_their_mean():
    torch.manual_seed(0)
    G, _, _, _ = build("comodgan", **TINY_SIZES["comodgan"])
    x = torch.rand(2, 4, 32, 32)
    a, b = G(x), G(x)
    assert not torch.equal(a, b)                        # stochastic while training
    assert float(G.w_avg.abs().sum()) > 0               # the running mean moved off zero


def smooth_case(n=48):
    """A smooth curvature field (a bump) rendered as colors, a centered square hole."""
    r, c = np.mgrid[0:n, 0:n] / (n - 1.0)
    H = 30.0 * np.exp(-((r - 0.5) ** 2 + (c - 0.45) ** 2) / 0.08) - 10.0
    img = curvature_to_color(H, transform="arctan", scale=8.0)
    mask = np.zeros((n, n), bool)
    mask[18:30, 18:30] = True
    return img, mask, np.ones((n, n), bool)


@pytest.mark.parametrize("name", ["biharmonic", "telea", "ns"])
def test_classical_inpainters_reproduce_a_smooth_field_and_keep_known_pixels(name):
    img, mask, valid = smooth_case()
    out = get_inpainter(name)(img, mask, valid)
    assert (out[~mask] == img[~mask]).all()
    m = image_metrics(out, img, mask, valid, transform="arctan", scale=8.0)
    assert m["l1_hole"] < {"biharmonic": 0.02, "telea": 0.1, "ns": 0.1}[name], m
    blank = img.copy()
    blank[mask] = 0
    assert image_metrics(blank, img, mask, valid, transform="arctan", scale=8.0)["l1_hole"] > 0.2


@pytest.mark.parametrize("arch", sorted(ARCHS))
def test_learned_inpainter_composite_keeps_known_pixels_and_checks_its_file(arch, tmp_path):
    G, _, _, gkw = build(arch, **TINY_SIZES[arch])
    torch.save({"arch": arch, "generator": gkw, "state_dict": G.state_dict(), "step": 0},
               tmp_path / "model.pt")
    inp = get_inpainter(arch, checkpoint=tmp_path / "model.pt")
    img, mask, valid = smooth_case(32)
    valid[:, :4] = False
    mask[:, :6] = True                       # a hole reaching outside the patch
    out = inp(np.stack([img, img]), np.stack([mask, mask]), np.stack([valid, valid]))
    keep = ~(mask & valid)
    assert (out[0][keep] == img[keep]).all() and (out[1] == out[0]).all()
    other = "lama" if arch != "lama" else "aot"
    with pytest.raises(CheckpointError, match=f"holds a '{arch}' model"):
        get_inpainter(other, checkpoint=tmp_path / "model.pt")
    (tmp_path / "junk.pt").write_bytes(b"nope")
    with pytest.raises(CheckpointError, match="junk.pt"):
        get_inpainter(arch, checkpoint=tmp_path / "junk.pt")
    with pytest.raises(ValueError, match="unknown inpainter"):
        get_inpainter("photoshop")
    assert {*ARCHS, "biharmonic", "telea", "ns"} <= set(available())


def _state(path):
    return torch.load(path, map_location="cpu", weights_only=True)["state_dict"]


@pytest.mark.parametrize("arch", sorted(ARCHS))
def test_resume_equals_an_uninterrupted_run(arch, shard_dir, tmp_path):
    cfg = tiny_cfg(steps=6, ckpt_every=3)
    train(arch, shard_dir, tmp_path / "a", cfg=cfg, seed=3)
    train(arch, shard_dir, tmp_path / "b", cfg=cfg, seed=3, stop_after=3)
    assert not (tmp_path / "b" / "model.pt").exists()
    assert torch.load(tmp_path / "b" / "checkpoint.pt", weights_only=True)["step"] == 3
    train(arch, shard_dir, tmp_path / "b", cfg=cfg, seed=3)
    a, b = _state(tmp_path / "a" / "model.pt"), _state(tmp_path / "b" / "model.pt")
    assert a.keys() == b.keys()
    for k in a:
        assert torch.equal(a[k], b[k]), k
    # resuming a finished run trains nothing, keeps its record and its weights
    before = (tmp_path / "a" / "summary.json").read_text()
    s = train(arch, shard_dir, tmp_path / "a", cfg=cfg, seed=3)
    assert s["step"] == 6 and (tmp_path / "a" / "summary.json").read_text() == before
    assert all(torch.equal(a[k], v) for k, v in _state(tmp_path / "a" / "model.pt").items())


def test_a_finished_run_on_other_data_trains_again(shard_dir, tmp_path, capsys):
    import shutil

    cfg = tiny_cfg(steps=2, eval_every=0)
    train("aot", shard_dir, tmp_path / "a", cfg=cfg, seed=3)
    other = tmp_path / "shards"
    shutil.copytree(shard_dir, other)
    first = sorted(p for p in other.rglob("*.tar"))[0]
    first.write_bytes(first.read_bytes() + b"\0" * 1024)        # other bytes, same samples
    capsys.readouterr()
    s = train("aot", other, tmp_path / "a", cfg=cfg, seed=3)
    assert "another config" in capsys.readouterr().err and s["step"] == 2
    # the same data resumes (nothing to do)
    train("aot", other, tmp_path / "a", cfg=cfg, seed=3)
    assert "another config" not in capsys.readouterr().err


@pytest.mark.parametrize("arch", sorted(ARCHS))
def test_init_from_round_trip_and_mismatch(arch, shard_dir, tmp_path):
    cfg = tiny_cfg(steps=2, eval_every=0)
    train(arch, shard_dir, tmp_path / "src", cfg=cfg, seed=0)
    # zero steps from init_from: the saved generator is exactly the loaded one
    train(arch, shard_dir, tmp_path / "ft", cfg=tiny_cfg(steps=0, resume=False,
                                                         init_from=str(tmp_path / "src" / "model.pt")),
          seed=1)
    a, b = _state(tmp_path / "src" / "model.pt"), _state(tmp_path / "ft" / "model.pt")
    assert all(torch.equal(a[k], b[k]) for k in a)
    # the model file carries the discriminator too, and init_from restores it
    da = torch.load(tmp_path / "src" / "model.pt", weights_only=True)["D"]
    db = torch.load(tmp_path / "ft" / "model.pt", weights_only=True)["D"]
    assert set(da) == set(db) and all(torch.equal(da[k], db[k]) for k in da)
    assert (len(da) > 0) == (ARCHS[arch].discriminator is not None)
    # the full checkpoint (G and D) works too, and fine-tuning then moves the weights
    train(arch, shard_dir, tmp_path / "ft2", cfg=tiny_cfg(steps=2, resume=False, eval_every=0,
          init_from=str(tmp_path / "src" / "checkpoint.pt")), seed=1)
    c = _state(tmp_path / "ft2" / "model.pt")
    assert any(not torch.equal(a[k], c[k]) for k in a if a[k].is_floating_point())
    other = "lama" if arch != "lama" else "aot"
    with pytest.raises(CheckpointError, match="missing keys"):
        train(other, shard_dir, tmp_path / "bad", cfg=tiny_cfg(resume=False,
              init_from=str(tmp_path / "src" / "model.pt")), seed=0)


def test_new_init_weights_under_the_same_name_train_again_from_them(shard_dir, tmp_path, capsys):
    """A new release of the shipped weights keeps its file name, so the checkpoint's fingerprint
    holds the init file's bytes: a finished run fine-tuned from the old file is not resumed, and
    the new run starts from the new file (a zero learning rate: its weights exactly), not from
    scratch. A changed config that starts over starts from ``init_from`` as well."""
    import shutil

    for seed, name in ((0, "old"), (5, "new")):
        train("curvunet", shard_dir, tmp_path / name, cfg=tiny_cfg(steps=2, eval_every=0),
              seed=seed)
    init = tmp_path / "shipped.pt"
    shutil.copy(tmp_path / "old" / "model.pt", init)
    cfg = tiny_cfg(steps=2, eval_every=0, init_from=str(init),
                   curvunet={**TINY_SIZES["curvunet"], "lr": 0.0})
    train("curvunet", shard_dir, tmp_path / "ft", cfg=cfg, seed=1)
    assert (tmp_path / "ft" / "checkpoint.pt").is_file()
    old, new = _state(tmp_path / "old" / "model.pt"), _state(tmp_path / "new" / "model.pt")
    assert all(torch.equal(old[k], v) for k, v in _state(tmp_path / "ft" / "model.pt").items())
    shutil.copy(tmp_path / "new" / "model.pt", init)              # the release, same name
    capsys.readouterr()
    train("curvunet", shard_dir, tmp_path / "ft", cfg=cfg, seed=1)
    assert "other init_from weights; starting over" in capsys.readouterr().err
    got = _state(tmp_path / "ft" / "model.pt")
    assert all(torch.equal(new[k], v) for k, v in got.items())
    assert any(not torch.equal(old[k], v) for k, v in got.items() if v.is_floating_point())
    train("curvunet", shard_dir, tmp_path / "ft", cfg=cfg, seed=1)  # unchanged: resumes
    assert "starting over" not in capsys.readouterr().err
    # another config starts over from init_from too, not from the seed's random weights
    train("curvunet", shard_dir, tmp_path / "ft", seed=1,
          cfg=cfg | {"loss": cfg["loss"] | {"l1_known": 0.2}})
    assert "starting over" in capsys.readouterr().err
    assert all(torch.equal(new[k], v) for k, v in _state(tmp_path / "ft" / "model.pt").items())


def test_an_init_file_that_predicts_something_else_is_refused_by_name(shard_dir, tmp_path):
    """An offset network's weights fit a curvature network's shapes: fine-tuning one as the
    other would train silently on the wrong target, so the train loop refuses, naming the file."""
    from srcurvann.inpaint.modelfile import CheckpointError

    G, _, _, gkw = build("curvunet", {**TINY_SIZES["curvunet"]["generator"], "output": "offset"})
    init = tmp_path / "offset.pt"
    torch.save({"arch": "curvunet", "generator": gkw, "state_dict": G.state_dict()}, init)
    with pytest.raises(CheckpointError, match=r"offset.pt: its network predicts 'offset'"):
        train("curvunet", shard_dir, tmp_path / "ft", seed=1,
              cfg=tiny_cfg(steps=2, eval_every=0, init_from=str(init)))


def test_per_architecture_learning_rates_win(shard_dir, tmp_path):
    """``train.ARCH.lr`` / ``lr_d`` override the section's: a zero generator rate leaves the
    generator exactly at its initialization while the critic still learns, and vice versa."""
    sizes = {**TINY_SIZES["aot"], "lr": 0.0}
    train("aot", shard_dir, tmp_path / "a", cfg=tiny_cfg(steps=2, eval_every=0, aot=sizes), seed=0)
    train("aot", shard_dir, tmp_path / "b", cfg=tiny_cfg(steps=0, eval_every=0), seed=0)
    a, b = (torch.load(tmp_path / d / "model.pt", weights_only=True) for d in ("a", "b"))
    assert all(torch.equal(a["state_dict"][k], b["state_dict"][k]) for k in a["state_dict"])
    assert any(not torch.equal(a["D"][k], b["D"][k]) for k in a["D"] if a["D"][k].is_floating_point())
    sizes = {**TINY_SIZES["aot"], "lr_d": 0.0}
    train("aot", shard_dir, tmp_path / "c", cfg=tiny_cfg(steps=2, eval_every=0, aot=sizes), seed=0)
    c = torch.load(tmp_path / "c" / "model.pt", weights_only=True)
    params = dict(build("aot", **TINY_SIZES["aot"])[1].named_parameters())  # not spectral-norm buffers
    assert params and all(torch.equal(c["D"][k], b["D"][k]) for k in params)
    assert any(not torch.equal(c["state_dict"][k], b["state_dict"][k]) for k in c["state_dict"]
               if c["state_dict"][k].is_floating_point())


def test_validation_warns_when_the_generator_output_is_constant(shard_dir, capsys):
    from srcurvann.inpaint.train import evaluate_l1

    class Saturated(torch.nn.Module):        # a tanh head stuck at +-1: the same image always
        def forward(self, x):
            return torch.ones_like(x[:, :3])

    evaluate_l1(Saturated(), shard_dir, torch.device("cpu"), batches=1, batch_size=4, step=3)
    assert "same image for every validation input" in capsys.readouterr().err
    class Echo(torch.nn.Module):             # returns the masked input: depends on the input
        def forward(self, x):
            return x[:, :3]

    evaluate_l1(Echo(), shard_dir, torch.device("cpu"), batches=1, batch_size=4, step=3)
    assert "same image" not in capsys.readouterr().err


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _ddp_worker(rank, world, port, shards, out, arch):
    os.environ.update(WORLD_SIZE=str(world), RANK=str(rank), LOCAL_RANK=str(rank),
                      MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port))
    import torch.distributed as dist

    keep = {}
    s = train(arch, shards, out, cfg=tiny_cfg(steps=2, eval_every=2, eval_batches=2), seed=0,
              log_dir=os.path.join(out, "logs"), keep=keep)
    torch.save(s, os.path.join(out, "..", f"summary{rank}.pt"))
    torch.save(keep["G"], os.path.join(out, "..", f"w{rank}.pt"))
    dist.destroy_process_group()


@pytest.mark.parametrize("arch", ["lama"])      # a generator and a discriminator under DDP
def test_ddp_with_two_cpu_processes_keeps_ranks_identical(shard_dir, tmp_path, arch):
    """gloo DDP on CPU: both ranks step together, end with the same weights (each rank's own
    generator compared directly), report one reduced validation figure, and only rank 0 writes
    files."""
    import torch.multiprocessing as mp

    out = tmp_path / "run"
    out.mkdir()
    mp.spawn(_ddp_worker, args=(2, _free_port(), str(shard_dir), str(out), arch), nprocs=2,
             join=True)
    s0 = torch.load(tmp_path / "summary0.pt", weights_only=True)
    s1 = torch.load(tmp_path / "summary1.pt", weights_only=True)
    assert s0["world"] == s1["world"] == 2 and s0["step"] == s1["step"] == 2
    assert s0["val_l1_hole"] == s1["val_l1_hole"]            # reduced across ranks: one figure
    a = torch.load(tmp_path / "w0.pt", weights_only=True)
    b = torch.load(tmp_path / "w1.pt", weights_only=True)
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert sorted(p.name for p in out.iterdir()) == ["checkpoint.pt", "logs", "model.pt",
                                                     "summary.json"]
    ck = torch.load(out / "checkpoint.pt", weights_only=True)
    m = _state(out / "model.pt")
    assert all(torch.equal(m[k], ck["G"][k]) for k in m)


def test_image_evaluation_ranks_the_truth_first(shard_dir, tmp_path):
    samples = load_test_samples(shard_dir)
    assert samples and all(s["mask"].any() for s in samples)

    class Oracle:
        def __call__(self, images, masks, valid):
            return np.stack([s["curv"] for s in samples[: len(images)]])

    res = evaluate_methods(samples[:4], {"truth": Oracle(), "biharmonic": get_inpainter("biharmonic")})
    assert res["truth"]["l1_hole"] == 0 and res["truth"]["curv_mae_hole"] == 0
    assert res["truth"]["ssim"] == pytest.approx(1.0)
    assert res["biharmonic"]["l1_hole"] > 0
    assert res["biharmonic"]["fid"].startswith("not computed")


@pytest.mark.parametrize("name", ["biharmonic", "telea", "ns"])
def test_classical_inpainters_work_on_t_and_stay_on_the_colormap(name):
    """Inpainting the decoded scalar never leaves the rainbow curve (blending red and blue in RGB
    gives purple, which decodes to curvature that was never there) and recovers a linear ramp."""
    from srcurvann.images.colormap import RAINBOW, color_to_t
    from srcurvann.images.colormap import t_to_color as t_to_rgb

    n = 48
    t = np.tile(np.linspace(0.05, 0.95, n), (n, 1))            # blue to red across the image
    hole = np.zeros((n, n), bool)
    hole[16:32, 12:36] = True
    valid = np.ones((n, n), bool)
    inp = get_inpainter(name)
    out_t = inp.complete_t(t, hole, valid)
    assert np.array_equal(out_t[~hole], t[~hole])
    tol = {"biharmonic": 0.01, "telea": 0.12, "ns": 0.1}[name]     # OpenCV's are first order
    assert np.abs(out_t - t)[hole].max() < tol
    rgb = inp(t_to_rgb(t).astype(np.uint8), hole, valid)
    on_curve = (rgb.reshape(-1, 1, 3) == RAINBOW[None]).all(-1).any(-1)
    assert on_curve.all()
    assert np.abs(color_to_t(rgb) - t)[hole].max() < tol + 2 / 255


def test_identity_inpainter_returns_its_input():
    rng = np.random.default_rng(0)
    img = rng.integers(0, 256, (2, 16, 16, 3), dtype=np.uint8)
    hole = rng.random((2, 16, 16)) < 0.3
    inp = get_inpainter("identity")
    assert np.array_equal(inp(img, hole, np.ones_like(hole)), img)
    t = rng.random((16, 16))
    assert np.array_equal(inp.complete_t(t, hole[0], np.ones_like(hole[0])), t)


@pytest.mark.parametrize("size", [64, 60])
def test_curvunet_starts_as_the_identity_and_learns_a_residual(size):
    """The scalar prior reads [t, mask, valid] and returns t + residual; its head starts at zero,
    so the untrained network is the identity source; a few steps fit a constant correction."""
    from srcurvann.inpaint.nets import generator_input

    torch.manual_seed(0)
    G, D, scheme, _ = build("curvunet", **TINY_SIZES["curvunet"])
    assert D is None and scheme is None and ARCHS["curvunet"].encoding == "scalar"
    t = torch.rand(2, 1, size, size)
    m = (torch.rand(2, 1, size, size) > 0.7).float()
    v = torch.ones_like(m)
    x = generator_input("scalar", t, m, v)
    assert x.shape == (2, 3, size, size)
    assert torch.equal(G(x), t)
    opt = torch.optim.Adam(G.parameters(), lr=3e-3)
    for _ in range(40):
        loss = (m * (G(x) - (t + 0.1))).abs().sum() / m.sum()
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert float(loss.detach()) < 0.05


def test_scalar_inpainter_completes_t_and_rgb(tmp_path):
    G, _, _, gkw = build("curvunet", **TINY_SIZES["curvunet"])
    torch.save({"arch": "curvunet", "generator": gkw, "state_dict": G.state_dict(), "step": 0},
               tmp_path / "model.pt")
    inp = get_inpainter("curvunet", checkpoint=tmp_path / "model.pt")
    assert inp.scalar
    rng = np.random.default_rng(0)
    t = rng.random((2, 32, 32))
    hole = rng.random((2, 32, 32)) < 0.3
    valid = np.ones_like(hole)
    out = inp.complete_t(t, hole, valid)                 # untrained: the identity, to float32
    assert out.shape == t.shape and np.abs(out - t).max() < 1e-6
    img, mask, valid = smooth_case(32)
    rgb = inp(img, mask, valid)
    assert (rgb[~mask] == img[~mask]).all() and np.abs(rgb.astype(int) - img).max() <= 2


def _smooth_curvature_sample(size=64, seed=0):
    """A rainbow image of a smooth t field (two Gaussian bumps on a tilt) and a disk hole."""
    from srcurvann.images.colormap import t_to_color

    yy, xx = np.mgrid[0:size, 0:size] / (size - 1)
    t = 0.5 + 0.2 * (xx - 0.5) + 0.25 * np.exp(-((xx - 0.3) ** 2 + (yy - 0.4) ** 2) / 0.02) \
        - 0.2 * np.exp(-((xx - 0.7) ** 2 + (yy - 0.6) ** 2) / 0.03)
    img = t_to_color(t).astype(np.float32) / 255.0         # the LUT is uint8
    mask = ((xx - 0.5) ** 2 + (yy - 0.5) ** 2) < 0.15 ** 2
    return img, mask


@pytest.mark.parametrize("arch", ["lama", "aot", "comodgan", "crfill", "tfill"])
def test_shipped_weights_load_fit_params_and_beat_their_untrained_init(arch):
    """The weights `train.ARCH.init_from` names exist, are at most 20 MB, load with
    weights_only into the params' sizes (G and D, strict), return finite images in [0, 1] that
    depend on the input (no saturated head), and fill a smooth curvature image's hole better than
    the same network at its random initialization. CR-Fill is exempt from the last: its shipped
    weights fill holes with a nearly uniform color (see crfill.md), which on this smooth
    synthetic image loses to an untrained net's gray."""
    from srcurvann.core.config import load_params
    from srcurvann.inpaint.factory import load_model
    from srcurvann.inpaint.modelfile import load_state

    cfg = load_params(REPO / "params.yaml", [])
    path = REPO / getattr(cfg.train, arch).init_from
    assert path.is_file() and path.stat().st_size <= 20 * 2 ** 20, path
    ck = torch.load(path, weights_only=True)
    sizes = getattr(cfg.train, arch)
    G, D, _, gkw = build(arch, dict(sizes.generator), dict(sizes.discriminator))
    assert ck["arch"] == arch and ck["generator"] == gkw
    load_state(G, ck["state_dict"], path, "generator")
    load_state(D, ck["D"], path, "discriminator")
    img, mask = _smooth_curvature_sample()
    x = torch.from_numpy(img).permute(2, 0, 1)[None]
    m = torch.from_numpy(mask.astype(np.float32))[None, None]
    G.eval()
    shifted = [np.roll(img, k * 9, axis=(0, 1)) for k in range(4)]
    xs = torch.from_numpy(np.stack(shifted)).permute(0, 3, 1, 2)
    ms = torch.from_numpy(mask.astype(np.float32))[None, None].expand(4, 1, -1, -1)
    with torch.no_grad():
        outs = G(torch.cat([xs * (1 - ms), ms], 1))
    assert torch.isfinite(outs).all() and outs.min() >= 0 and outs.max() <= 1
    assert float(outs.std(0).mean()) > 1e-3              # the training loop's collapse threshold
    assert load_model(path, expect_arch=arch).name == arch   # the inference loader too
    if arch == "crfill":
        return
    errs = []
    for net in (G, build(arch, dict(sizes.generator), dict(sizes.discriminator))[0]):
        net.eval()
        with torch.no_grad():
            out = net(torch.cat([x * (1 - m), m], 1))
        errs.append(float((out - x).abs().mean(1)[0][torch.from_numpy(mask)].mean()))
    assert errs[0] < errs[1], errs


def test_cosine_schedule_decays_to_its_floor_after_a_warm_up():
    from srcurvann.inpaint.train import lr_factor

    kw = dict(steps=100, schedule="cosine", warmup=10, floor=0.01)
    assert lr_factor(0, **kw) == pytest.approx(0.1) and lr_factor(9, **kw) == pytest.approx(1.0)
    assert lr_factor(10, **kw) == pytest.approx(1.0)
    assert lr_factor(55, **kw) == pytest.approx(0.505)            # half way down
    assert lr_factor(100, **kw) == pytest.approx(0.01) and lr_factor(500, **kw) == pytest.approx(0.01)
    f = [lr_factor(t, **kw) for t in range(10, 101)]
    assert all(a >= b for a, b in zip(f, f[1:]))
    assert lr_factor(50, steps=100, schedule="constant", warmup=0, floor=0.0) == 1.0
    with pytest.raises(ValueError, match="unknown train.schedule"):
        lr_factor(0, steps=1, schedule="step", warmup=0, floor=0.0)


def test_ema_weights_are_shipped_snapshots_written_and_resume_is_exact(shard_dir, tmp_path):
    cfg = tiny_cfg(steps=6, ckpt_every=3, schedule="cosine", lr_min=1e-5, warmup=1, ema=0.9,
                   snapshot_every=2)
    train("lama", shard_dir, tmp_path / "a", cfg=cfg, seed=3)
    snaps = sorted(p.name for p in (tmp_path / "a" / "snapshots").iterdir())
    assert snaps == ["step-000002.pt", "step-000004.pt", "step-000006.pt"]
    ck = torch.load(tmp_path / "a" / "checkpoint.pt", weights_only=True)
    shipped = _state(tmp_path / "a" / "model.pt")
    assert all(torch.equal(shipped[k], v) for k, v in ck["ema"].items())       # the EMA ships
    assert any(not torch.equal(shipped[k], ck["G"][k]) for k in shipped)      # not the raw G
    assert all(torch.equal(shipped[k], v) for k, v in
               _state(tmp_path / "a" / "snapshots" / "step-000006.pt").items())
    train("lama", shard_dir, tmp_path / "b", cfg=cfg, seed=3, stop_after=3)
    train("lama", shard_dir, tmp_path / "b", cfg=cfg, seed=3)
    b = _state(tmp_path / "b" / "model.pt")
    assert all(torch.equal(shipped[k], b[k]) for k in shipped)


def test_ensemble_means_its_members_and_its_gate_falls_back_to_the_identity(tmp_path):
    from srcurvann.inpaint.ensemble import Ensemble
    from srcurvann.inpaint.factory import load_ensemble, load_model
    from srcurvann.inpaint.modelfile import pack

    torch.manual_seed(0)
    paths = []
    for seed in (0, 1):
        torch.manual_seed(seed)
        G, _, _, gkw = build("curvunet", {"ch": 4, "max_ch": 8, "levels": 2})
        torch.nn.init.normal_(G.head.weight, std=0.5)          # a net that changes its input
        p = tmp_path / f"m{seed}.pt"
        torch.save({"arch": "curvunet", "generator": gkw, "state_dict": G.state_dict()}, p)
        paths.append(p)
    rng = np.random.default_rng(0)
    t = rng.random((2, 32, 32))
    hole = np.zeros((2, 32, 32), bool)
    hole[:, 8:20, 8:20] = True
    valid = np.ones_like(hole)
    a, b = (load_model(p).complete_t(t, hole, valid) for p in paths)
    same = Ensemble([load_model(paths[0])] * 2, gate=(0.5, 1.0))
    assert np.allclose(same.complete_t(t, hole, valid), a)               # agreement: kept
    assert all(x["weight"] == 1.0 and x["agreement"] == 0.0 for x in same.last)
    mean = load_ensemble(paths).complete_t(t, hole, valid)
    assert np.allclose(mean, (a + b) / 2)
    strict = load_ensemble(paths, gate=(1e-6, 2e-6))                   # any spread: identity
    assert np.allclose(strict.complete_t(t, hole, valid), t)
    assert all(x["weight"] == 0.0 and x["agreement"] > 0 for x in strict.last)
    pack(paths, tmp_path / "ens.pt", gate=(1e-6, 2e-6))
    loaded = get_inpainter("curvunet", checkpoint=tmp_path / "ens.pt")
    assert isinstance(loaded, Ensemble) and loaded.gate == (1e-6, 2e-6)
    assert np.allclose(loaded.complete_t(t, hole, valid), t)
    # a gain scales the correction inside the hole; the known pixels stay the input's
    pack(paths, tmp_path / "ens2.pt", gain=2.0)
    amp = get_inpainter("curvunet", checkpoint=tmp_path / "ens2.pt")
    assert amp.gain == 2.0 and amp.gate is None
    got = amp.complete_t(t, hole, valid)
    assert np.allclose(got[hole], (t + 2.0 * ((a + b) / 2 - t))[hole])
    assert np.array_equal(got[~hole], t[~hole])
    with pytest.raises(ValueError, match="gain"):
        load_ensemble(paths, gain=0.0)


def test_self_check_gate_keeps_a_correction_above_the_nets_noise_on_the_known_ring():
    from srcurvann.inpaint.base import Inpainter
    from srcurvann.inpaint.ensemble import Ensemble

    class Fixed(Inpainter):                     # returns t + bump in the hole, + noise outside
        scalar, name = True, "fixed"

        def __init__(self, bump, noise):
            self.bump, self.noise = bump, noise

        def _fill_t(self, t, hole, valid):
            return t + np.where(hole, self.bump, self.noise)

    t = np.full((1, 32, 32), 0.5)
    hole = np.zeros((1, 32, 32), bool)
    hole[:, 10:20, 10:20] = True
    valid = np.ones_like(hole)
    sure = Ensemble([Fixed(0.1, 0.001)], gate=(0.1, 0.2), check="self")      # r = 0.01
    assert np.allclose(sure.complete_t(t, hole, valid)[hole], 0.6)
    assert sure.last == [{"noise": 0.01, "weight": 1.0}]
    unsure = Ensemble([Fixed(0.01, 0.003)], gate=(0.1, 0.2), check="self")   # r = 0.3
    assert np.allclose(unsure.complete_t(t, hole, valid), t)                 # the identity
    half = Ensemble([Fixed(0.02, 0.003)], gate=(0.1, 0.2), check="self")     # r = 0.15
    assert np.allclose(half.complete_t(t, hole, valid)[hole], 0.51)
    with pytest.raises(ValueError, match="two members"):
        Ensemble([Fixed(0.1, 0.0)], gate=(0.1, 0.2))
    with pytest.raises(ValueError, match="unknown ensemble check"):
        Ensemble([Fixed(0.1, 0.0)], check="tta")


def test_unpack_inverts_pack_so_a_member_can_be_swapped(tmp_path):
    """``unpack`` writes every member as its own model file; packing them again with the file's
    routing gives the same members, each loads as a plain model, and ``replace_members``
    replaces the large-hole member only."""
    from srcurvann.inpaint.modelfile import pack, replace_members, unpack

    paths = []
    for seed in (0, 1, 2):
        torch.manual_seed(seed)
        G, _, _, gkw = build("curvunet", {"ch": 4, "max_ch": 8, "levels": 2})
        p = tmp_path / f"m{seed}.pt"
        torch.save({"arch": "curvunet", "generator": gkw, "state_dict": G.state_dict()}, p)
        paths.append(p)
    pack([paths[0]], tmp_path / "r.pt", small=paths[1:], small_edges=30, small_diameter=0.05)
    got = unpack(tmp_path / "r.pt", tmp_path / "out")
    assert len(got["members"]) == 1 and len(got["small"]) == 2
    assert got["small_edges"] == 30 and got["small_diameter"] == 0.05
    for a, b in zip(paths, [*got["members"], *got["small"]]):
        sa, sb = (torch.load(x, weights_only=True)["state_dict"] for x in (a, b))
        assert sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)
        assert get_inpainter("curvunet", checkpoint=b) is not None
    pack(got["members"], tmp_path / "r2.pt", small=got["small"], small_edges=30,
         small_diameter=0.05)
    a, b = (torch.load(tmp_path / f, weights_only=True) for f in ("r.pt", "r2.pt"))
    assert all(torch.equal(a["small"]["members"][i][k], b["small"]["members"][i][k])
               for i in range(2) for k in a["small"]["members"][i])
    with pytest.raises(ValueError, match="not an ensemble file"):
        unpack(paths[0], tmp_path / "x")
    replace_members(tmp_path / "r.pt", [paths[2]], tmp_path / "r3.pt")
    c = torch.load(tmp_path / "r3.pt", weights_only=True)
    new = torch.load(paths[2], weights_only=True)["state_dict"]
    assert all(torch.equal(c["state_dict"][k], new[k]) for k in new)
    kept, was = c["small"]["members"][1], a["small"]["members"][1]
    assert c["small_edges"] == 30 and all(torch.equal(kept[k], was[k]) for k in was)


def test_an_ensemble_file_routes_small_holes_to_its_small_members(tmp_path):
    from types import SimpleNamespace

    from srcurvann.inpaint.ensemble import Ensemble
    from srcurvann.inpaint.factory import load_model
    from srcurvann.inpaint.modelfile import pack
    from srcurvann.roi.source import ImageInpainting

    paths = []
    for seed in (0, 1):
        torch.manual_seed(seed)
        G, _, _, gkw = build("curvunet", {"ch": 4, "max_ch": 8, "levels": 2})
        torch.nn.init.normal_(G.head.weight, std=0.5)
        p = tmp_path / f"m{seed}.pt"
        torch.save({"arch": "curvunet", "generator": gkw, "state_dict": G.state_dict()}, p)
        paths.append(p)
    pack([paths[0]], tmp_path / "r.pt", small=[paths[1]], small_edges=40, small_diameter=0.1,
         small_gain=1.5)
    r = get_inpainter("curvunet", checkpoint=tmp_path / "r.pt")
    assert isinstance(r, Ensemble) and r.small_edges == 40 and r.small.gain == 1.5
    assert r.small_diameter == 0.1
    assert r.for_hole(40, 0.5) is r.small and r.for_hole(41, 0.5) is r
    assert r.for_hole(400, 0.1) is r.small and r.for_hole(41) is r       # small on the surface
    rng = np.random.default_rng(0)
    t = rng.random((32, 32))
    hole = np.zeros((32, 32), bool)
    hole[8:20, 8:20] = True
    valid = np.ones_like(hole)
    big, small = (load_model(p).complete_t(t, hole, valid) for p in paths)
    src = ImageInpainting(r)
    for edges, diameter, want in ((30, 0.5, t + 1.5 * (small - t)), (200, 0.5, big),
                                  (200, 0.08, t + 1.5 * (small - t))):
        a = np.linspace(0, 2 * np.pi, edges, endpoint=False)      # the boundary, a circle
        ring = np.c_[np.cos(a), np.sin(a), 0 * a] * diameter / 2
        img = SimpleNamespace(t=t, mask=hole, valid=valid, rgb=None,
                              roi=SimpleNamespace(loops=[np.arange(edges)], V=ring,
                                                  ring=np.arange(edges)))
        assert np.allclose(src(img)[hole], want[hole])


def test_a_model_file_carries_its_render_contract_and_a_repair_refuses_another(tmp_path, capsys):
    """The train stage records how its images were rendered; a repair whose settings render
    otherwise is an error naming the file and each key (the CLI's before anything is written);
    packing keeps the contract and refuses members that disagree."""
    import dataclasses

    from srcurvann.cli import main as cli_main
    from srcurvann.inpaint.base import shipped_model
    from srcurvann.inpaint.factory import load_model
    from srcurvann.inpaint.modelfile import pack, read, render_contract, unpack, with_render
    from srcurvann.repair.core import repair_mesh
    from srcurvann.roi.source import ImageInpainting
    from conftest import icosphere, settings

    ship = load_model(shipped_model("curvunet"))
    assert ship.render == {"image_size": 128, "margin": 4, "param": "harmonic",
                           "transform": "arctan", "scale": 8.0}
    V, F = icosphere(3)
    keep = V[F].mean(1)[:, 2] < 0.8
    src = ImageInpainting(ship)
    with pytest.raises(ValueError, match=r"curvunet.pt.*patches.image_size=64 \(the model's: 128\)"):
        repair_mesh(V, F[keep], src, settings(image_size=64))
    ok = dataclasses.replace(settings(), probe=0)
    assert repair_mesh(V, F[keep], src, ok).holes                    # the params' 128: fine
    # the command: exit 2, the key and the file named, nothing written
    from srcurvann.mesh.io import save_mesh

    save_mesh(tmp_path / "in.ply", V, F[keep])
    rc = cli_main(["repair", str(tmp_path / "in.ply"), "-o", str(tmp_path / "out.ply"),
                   "--set", "curvature.scale=4.0"])
    err = capsys.readouterr().err
    assert rc == 2 and "curvature.scale=4.0 (the model's: 8.0)" in err and "curvunet.pt" in err
    assert not (tmp_path / "out.ply").exists()
    # packing and unpacking keep it; members that disagree are refused
    torch.manual_seed(0)
    G, _, _, gkw = build("curvunet", {"ch": 4, "max_ch": 8, "levels": 2})
    base = {"arch": "curvunet", "generator": gkw, "state_dict": G.state_dict()}
    torch.save(base, tmp_path / "a.pt")
    with_render(tmp_path / "a.pt", ship.render, tmp_path / "a128.pt")
    with_render(tmp_path / "a.pt", {**ship.render, "image_size": 64}, tmp_path / "a64.pt")
    pack([tmp_path / "a128.pt"], tmp_path / "e.pt", small=[tmp_path / "a128.pt"], small_edges=9)
    assert render_contract(read(tmp_path / "e.pt")) == ship.render
    assert load_model(tmp_path / "e.pt").small.render == ship.render
    got = unpack(tmp_path / "e.pt", tmp_path / "u")
    assert render_contract(read(got["small"][0])) == ship.render
    with pytest.raises(ValueError, match="render contract"):
        pack([tmp_path / "a128.pt"], tmp_path / "x.pt", small=[tmp_path / "a64.pt"])
    assert load_model(tmp_path / "a.pt").render is None               # an old file: not checked


def test_the_train_stage_records_the_render_contract(tmp_path, shard_dir):
    from srcurvann.inpaint.modelfile import read, render_contract

    r = {"image_size": 48, "margin": 3, "param": "harmonic", "transform": "arctan", "scale": 8.0}
    train("curvunet", shard_dir, tmp_path / "m", cfg=tiny_cfg(steps=2, eval_every=0, snapshot_every=1),
          seed=0, render=r)
    assert render_contract(read(tmp_path / "m" / "model.pt")) == r
    assert render_contract(read(tmp_path / "m" / "snapshots" / "step-000001.pt")) == r

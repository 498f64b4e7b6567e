"""Training (or fine-tuning) one inpainting architecture on the shard set.

One loop for every architecture: per step, one discriminator update then one generator update
on a batch of (curvature image, hole mask, validity) from :class:`srcurvann.data.ShardDataset`
(the augment stage's patch shards, or the roi_pairs stage's repair-time pairs, whose input is the
repair's rendering and whose target is the oracle's; each read in the architecture's encoding).
Architectures without a discriminator (the scalar CurvUNet) take the generator update alone.

Generator loss: ``l1_hole * L1(hole) + l1_known * L1(known)`` (inside the patch; outside pixels
are background and are never inpainted), plus ``adv`` times the adversarial term, plus for
``ns_r1`` ``fm`` times feature matching, plus ``aux`` times the same L1 on each extra image a
two-stage generator returns in training (coarse results, CR-Fill's auxiliary reconstruction),
plus ``perceptual`` times a VGG-19 perceptual loss when
``perceptual_weights`` names a weights file (nothing is downloaded; without it the term is off and
the log says so). Discriminators see full images; the generated image is the composite.
With ``nll`` > 0 (a CurvUNet with a scale head, ``generator.scale: true``), plus ``nll`` times the
Laplace negative log-likelihood of the truth in the hole under the predicted scale
(:func:`~srcurvann.inpaint.nets.common.laplace_nll`); ``scale_only`` trains the scale head alone,
every other weight frozen at its ``init_from`` value, so the prediction stays that file's bit for
bit and the head learns how wrong that very network is (an init file without the head loads, the
head starting fresh).

Devices: CUDA with AMP (float16 autocast and a GradScaler) when available, CPU otherwise. Under
``torchrun`` (``WORLD_SIZE`` > 1) the models are wrapped in DDP (NCCL on CUDA, gloo on CPU), each
rank reads its own part of the stream, rank 0 writes checkpoints and logs.

Schedule and averaging: ``schedule: cosine`` decays both learning rates from their values to
``lr_min`` (times the ratio of the two) over ``steps``, after ``warmup`` linear steps; it is a
function of the step, so a resumed run follows the same curve. ``ema`` > 0 keeps an exponential
moving average of the generator's weights (decay ``min(ema, (1 + t) / (10 + t))``, the usual
warm-up), which validation, snapshots and ``model.pt`` use: the averaged weights are what is
evaluated and shipped. ``snapshot_every`` writes ``OUT/snapshots/step-NNNNNN.pt`` model files
along the run, for a learning curve and for choosing a checkpoint on a validation split
(:mod:`srcurvann.repair.ratios`). Per architecture, ``train.ARCH.{schedule, lr_min, warmup,
ema}`` win over the section's values.

Objectives: with ``objective`` (an :class:`Objective`, chosen by ``train.objective`` and built
by the caller, which may sit above this layer: the fitted fairing loss of
:mod:`srcurvann.prior.fairing` needs the repair's fairing), the objective supplies the data
(``batch(step, size)``, a function of the step, so a resumed run draws the same batches), the loss
and the validation; the loop keeps its optimizer, schedule, EMA, resume, fingerprint (the
objective's data digest replaces the shards'), snapshots and dvclive logging. Only architectures
without a discriminator take one.

History: every model file records ``"history"``, the runs that made its weights, oldest first
(the ``init_from`` file's history, then this run: ``{"steps", "objective", "data", "config"}``),
so a member fine-tuned 600 steps from a 4,000-step run says both, and ``"step"`` stays this run's.

Checkpoints (``OUT/checkpoint.pt``, atomic): both networks, both optimizers, the scaler, the
EMA, the step, the data position (epoch, batch in epoch) and the RNG states, with a fingerprint of
the training config, of the training data (:func:`data_fingerprint`) and of the ``init_from``
weights' bytes (:func:`file_digest`). ``resume`` continues from it when the fingerprint matches;
a changed config, data or init file starts over from ``init_from``, saying so. The data stream is fast-forwarded to the saved position, so a resumed run reproduces an
uninterrupted one. ``init_from`` loads generator (and, when present, discriminator) weights with
strict keys before step 0: fine-tuning from a user's checkpoint. The model file
``OUT/model.pt`` holds the architecture name, both networks' kwargs and the final generator state
dict (what inference reads), plus the discriminator's (``D``), so that ``init_from`` a model file
fine-tunes a GAN with its critic instead of a random one (the shipped weights are such files).
"""
from __future__ import annotations

import hashlib
import json
import os
import random
import sys
import time
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
import torch
import torch.nn.functional as F

from srcurvann.core.atomic import write_json
from srcurvann.core.timings import write_timings
from srcurvann.data import ShardDataset, collate
from srcurvann.inpaint.modelfile import RENDER_KEYS, CheckpointError, load_state, save  # noqa: F401
from srcurvann.inpaint.nets import (ARCHS, MASK_CONDITIONED, arch_kwargs, build, generator_input,
                                    split_output)
from srcurvann.inpaint.nets.aot import gaussian_blur
from srcurvann.inpaint.nets.common import (
    VGGPerceptual,
    down_mask,
    feature_matching,
    laplace_nll,
    masked_l1,
    r1_penalty,
)


SCALE_PREFIX = "scale_"          # CurvUNet's scale head: the weights train.scale_only trains


@runtime_checkable
class Objective(Protocol):
    """A training objective with its own data, loss and validation (module notes)."""

    name: str

    def fingerprint(self) -> str:
        """A digest of the objective's data: a checkpoint resumes only on the same data."""

    def batch(self, step: int, size: int):
        """The training batch of step ``step`` (deterministic in the step)."""

    def loss(self, G, batch) -> tuple:
        """``(loss tensor, {name: float})`` of the generator on one batch."""

    def validate(self, G) -> dict:
        """``{name: float}`` on the objective's validation data; ``val_l1_hole`` among them."""


def fingerprint(cfg: dict) -> str:
    keep = {k: v for k, v in cfg.items()
            if k not in ("resume", "steps", "log_every", "eval_every", "eval_batches", "ckpt_every")}
    return hashlib.sha256(json.dumps(keep, sort_keys=True, default=str).encode()).hexdigest()[:16]


def file_digest(path) -> str:
    """A digest of one file's bytes: the ``init_from`` weights enter the checkpoint's fingerprint
    by content, so replacing the shipped file under the same name (a new release) trains again
    from it instead of resuming the run fine-tuned from the old one."""
    h = hashlib.sha256()
    _hash_bytes(h, path)
    return h.hexdigest()[:16]


def _hash_bytes(h, path) -> None:
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 22), b""):
            h.update(chunk)


def data_fingerprint(shards) -> str:
    """A digest of every file under ``shards`` (names and bytes): a checkpoint resumes only on
    the data it was trained on, so a ``dvc repro`` after the data changed trains again rather
    than returning the finished run of the old data (the stage's checkpoint persists)."""
    h = hashlib.sha256()
    root = Path(shards)
    for f in sorted(p for p in root.rglob("*") if p.is_file()):
        h.update(f.relative_to(root).as_posix().encode() + b"\0")
        _hash_bytes(h, f)
    return h.hexdigest()[:16]


def _unwrap(m):
    return m.module if hasattr(m, "module") else m


SCHEDULES = ("constant", "cosine")


def lr_factor(step: int, *, steps: int, schedule: str, warmup: int, floor: float) -> float:
    """The learning rate at optimizer step ``step`` (0-based) over its initial value:
    ``constant`` 1, ``cosine`` half a cosine from 1 to ``floor`` over ``steps``, both after a
    linear warm-up of ``warmup`` steps."""
    import math

    if schedule not in SCHEDULES:
        raise ValueError(f"unknown train.schedule '{schedule}' (expected one of {SCHEDULES})")
    if warmup and step < warmup:
        return (step + 1) / warmup
    if schedule == "constant":
        return 1.0
    span = max(steps - warmup, 1)
    x = min(max(step - warmup, 0) / span, 1.0)
    return floor + (1.0 - floor) * 0.5 * (1.0 + math.cos(math.pi * x))


class EMA:
    """Exponential moving average of a module's floating-point parameters and buffers."""

    def __init__(self, module, decay: float):
        self.decay = float(decay)
        self.shadow = {k: v.detach().clone() for k, v in module.state_dict().items()}

    @torch.no_grad()
    def update(self, module, step: int) -> None:
        d = min(self.decay, (1.0 + step) / (10.0 + step))
        for k, v in module.state_dict().items():
            if v.dtype.is_floating_point:
                self.shadow[k].mul_(d).add_(v.detach(), alpha=1.0 - d)
            else:
                self.shadow[k].copy_(v)

    def state_dict(self) -> dict:
        return {k: v.clone() for k, v in self.shadow.items()}

    def load_state_dict(self, state: dict) -> None:
        self.shadow = {k: v.clone() for k, v in state.items()}


def _dist():
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1:
        return 0, 1, False
    import torch.distributed as dist

    if not dist.is_initialized():
        dist.init_process_group("nccl" if torch.cuda.is_available() else "gloo")
    return dist.get_rank(), dist.get_world_size(), True


def _device(rank: int):
    if torch.cuda.is_available():
        dev = torch.device("cuda", rank % torch.cuda.device_count())
        torch.cuda.set_device(dev)
        return dev
    return torch.device("cpu")


class Batches:
    """Endless batches over epochs with a known position ``(epoch, index)``."""

    def __init__(self, dataset, batch_size, workers):
        self.ds, self.bs, self.workers = dataset, batch_size, workers
        self.epoch, self.index, self._it = 0, 0, None

    def _start(self):
        self.ds.set_epoch(self.epoch)
        # its own generator: starting an iterator draws a seed, which must not come from the
        # global RNG that sampling layers (Co-Mod-GAN's latents and noise) use, or a resumed run,
        # which starts one more iterator, would draw different latents
        dl = torch.utils.data.DataLoader(self.ds, batch_size=self.bs, num_workers=self.workers,
                                         collate_fn=collate, drop_last=True,
                                         persistent_workers=False,
                                         generator=torch.Generator().manual_seed(self.epoch))
        self._it = iter(dl)

    def seek(self, epoch: int, index: int):
        self.epoch, self.index = epoch, 0
        self._start()
        for _ in range(index):
            next(self._it)
            self.index += 1

    def __next__(self):
        if self._it is None:
            self._start()
        for _ in range(2):
            try:
                b = next(self._it)
                self.index += 1
                return b
            except StopIteration:
                self.epoch, self.index = self.epoch + 1, 0
                self._start()
        raise RuntimeError("the training split yields fewer samples than one batch")


def _rng_state():
    """RNG states as tensors and plain lists, so ``torch.load(weights_only=True)`` reads them."""
    kind, keys, pos, has_gauss, gauss = np.random.get_state()
    version, state, pgauss = random.getstate()
    return {"torch": torch.get_rng_state(),
            "numpy": [kind, torch.from_numpy(keys.astype(np.int64)), int(pos), int(has_gauss),
                      float(gauss)],
            "python": [version, list(state), pgauss],
            "cuda": torch.cuda.get_rng_state_all() if torch.cuda.is_available() else []}


def _set_rng_state(s):
    torch.set_rng_state(s["torch"])
    kind, keys, pos, has_gauss, gauss = s["numpy"]
    np.random.set_state((kind, keys.numpy().astype(np.uint32), pos, has_gauss, gauss))
    version, state, pgauss = s["python"]
    random.setstate((version, tuple(state), pgauss))
    if s["cuda"] and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(s["cuda"])


def _d_in(scheme, x, mask):
    """The discriminator's input: the images, with the mask stacked on for mask-conditioned
    schemes (``x`` may hold ``[real; fake]``, twice the mask's batch)."""
    if scheme not in MASK_CONDITIONED:
        return x
    return torch.cat([x, mask.repeat(x.shape[0] // mask.shape[0], 1, 1, 1)], 1)


def adversarial_losses(scheme, D, real, fake, mask, *, r1: float):
    """The discriminator's loss on one batch; ``fake`` is the composite; ``r1`` the weight of the
    R1 penalty in this step (0: none)."""
    # one discriminator call on [real; fake]: DDP expects one forward per backward
    n = real.shape[0]
    if scheme in ("ns_r1", "ns_r1_global"):
        real = real.detach().requires_grad_(r1 > 0)
        logits, feats = D(_d_in(scheme, torch.cat([real, fake.detach()]), mask))
        rl, fl = logits[:n], logits[n:]
        if scheme == "ns_r1":
            m = down_mask(mask, fl.shape[-2:])
            fake_term = (m * F.softplus(fl) + (1 - m) * F.softplus(-fl)).mean()
        else:
            fake_term = F.softplus(fl).mean()
        d_loss = F.softplus(-rl).mean() + fake_term
        if r1 > 0:
            d_loss = d_loss + r1 * r1_penalty(rl, real)
        return d_loss
    if scheme == "smgan":
        logits, feats = D(torch.cat([real.detach(), fake.detach()]))
        rl, fl = logits[:n], logits[n:]
        target = down_mask(gaussian_blur(mask, 2.0), fl.shape[-2:])
        d_loss = F.mse_loss(rl, torch.zeros_like(rl)) + F.mse_loss(fl, target)
        return d_loss
    if scheme == "hinge":
        logits, _ = D(_d_in(scheme, torch.cat([real.detach(), fake.detach()]), mask))
        return F.relu(1 - logits[:n]).mean() + F.relu(1 + logits[n:]).mean()
    raise ValueError(f"unknown adversarial scheme '{scheme}'")


def generator_adversarial(scheme, D, real, fake, mask):
    """``(adversarial, feature matching)`` terms of the generator loss."""
    n = real.shape[0]
    logits, feats = D(_d_in(scheme, torch.cat([real.detach(), fake]), mask))
    logits = logits[n:]
    real_feats = [f[:n].detach() for f in feats]
    feats = [f[n:] for f in feats]
    zero = torch.zeros((), device=fake.device)
    if scheme == "ns_r1":
        m = down_mask(mask, logits.shape[-2:])
        adv = (m * F.softplus(-logits)).sum() / m.sum().clamp_min(1.0)
        fm = feature_matching(feats, real_feats)
        return adv, fm
    if scheme == "ns_r1_global":
        return F.softplus(-logits).mean(), zero
    if scheme == "hinge":
        return -logits.mean(), zero
    target = down_mask(gaussian_blur(mask, 2.0), logits.shape[-2:])
    adv = (target * logits.pow(2)).sum() / target.sum().clamp_min(1e-6)
    return adv, zero


def train_step(G, D, scheme, img, mask, valid, *, optG, optD, scaler, weights, amp=False,
               perceptual=None, step: int = 0, r1_every: int = 1, inp=None,
               encoding: str = "rainbow") -> dict:
    """One discriminator update, then one generator update, on one batch; returns the losses.

    ``img`` is the target; ``inp`` what the generator is shown (default ``img``: patch shards,
    whose hole the rainbow input hides). ``scheme`` None: no discriminator, the L1 terms alone.
    ``r1_every`` > 1 is StyleGAN2's lazy regularization: the R1 penalty only every that many
    steps (counting from ``step`` 0), weighted up by the same factor."""
    w = weights
    r1 = w["r1"] * r1_every if step % r1_every == 0 else 0.0
    inp = img if inp is None else inp

    def ac():
        return torch.autocast("cuda", dtype=torch.float16) if amp else \
            torch.autocast("cpu", enabled=False)

    log_b = None
    with ac():
        if w.get("nll"):                 # the scale head's output beside the prediction
            pred, log_b = G(generator_input(encoding, inp, mask, valid), scale=True)
            extras = []
        else:
            pred, extras = split_output(G(generator_input(encoding, inp, mask, valid)))
    pred = pred.float()
    comp = pred * mask + img * (1 - mask)
    zero = torch.zeros((), device=img.device)
    d_loss = zero
    if scheme is not None:
        with ac():
            d_loss = adversarial_losses(scheme, D, img, comp, mask, r1=r1)
        optD.zero_grad(set_to_none=True)
        scaler.scale(d_loss).backward()
        scaler.step(optD)
    with ac():
        l1 = masked_l1(pred, img, mask, valid, hole=w["l1_hole"], known=w["l1_known"])
        adv, fm = (generator_adversarial(scheme, D, img, comp, mask) if scheme is not None
                   else (zero, zero))
        g_loss = l1 + w["adv"] * adv + w["fm"] * fm
        for extra in extras:                     # coarse stages, CR-Fill's auxiliary image
            g_loss = g_loss + w["aux"] * masked_l1(extra.float(), img, mask, valid,
                                                   hole=w["l1_hole"], known=w["l1_known"])
        if perceptual is not None:
            g_loss = g_loss + w["perceptual"] * perceptual(pred, img)
        nll = zero
        if log_b is not None:
            nll = laplace_nll(pred, log_b.float(), img, mask, valid)
            g_loss = g_loss + w["nll"] * nll
    optG.zero_grad(set_to_none=True)
    scaler.scale(g_loss).backward()
    scaler.step(optG)
    scaler.update()
    return {"g_loss": g_loss.item(), "d_loss": d_loss.item(), "l1": l1.item(), "adv": adv.item(),
            **({"nll": nll.item()} if w.get("nll") else {})}


def objective_step(G, objective: Objective, step: int, size: int, optG) -> tuple[dict, int]:
    """One generator update on ``objective``'s batch of step ``step``; returns the logged terms
    and the batch size. The gradient norm is clipped to the objective's ``clip`` when it sets
    one (> 0). A step whose loss or gradient is not finite is skipped (``skipped`` 1 in the
    terms): one NaN would otherwise make every weight NaN, and the file written at the end a
    network that predicts nothing."""
    batch = objective.batch(step, size)
    G.train()
    loss, terms = objective.loss(G, batch)
    optG.zero_grad(set_to_none=True)
    terms["skipped"] = 1
    if not torch.isfinite(loss):
        return {"g_loss": float(loss.item()), **terms}, len(batch)
    loss.backward()
    clip = float(getattr(objective, "clip", 0) or 0)
    norm = torch.nn.utils.clip_grad_norm_(G.parameters(), clip if clip > 0 else float("inf"))
    if clip > 0:
        terms["grad_norm"] = float(norm)
    if not torch.isfinite(norm):
        optG.zero_grad(set_to_none=True)
        return {"g_loss": float(loss.item()), **terms}, len(batch)
    terms["skipped"] = 0
    optG.step()
    return {"g_loss": float(loss.item()), **terms}, len(batch)


def finite_weights(module) -> bool:
    """Whether every floating-point parameter and buffer of ``module`` is finite."""
    return all(bool(torch.isfinite(t).all()) for t in (*module.parameters(), *module.buffers())
               if t.is_floating_point())


def train(arch: str, shards, out, *, cfg: dict, seed: int, log_dir=None, skip_corrupt: bool = False,
          stop_after: int | None = None, keep: dict | None = None,
          render: dict | None = None, objective: Objective | None = None,
          exclude=()) -> dict:
    """Train ``arch`` on ``shards``; write ``out/model.pt`` and ``out/checkpoint.pt``.

    Parameters
    ----------
    cfg : dict
        The ``train`` params section (see ``params.yaml``): ``steps``, ``batch_size``, ``lr``,
        ``betas``, loss weights, ``workers``, ``shuffle_buffer``, ``eval_every``,
        ``eval_batches``, ``ckpt_every``, ``init_from``, ``resume``, ``amp``, and under
        ``cfg[arch]`` the architecture's sizes and optional ``init_from``, ``lr`` and ``lr_d``,
        which win over the section-wide values.
    stop_after : int, optional
        Stop (after checkpointing) at this step without finishing: used by tests to simulate an
        interruption.
    keep : dict, optional
        Filled with this process's final generator state (``keep["G"]``, on every rank).
    render : dict, optional
        The render contract of the shards' images (:data:`srcurvann.inpaint.modelfile.RENDER_KEYS`),
        recorded in ``model.pt`` and the snapshots so that a repair can check it.
    objective : Objective, optional
        Train on this objective's data and loss instead of the shards' pixel losses (module
        notes); ``shards`` is then unused.
    exclude : collection of str, optional
        Models whose shards neither train nor validate (a cross-validation fold,
        :func:`srcurvann.data.fold_models`); part of the checkpoint's fingerprint.

    Returns
    -------
    summary : dict with the final step, losses, validation L1 and throughput.
    """
    rank, world, distributed = _dist()
    dev = _device(rank)
    out = Path(out)
    contract = {} if render is None else {"render": {k: render[k] for k in RENDER_KEYS}}
    sizes = dict(cfg.get(arch) or {})          # generator/discriminator sizes, init_from
    torch.manual_seed(seed)                  # the same initial weights on every rank
    G, D, scheme, gkw = build(arch, sizes.get("generator"), sizes.get("discriminator"))
    dkw = arch_kwargs(arch, sizes.get("generator"), sizes.get("discriminator"))[1]
    r1_every, encoding = ARCHS[arch].r1_every, ARCHS[arch].encoding
    torch.manual_seed(seed + 1000 * rank)
    np.random.seed((seed + 1000 * rank) % 2 ** 32)
    random.seed(seed + 1000 * rank)
    G.to(dev)
    if objective is not None and D is not None:
        raise CheckpointError(f"train {arch}: train.objective '{objective.name}' trains "
                              f"generators without a discriminator only")
    if D is None:                  # no adversarial term: an empty stand-in keeps one code path
        D = torch.nn.Module()
    D.to(dev)
    use_amp = bool(cfg["amp"]) and dev.type == "cuda"
    if dev.type == "cpu":
        # subnormal floats (tiny gradients and activations of a trained net) run the CPU's slow
        # path: flushing them to zero made a CurvUNet step 1.7x faster, deterministic either way
        torch.set_flush_denormal(True)
    lr, lr_d, schedule, lr_min, warmup, ema_decay = (
        sizes.get(k) if sizes.get(k) is not None else cfg.get(k, default) for k, default in
        (("lr", None), ("lr_d", None), ("schedule", "constant"), ("lr_min", 0.0),
         ("warmup", 0), ("ema", 0.0)))
    lr_factor(0, steps=cfg["steps"], schedule=schedule, warmup=warmup, floor=0.0)  # checks the name
    if cfg.get("scale_only"):      # calibrate a trained network: its own weights stay as loaded
        if not getattr(G, "has_scale", False) or not cfg["loss"].get("nll"):
            raise CheckpointError(f"train {arch}: train.scale_only needs a network with a scale "
                                  f"head (train.{arch}.generator.scale: true) and train.loss.nll > 0")
        for name, p in G.named_parameters():
            p.requires_grad_(name.startswith(SCALE_PREFIX))
    optG = torch.optim.Adam([p for p in G.parameters() if p.requires_grad], lr=lr,
                            betas=tuple(cfg["betas"]))
    optD = torch.optim.Adam(list(D.parameters()) or [torch.zeros(1, requires_grad=True)],
                            lr=lr_d, betas=tuple(cfg["betas"]))
    scaler = torch.amp.GradScaler("cuda", enabled=use_amp)
    perceptual = None
    if cfg.get("perceptual_weights"):
        perceptual = VGGPerceptual(cfg["perceptual_weights"]).to(dev)
    elif rank == 0 and cfg["loss"]["perceptual"] > 0:
        print(f"train {arch}: no train.perceptual_weights given, perceptual loss off",
              file=sys.stderr)
    init_from = sizes.get("init_from") or cfg.get("init_from")   # the architecture's own wins
    if init_from and not Path(init_from).is_file():
        raise CheckpointError(f"{init_from}: train.init_from (or train.{arch}.init_from) names "
                              f"no file")
    fp_data = data_fingerprint(shards) if objective is None else objective.fingerprint()
    exclude = sorted(set(exclude))
    fp = fingerprint(cfg | {"arch": arch, "seed": seed, "gkw": gkw, "data": fp_data,
                            "init": file_digest(init_from) if init_from else None}
                     | ({"exclude": exclude} if exclude else {}))
    ckpt_path = out / "checkpoint.pt"
    step, epoch, index = 0, 0, 0
    ema = None
    resumed = False
    if cfg["resume"] and ckpt_path.is_file():
        ck = torch.load(ckpt_path, map_location=dev, weights_only=True)
        if ck.get("fingerprint") != fp:
            if rank == 0:
                print(f"train {arch}: {ckpt_path} was made with another config, other data or "
                      f"other init_from weights; starting over", file=sys.stderr)
        else:
            resumed = True
            load_state(G, ck["G"], ckpt_path, "generator")
            load_state(D, ck["D"], ckpt_path, "discriminator")
            optG.load_state_dict(ck["optG"])
            optD.load_state_dict(ck["optD"])
            scaler.load_state_dict(ck["scaler"])
            step, epoch, index = ck["step"], ck["epoch"], ck["index"]
            if ck.get("ema") is not None:
                ema = EMA(G, ema_decay)
                ema.load_state_dict(ck["ema"])
            _set_rng_state(ck["rng"])
            if rank == 0:
                print(f"train {arch}: resumed from {ckpt_path} at step {step}", file=sys.stderr)
    if not resumed and init_from:      # a fresh run, or one whose checkpoint no longer fits
        src = Path(init_from)
        ck = torch.load(src, map_location=dev, weights_only=True)
        theirs = (ck.get("generator") or {}).get("output", "residual") if isinstance(ck, dict) \
            else "residual"
        if theirs != gkw.get("output", "residual"):   # same weights' shapes, another meaning
            raise CheckpointError(f"{src}: its network predicts '{theirs}' (generator.output), "
                                  f"train.{arch}.generator asks for "
                                  f"'{gkw.get('output', 'residual')}': set "
                                  f"train.{arch}.generator.output (and roi_pairs.target) to match")
        if "G" in ck or "state_dict" in ck:
            load_state(G, ck.get("G", ck.get("state_dict")), src, "generator",
                       optional=(SCALE_PREFIX,))
            if "D" in ck:
                load_state(D, ck["D"], src, "discriminator")
        else:
            load_state(G, ck, src, "generator")
        if rank == 0:
            print(f"train {arch}: initialized from {src}", file=sys.stderr)
    history = []
    if init_from:
        prior_run = torch.load(init_from, map_location="cpu", weights_only=True)
        h = prior_run.get("history") if isinstance(prior_run, dict) else None
        if isinstance(h, dict):                 # an ensemble file: its state_dict's member
            h = (h.get("members") or [None])[0]
        history = list(h or [])
        if not history and isinstance(prior_run, dict) and prior_run.get("step") is not None:
            history = [{"steps": int(prior_run["step"]), "objective": "unrecorded",
                        "data": "unrecorded", "config": "unrecorded",
                        "from": Path(init_from).name}]
    if ema_decay and ema is None:
        ema = EMA(G, ema_decay)                      # from the initial (or init_from) weights
    floor = lr_min / lr if lr else 0.0
    if distributed:
        from torch.nn.parallel import DistributedDataParallel as DDP

        ids = [dev.index] if dev.type == "cuda" else None
        G = DDP(G, device_ids=ids)
        if scheme is not None:
            D = DDP(D, device_ids=ids)

    if objective is None:
        ds = ShardDataset(shards, "train", shuffle_buffer=cfg["shuffle_buffer"], seed=seed,
                          skip_corrupt=skip_corrupt, encoding=encoding,
                          hole_set_weights=cfg.get("hole_set_weights"),
                          resolution_weights=cfg.get("resolution_weights"), exclude=exclude)
        if not len(ds):
            raise CheckpointError(f"train {arch}: {shards}: no training shard left after "
                                  f"excluding {len(exclude)} models")
        batches = Batches(ds, cfg["batch_size"], cfg["workers"])
        batches.seek(epoch, index)
    else:
        batches = None
    live = None
    if rank == 0 and log_dir is not None:
        from dvclive import Live

        live = Live(dir=str(log_dir), resume=step > 0, save_dvc_exp=False, dvcyaml=False)
    w = cfg["loss"]
    G.train()
    D.train()
    t0, seen, summary = time.perf_counter(), 0, {}
    def run_history(at: int) -> list:
        return [*history, {"steps": int(at), "objective": objective.name if objective else "pixels",
                           "data": fp_data, "config": fp}]

    def averaged():
        """The generator validation, snapshots and model.pt use: the EMA when there is one."""
        if ema is None:
            return _unwrap(G)
        avg = build(arch, sizes.get("generator"), sizes.get("discriminator"))[0].to(dev)
        avg.load_state_dict(ema.shadow)
        return avg

    while step < cfg["steps"]:
        f = lr_factor(step, steps=cfg["steps"], schedule=schedule, warmup=warmup, floor=floor)
        for opt, base in ((optG, lr), (optD, lr_d)):
            for group in opt.param_groups:
                group["lr"] = base * f
        if objective is None:
            b = next(batches)
            img, inp, mask, valid = (b[k].to(dev, non_blocking=True)
                                     for k in ("image", "input", "mask", "valid"))
            losses = train_step(G, D, scheme, img, mask, valid, optG=optG, optD=optD,
                                scaler=scaler, weights=w, amp=use_amp, perceptual=perceptual,
                                step=step, r1_every=r1_every, inp=inp, encoding=encoding)
            n_images = img.shape[0]
        else:
            losses, n_images = objective_step(G, objective, step, cfg["batch_size"], optG)
        if ema is not None:
            ema.update(_unwrap(G), step)
        step += 1
        seen += n_images * world
        summary = {"step": step, **losses, "lr": lr * f}
        if live is not None and (step % cfg["log_every"] == 0 or step == cfg["steps"]):
            for k, v in losses.items():
                live.log_metric(f"train/{k}", v)
            live.log_metric("train/lr", summary["lr"])
        if cfg["eval_every"] and (step % cfg["eval_every"] == 0 or step == cfg["steps"]):
            if objective is None:
                vals = {"val_l1_hole": evaluate_l1(averaged(), shards, dev, exclude=exclude,
                                                   batches=cfg["eval_batches"],
                                                   batch_size=cfg["batch_size"], live=live,
                                                   step=step, encoding=encoding)}
            else:
                vals = objective.validate(averaged())
            summary |= vals
            if live is not None:
                for k, v in vals.items():
                    live.log_metric(f"val/{k.removeprefix('val_')}", v)
            G.train()
        if live is not None and (step % cfg["log_every"] == 0 or step == cfg["steps"]):
            live.next_step()
        snap = cfg.get("snapshot_every") or 0
        if rank == 0 and snap and step % snap == 0:
            save(out / "snapshots" / f"step-{step:06d}.pt",
                  {"arch": arch, "generator": gkw, "state_dict": averaged().state_dict(),
                   "discriminator": dkw, "D": _unwrap(D).state_dict(), "step": step,
                   "history": run_history(step), **contract})
        if rank == 0 and (step % cfg["ckpt_every"] == 0 or step == cfg["steps"] or step == stop_after):
            save(ckpt_path, {"G": _unwrap(G).state_dict(), "D": _unwrap(D).state_dict(),
                              "optG": optG.state_dict(), "optD": optD.state_dict(),
                              "scaler": scaler.state_dict(), "step": step,
                              "epoch": batches.epoch if batches is not None else 0,
                              "index": batches.index if batches is not None else step, "rng": _rng_state(), "fingerprint": fp,
                              "arch": arch, "ema": ema.state_dict() if ema is not None else None})
        if stop_after is not None and step >= stop_after:
            break
    elapsed = time.perf_counter() - t0
    if distributed:
        # DDP keeps parameters equal but only broadcasts buffers (BatchNorm running statistics)
        # at the start of a forward, so after the last step each rank holds its own; give every
        # rank rank 0's, the model that is saved
        import torch.distributed as dist

        for m in (_unwrap(G), _unwrap(D)):
            for buf in m.buffers():
                dist.broadcast(buf.data, 0)
    finished_before = seen == 0 and (out / "summary.json").is_file() and \
        "step" in json.loads((out / "summary.json").read_text())
    if finished_before:           # resumed a finished run: keep that run's own record
        summary = json.loads((out / "summary.json").read_text())
    else:
        summary |= {"step": step, "world": world}
        speed = {"images_per_s": seen / max(elapsed, 1e-9), "seconds": elapsed, "device": str(dev),
                 "world": world, "images": seen}
    if rank == 0 and (stop_after is None or step >= cfg["steps"]):
        if not finite_weights(averaged()):
            raise FloatingPointError(f"{out}: the generator's weights are not finite at step "
                                     f"{step}; model.pt not written (the last finite snapshot "
                                     f"is under {out / 'snapshots'} when snapshots are on)")
        save(out / "model.pt", {"arch": arch, "generator": gkw, "state_dict": averaged().state_dict(),
                                 "discriminator": dkw, "D": _unwrap(D).state_dict(), "step": step,
                                 "history": run_history(step), **contract})
        if not finished_before:
            write_json(out / "summary.json", {k: (round(v, 6) if isinstance(v, float) else v)
                                              for k, v in summary.items()})
            write_timings(f"train-{arch}", speed)
    if not finished_before:
        summary |= speed
    if keep is not None:
        keep["G"] = {k: v.detach().cpu().clone() for k, v in _unwrap(G).state_dict().items()}
    if live is not None:
        live.end()
    if distributed:
        import torch.distributed as dist

        dist.barrier()
    return summary


@torch.no_grad()
def evaluate_l1(G, shards, dev, *, batches: int, batch_size: int, live=None, step: int = 0,
                encoding: str = "rainbow", exclude=()):
    """Mean hole-region L1 of the composite on the first ``batches`` validation batches (in the
    encoding's units: RGB / 255 or ``t``; NaN when they hold no hole pixel, an empty validation
    split); logs a few (input, prediction, truth) triptychs."""
    G.eval()
    ds = ShardDataset(shards, "val", encoding=encoding, exclude=exclude)
    dl = torch.utils.data.DataLoader(ds, batch_size=batch_size, collate_fn=collate)
    tot, n, spread = 0.0, 0.0, 0.0
    for i, b in enumerate(dl):
        if i >= batches:
            break
        img, inp, mask, valid = (b[k].to(dev) for k in ("image", "input", "mask", "valid"))
        pred = G(generator_input(encoding, inp, mask, valid)).float()
        hole = mask * valid
        tot += float((hole * (pred - img).abs()).sum() / img.shape[1])
        n += float(hole.sum())
        spread = max(spread, float(pred.std(0).mean()) if pred.shape[0] > 1 else 1.0)
        if i == 0 and live is not None:
            k = min(4, img.shape[0])
            comp = pred * mask + img * (1 - mask)
            rows = torch.cat([img * (1 - mask) + mask, comp, img], 3)[:k]    # (k,C,H,3W)
            rows = rows.expand(-1, 3, -1, -1)                                 # gray for t
            grid = torch.cat(list(rows), 1).permute(1, 2, 0).clamp(0, 1).cpu().numpy()
            live.log_image(f"val/step{step:06d}.png", (grid * 255).astype(np.uint8))
    if _dist_ready():                  # each rank read its own share: one figure for the run
        import torch.distributed as dist

        both = torch.tensor([tot, n], dtype=torch.float64, device=dev)
        dist.all_reduce(both)
        tot, n = float(both[0]), float(both[1])
    if n and spread < 1e-3:
        print(f"train: warning: at step {step} the generator returns the same image for every "
              f"validation input (a saturated output head?); a lower learning rate "
              f"(train.ARCH.lr, train.ARCH.lr_d) usually avoids this", file=sys.stderr)
    return tot / n if n else float("nan")


def _dist_ready() -> bool:
    import torch.distributed as dist

    return dist.is_available() and dist.is_initialized()

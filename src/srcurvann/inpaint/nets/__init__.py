"""The learned architectures: name -> (generator builder, discriminator builder, adversarial loss).

Each entry's defaults are small enough to train on 2 CPU cores; ``train.ARCH`` params override
them (the full sizes are in each module's notes). The adversarial schemes
(:func:`srcurvann.inpaint.train.adversarial_losses`):

- ``ns_r1`` (LaMa, TFill): non-saturating logistic loss, R1 penalty on real images, feature
  matching; the PatchGAN treats hole patches of generated images as fake and the rest as real.
- ``smgan`` (AOT-GAN): least squares toward the blurred mask (see :mod:`.aot`).
- ``ns_r1_global`` (Co-Mod-GAN): non-saturating logistic loss with R1 on one global logit of a
  discriminator that sees ``[image, mask]``.
- ``hinge`` (CR-Fill): SN-PatchGAN on ``[image, mask]`` with the hinge loss.

Generators map ``[masked image, mask]`` (B,4,H,W) to an image in [0, 1] (the paper's five, on
rainbow RGB); scalar ones (``encoding = "scalar"``: CurvUNet) map ``[t, mask, valid]`` (B,3,H,W)
to ``t``, with no discriminator (``adversarial = None``: L1 only). :func:`generator_input` builds
either input. Two-stage ones (CR-Fill, TFill) return ``(image, [extra images])`` in training
mode, each extra trained with the ``train.loss.aux``-weighted L1; every generator returns the
image alone in eval mode.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from srcurvann.inpaint.nets.aot import AOTGenerator
from srcurvann.inpaint.nets.common import PatchDiscriminator
from srcurvann.inpaint.nets.comodgan import CoModGenerator, ResidualDiscriminator
from srcurvann.inpaint.nets.crfill import CRFillGenerator
from srcurvann.inpaint.nets.curvunet import CurvUNet
from srcurvann.inpaint.nets.lama import LaMaGenerator
from srcurvann.inpaint.nets.tfill import TFillGenerator

MASK_CONDITIONED = ("ns_r1_global", "hinge")     # schemes whose discriminator sees the mask too


@dataclass(frozen=True)
class Arch:
    generator: Callable
    discriminator: Callable | None
    adversarial: str | None
    defaults: dict
    r1_every: int = 1            # lazy R1 (StyleGAN2 regularizes every 16 discriminator steps)
    encoding: str = "rainbow"    # rainbow: RGB images; scalar: the colormap parameter t
    channels_last: bool = False  # inference in NHWC memory (faster on CPU for these convs only)


ARCHS = {
    "lama": Arch(LaMaGenerator, lambda **kw: PatchDiscriminator(**kw), "ns_r1",
                 {"generator": {"ngf": 32, "n_down": 3, "n_blocks": 3},
                  "discriminator": {"ndf": 32, "n_layers": 3}}, channels_last=True),
    "aot": Arch(AOTGenerator, lambda **kw: PatchDiscriminator(spectral=True, **kw), "smgan",
                {"generator": {"dim": 128, "n_blocks": 4},
                 "discriminator": {"ndf": 32, "n_layers": 3}}, channels_last=True),
    "comodgan": Arch(CoModGenerator, lambda **kw: ResidualDiscriminator(in_ch=4, **kw),
                     "ns_r1_global",
                     {"generator": {"ngf": 16, "max_ch": 128, "n_down": 5, "latent": 128,
                                    "n_mapping": 2},
                      "discriminator": {"ndf": 16, "max_ch": 128, "n_down": 4}}, r1_every=16),
    "crfill": Arch(CRFillGenerator, lambda **kw: PatchDiscriminator(in_ch=4, spectral=True, **kw),
                   "hinge", {"generator": {"cnum": 16},
                             "discriminator": {"ndf": 32, "n_layers": 3}}, channels_last=True),
    "tfill": Arch(TFillGenerator, lambda **kw: PatchDiscriminator(**kw), "ns_r1",
                  {"generator": {"dim": 128, "n_layers": 4, "heads": 4, "patch": 8, "ngf": 16,
                                 "n_res": 2},
                   "discriminator": {"ndf": 32, "n_layers": 3}}),
    "curvunet": Arch(CurvUNet, None, None,
                     {"generator": {"ch": 16, "max_ch": 64, "levels": 4}, "discriminator": {}},
                     encoding="scalar", channels_last=True),
}


def arch_kwargs(name: str, generator: dict | None = None, discriminator: dict | None = None):
    """``(generator kwargs, discriminator kwargs)``: ``name``'s defaults with the overrides."""
    a = ARCHS[name]
    return (a.defaults["generator"] | dict(generator or {}),
            a.defaults["discriminator"] | dict(discriminator or {}))


def build(name: str, generator: dict | None = None, discriminator: dict | None = None):
    """``(G, D, adversarial scheme, generator kwargs)`` for architecture ``name``."""
    if name not in ARCHS:
        raise ValueError(f"unknown architecture '{name}' (expected one of {tuple(ARCHS)})")
    a = ARCHS[name]
    gkw, dkw = arch_kwargs(name, generator, discriminator)
    D = a.discriminator(**dkw) if a.discriminator is not None else None
    return a.generator(**gkw), D, a.adversarial, gkw


def generator_input(encoding: str, inp, mask, valid):
    """The generator's input tensor: ``[inp * (1 - mask), mask]`` for rainbow networks (the hole
    is hidden), ``[inp, mask, valid]`` for scalar ones (they see the fill's own curvature)."""
    import torch

    from srcurvann.inpaint.nets.common import net_input

    if encoding == "scalar":
        return torch.cat([inp, mask, valid], 1)
    return net_input(inp, mask)


def split_output(out):
    """``(image, [extra images])`` from a generator's output in either mode."""
    return (out[0], list(out[1])) if isinstance(out, tuple) else (out, [])

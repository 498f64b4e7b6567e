"""The learned architectures: name -> (generator builder, discriminator builder, adversarial loss).

Each entry's defaults are small enough to train on 2 CPU cores; ``train.ARCH`` params override
them (the full sizes are in each module's notes). The adversarial schemes:

- ``ns_r1`` (LaMa): non-saturating logistic loss, R1 penalty on real images, feature matching;
  the discriminator treats hole patches of generated images as fake and the rest as real.
- ``smgan`` (AOT-GAN): least squares toward the blurred mask (see :mod:`.aot`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from srcurvann.inpaint.nets.aot import AOTGenerator
from srcurvann.inpaint.nets.common import PatchDiscriminator
from srcurvann.inpaint.nets.lama import LaMaGenerator


@dataclass(frozen=True)
class Arch:
    generator: Callable
    discriminator: Callable
    adversarial: str
    defaults: dict


ARCHS = {
    "lama": Arch(LaMaGenerator, lambda **kw: PatchDiscriminator(**kw), "ns_r1",
                 {"generator": {"ngf": 32, "n_down": 3, "n_blocks": 3},
                  "discriminator": {"ndf": 32, "n_layers": 3}}),
    "aot": Arch(AOTGenerator, lambda **kw: PatchDiscriminator(spectral=True, **kw), "smgan",
                {"generator": {"dim": 128, "n_blocks": 4},
                 "discriminator": {"ndf": 32, "n_layers": 3}}),
}


def build(name: str, generator: dict | None = None, discriminator: dict | None = None):
    """``(G, D, adversarial scheme, generator kwargs)`` for architecture ``name``."""
    if name not in ARCHS:
        raise ValueError(f"unknown architecture '{name}' (expected one of {tuple(ARCHS)})")
    a = ARCHS[name]
    gkw = a.defaults["generator"] | dict(generator or {})
    dkw = a.defaults["discriminator"] | dict(discriminator or {})
    return a.generator(**gkw), a.discriminator(**dkw), a.adversarial, gkw

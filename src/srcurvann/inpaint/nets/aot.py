"""AOT-GAN (Zeng et al. 2022, "Aggregated contextual transformations for high-resolution image
inpainting"): an encoder-decoder whose middle is a stack of AOT blocks, trained against a
soft-mask-guided PatchGAN (SM-PatchGAN).

AOT block (reference ``AOTBlock``): the input goes through four 3x3 branches dilated by the rates
(1, 2, 4, 8), each with a quarter of the channels; the concatenation is fused by a 3x3 conv; a
gate ``g = sigmoid(layer_norm(conv(x)))`` mixes ``x * (1 - g) + fused * g`` (gated residual).
Encoder: 7x7 stem, two stride-2 4x4 convs; decoder: two (nearest upsample + 3x3 conv) steps and a
3x3 head with ``tanh``, mapped here to [0, 1]. The paper's size is ``dim=256, n_blocks=8``; the
CPU default is ``dim=128, n_blocks=4``.

SM-PatchGAN: the discriminator (spectral-normalized PatchGAN) regresses, per patch, 0 for real
images and the Gaussian-blurred, downsampled hole mask for generated ones (least squares); the
generator's adversarial term pushes its hole patches toward 0.
"""
from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F


def _layer_norm(x):
    mean = x.mean((2, 3), keepdim=True)
    std = x.std((2, 3), keepdim=True) + 1e-9
    return 5.0 * (2.0 * (x - mean) / std - 1.0)


def _pad(x, r: int):
    """Reflection padding, or replication where the feature map is too small to reflect."""
    return F.pad(x, (r, r, r, r), mode="reflect" if r < min(x.shape[-2:]) else "replicate")


class AOTBlock(nn.Module):
    def __init__(self, dim: int, rates=(1, 2, 4, 8)):
        super().__init__()
        self.rates = tuple(rates)
        self.branches = nn.ModuleList(nn.Conv2d(dim, dim // 4, 3, dilation=r) for r in rates)
        self.fuse = nn.Sequential(nn.ReflectionPad2d(1), nn.Conv2d(dim // 4 * len(rates), dim, 3))
        self.gate = nn.Sequential(nn.ReflectionPad2d(1), nn.Conv2d(dim, dim, 3))

    def forward(self, x):
        out = self.fuse(torch.cat([F.relu(b(_pad(x, r))) for b, r in zip(self.branches, self.rates)], 1))
        g = torch.sigmoid(_layer_norm(self.gate(x)))
        return x * (1 - g) + out * g


class AOTGenerator(nn.Module):
    def __init__(self, in_ch: int = 4, out_ch: int = 3, dim: int = 128, n_blocks: int = 4):
        super().__init__()
        self.encoder = nn.Sequential(
            nn.ReflectionPad2d(3), nn.Conv2d(in_ch, dim // 4, 7), nn.ReLU(True),
            nn.Conv2d(dim // 4, dim // 2, 4, 2, 1), nn.ReLU(True),
            nn.Conv2d(dim // 2, dim, 4, 2, 1), nn.ReLU(True))
        self.middle = nn.Sequential(*[AOTBlock(dim) for _ in range(n_blocks)])
        self.decoder = nn.Sequential(
            nn.Upsample(scale_factor=2, mode="nearest"), nn.Conv2d(dim, dim // 2, 3, 1, 1), nn.ReLU(True),
            nn.Upsample(scale_factor=2, mode="nearest"), nn.Conv2d(dim // 2, dim // 4, 3, 1, 1), nn.ReLU(True),
            nn.Conv2d(dim // 4, out_ch, 3, 1, 1))

    def forward(self, x):
        return (torch.tanh(self.decoder(self.middle(self.encoder(x)))) + 1.0) / 2.0


def gaussian_blur(x, sigma: float = 1.0):
    """Separable Gaussian blur (the soft mask of SM-PatchGAN)."""
    r = max(1, int(round(3 * sigma)))
    t = torch.arange(-r, r + 1, dtype=x.dtype, device=x.device)
    k = torch.exp(-t ** 2 / (2 * sigma ** 2))
    k = k / k.sum()
    c = x.shape[1]
    x = F.conv2d(F.pad(x, (r, r, 0, 0), mode="reflect"), k.view(1, 1, 1, -1).repeat(c, 1, 1, 1), groups=c)
    return F.conv2d(F.pad(x, (0, 0, r, r), mode="reflect"), k.view(1, 1, -1, 1).repeat(c, 1, 1, 1), groups=c)

"""Co-Mod-GAN (Zhao et al. 2021, "Large scale image completion via co-modulated generative
adversarial networks"): a StyleGAN2 synthesis network whose styles are *co-modulated* by a mapped
random latent and a global code from an image encoder, with encoder skips into the decoder.

Generator (reference ``G_synthesis_co_mod_gan``, compacted):

- **Encoder**: 1x1 from-input conv on ``[masked image, mask]``; per level a 3x3 conv then a
  stride-2 3x3 conv, features kept before each downsampling for the skips. At the bottom, the map
  is pooled to 4x4 (the reference works at fixed 4x4 there; pooling lets one network take 64 and
  128 pixel images), flattened and mapped by a dense layer to the global code ``e``.
- **Mapping**: ``z`` -> pixel norm -> ``n_mapping`` equalized dense layers (learning-rate
  multiplier 0.01) -> ``w``; the generator keeps a running mean ``w_avg`` as StyleGAN2 does.
- **Co-modulation**: every layer's style is an affine map of ``concat(e, w)``.
- **Decoder**: from the encoder's bottom map, per level: bilinear 2x upsampling, a modulated 3x3
  conv (weight demodulation), the encoder skip added, a second modulated conv, per-pixel noise with
  a learned strength, and a modulated 1x1 toRGB whose outputs are summed over levels (StyleGAN2's
  skip architecture). The reference upsamples with a transposed conv and a [1,3,3,1] blur; bilinear
  upsampling before the conv is the usual light substitute. The RGB sum goes through a sigmoid.

Sampling: training draws ``z ~ N(0, I)`` and noise from torch's generator (so a resumed run, which
restores the RNG state, reproduces an uninterrupted one). In eval mode the network is
deterministic: ``w = w_avg`` (truncation psi = 0: the mean completion, which is what an L1/Hausdorff
evaluation rewards; the paper's diversity is not wanted for geometry) and the noise is off.

Discriminator (:class:`ResidualDiscriminator`): StyleGAN2's residual discriminator on
``[image, mask]`` with one global logit, trained with the non-saturating logistic loss and R1
(scheme ``ns_r1_global``). The minibatch-standard-deviation layer is left out: real and generated
images share one discriminator call here, and it would mix their statistics.

Sizes: the reference at 512 pixels has latent 512, 8 mapping layers and up to 512 channels; the CPU
default is ``latent=128, n_mapping=2, ngf=16, max_ch=128, n_down=5`` (discriminator
``ndf=16``), about 10 training images/s on 2 CPU cores at 128 pixels.
"""
from __future__ import annotations

import math

import torch
import torch.nn as nn
import torch.nn.functional as F

from srcurvann.inpaint.nets.common import pad_to_multiple

_GAIN = math.sqrt(2.0)


class EqualLinear(nn.Module):
    """Dense layer with the equalized learning rate of ProGAN/StyleGAN."""

    def __init__(self, cin: int, cout: int, *, bias_init: float = 0.0, lr_mul: float = 1.0,
                 act: bool = False):
        super().__init__()
        self.weight = nn.Parameter(torch.randn(cout, cin) / lr_mul)
        self.bias = nn.Parameter(torch.full((cout,), float(bias_init)))
        self.scale, self.lr_mul, self.act = lr_mul / math.sqrt(cin), lr_mul, act

    def forward(self, x):
        y = F.linear(x, self.weight * self.scale, self.bias * self.lr_mul)
        return F.leaky_relu(y, 0.2) * _GAIN if self.act else y


class EqualConv(nn.Module):
    def __init__(self, cin: int, cout: int, k: int, stride: int = 1, act: bool = True):
        super().__init__()
        self.weight = nn.Parameter(torch.randn(cout, cin, k, k))
        self.bias = nn.Parameter(torch.zeros(cout))
        self.scale, self.stride, self.pad, self.act = 1 / math.sqrt(cin * k * k), stride, k // 2, act

    def forward(self, x):
        y = F.conv2d(x, self.weight * self.scale, self.bias, stride=self.stride, padding=self.pad)
        return F.leaky_relu(y, 0.2) * _GAIN if self.act else y


class ModulatedConv(nn.Module):
    """StyleGAN2 modulated convolution: per-sample weights ``w * s``, demodulated."""

    def __init__(self, cin: int, cout: int, k: int, style_dim: int, demodulate: bool = True):
        super().__init__()
        self.weight = nn.Parameter(torch.randn(1, cout, cin, k, k))
        self.affine = EqualLinear(style_dim, cin, bias_init=1.0)
        self.scale, self.k, self.demod = 1 / math.sqrt(cin * k * k), k, demodulate

    def forward(self, x, style):
        # StyleGAN2's non-fused path: scale the input channels, one shared convolution, scale the
        # output channels by the demodulation coefficients; equal to convolving each sample with
        # its own demodulated weights, and much faster than a batch-grouped conv on CPU.
        s = self.affine(style)                                             # (B, Cin)
        wgt = self.scale * self.weight[0]                                  # (Cout, Cin, k, k)
        y = F.conv2d(x * s[:, :, None, None].to(x.dtype), wgt.to(x.dtype), padding=self.k // 2)
        if self.demod:
            d = torch.rsqrt((wgt.pow(2).sum((2, 3))[None] * s.pow(2)[:, None]).sum(2) + 1e-8)
            y = y * d[:, :, None, None].to(y.dtype)
        return y


class StyledLayer(nn.Module):
    def __init__(self, cin: int, cout: int, style_dim: int):
        super().__init__()
        self.conv = ModulatedConv(cin, cout, 3, style_dim)
        self.noise_strength = nn.Parameter(torch.zeros(()))
        self.bias = nn.Parameter(torch.zeros(cout))

    def forward(self, x, style):
        x = self.conv(x, style)
        if self.training:
            x = x + self.noise_strength * torch.randn(x.shape[0], 1, *x.shape[2:], device=x.device,
                                                      dtype=x.dtype)
        return F.leaky_relu(x + self.bias.view(1, -1, 1, 1), 0.2) * _GAIN


class ToRGB(nn.Module):
    def __init__(self, cin: int, style_dim: int, out_ch: int = 3):
        super().__init__()
        self.conv = ModulatedConv(cin, out_ch, 1, style_dim, demodulate=False)
        self.bias = nn.Parameter(torch.zeros(out_ch))

    def forward(self, x, style):
        return self.conv(x, style) + self.bias.view(1, -1, 1, 1)


def _up(x):
    return F.interpolate(x, scale_factor=2, mode="bilinear", align_corners=False)


class CoModGenerator(nn.Module):
    def __init__(self, in_ch: int = 4, out_ch: int = 3, ngf: int = 16, max_ch: int = 128,
                 n_down: int = 5, latent: int = 128, n_mapping: int = 2):
        super().__init__()
        ch = [min(ngf * 2 ** i, max_ch) for i in range(n_down + 1)]       # channels per level
        self.latent, self.n_down = latent, n_down
        self.from_input = EqualConv(in_ch, ch[0], 1)
        self.enc = nn.ModuleList(nn.Sequential(EqualConv(ch[i], ch[i], 3),
                                               EqualConv(ch[i], ch[i + 1], 3, stride=2))
                                 for i in range(n_down))
        self.enc_bottom = EqualConv(ch[-1], ch[-1], 3)
        self.to_code = EqualLinear(ch[-1] * 16, latent, act=True)
        self.mapping = nn.Sequential(*[EqualLinear(latent, latent, lr_mul=0.01, act=True)
                                       for _ in range(n_mapping)])
        self.register_buffer("w_avg", torch.zeros(latent))
        style = 2 * latent
        self.bottom = StyledLayer(ch[-1], ch[-1], style)
        self.bottom_rgb = ToRGB(ch[-1], style, out_ch)
        # decoder level i goes from level i+1 (coarser) to level i
        self.dec_a = nn.ModuleList(StyledLayer(ch[i + 1], ch[i], style) for i in range(n_down))
        self.dec_b = nn.ModuleList(StyledLayer(ch[i], ch[i], style) for i in range(n_down))
        self.dec_rgb = nn.ModuleList(ToRGB(ch[i], style, out_ch) for i in range(n_down))

    def _w(self, b, device, dtype):
        if not self.training:
            return self.w_avg.to(dtype).expand(b, -1)
        z = torch.randn(b, self.latent, device=device, dtype=dtype)
        w = self.mapping(z * torch.rsqrt(z.pow(2).mean(1, keepdim=True) + 1e-8))
        with torch.no_grad():
            self.w_avg.lerp_(w.detach().float().mean(0), 0.005)
        return w

    def forward(self, x):
        x, crop = pad_to_multiple(x, 2 ** self.n_down)      # the encoder halves n_down times
        h = self.from_input(x)
        skips = []
        for blk in self.enc:
            skips.append(blk[0](h))
            h = blk[1](skips[-1])
        h = self.enc_bottom(h)
        code = self.to_code(F.adaptive_avg_pool2d(h, 4).flatten(1))
        style = torch.cat([code, self._w(x.shape[0], x.device, code.dtype)], 1)
        h = self.bottom(h, style)
        rgb = self.bottom_rgb(h, style)
        for i in reversed(range(self.n_down)):
            h = self.dec_a[i](_up(h), style) + skips[i]
            h = self.dec_b[i](h, style)
            rgb = _up(rgb) + self.dec_rgb[i](h, style)
        return torch.sigmoid(crop(rgb))


class ResidualDiscriminator(nn.Module):
    """StyleGAN2's residual discriminator: from-input 1x1 conv, ``n_down`` residual blocks (two
    3x3 convs, the second strided, plus a strided 1x1 skip, summed with 1/sqrt 2), then a 3x3 conv,
    4x4 pooling, a dense layer and one logit. Returns ``(logits (B,1), features)``."""

    def __init__(self, in_ch: int = 4, ndf: int = 16, max_ch: int = 128, n_down: int = 4):
        super().__init__()
        ch = [min(ndf * 2 ** i, max_ch) for i in range(n_down + 1)]
        self.stem = EqualConv(in_ch, ch[0], 1)
        self.blocks = nn.ModuleList(
            nn.ModuleDict({"a": EqualConv(ch[i], ch[i], 3), "b": EqualConv(ch[i], ch[i + 1], 3, stride=2),
                           "skip": EqualConv(ch[i], ch[i + 1], 1, stride=2, act=False)})
            for i in range(n_down))
        self.out_conv = EqualConv(ch[-1], ch[-1], 3)
        self.fc = EqualLinear(ch[-1] * 16, ch[-1], act=True)
        self.head = EqualLinear(ch[-1], 1)

    def forward(self, x):
        h = self.stem(x)
        feats = []
        for blk in self.blocks:
            h = (blk["b"](blk["a"](h)) + blk["skip"](h)) / math.sqrt(2.0)
            feats.append(h)
        h = F.adaptive_avg_pool2d(self.out_conv(h), 4).flatten(1)
        return self.head(self.fc(h)), feats

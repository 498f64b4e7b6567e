"""LaMa (Suvorov et al. 2022, "Resolution-robust large mask inpainting with Fourier
convolutions"): a ResNet generator whose blocks are fast Fourier convolutions (FFC), giving every
layer an image-wide receptive field, trained against a PatchGAN with feature matching.

Faithful to the reference ``FFCResNetGenerator``: reflection-padded 7x7 stem, ``n_down`` strided
3x3 downsamplings, ``n_blocks`` FFC residual blocks with 75 % of the channels in the global
(spectral) branch, transposed-convolution upsampling, a 7x7 head and a sigmoid. The spectral
transform is 1x1 conv -> Fourier unit (real FFT, 1x1 conv on stacked real/imaginary parts, inverse
FFT) -> 1x1 conv; the local-Fourier-unit variant is left out. Big-LaMa is ``ngf=64, n_down=3,
n_blocks=18``; the CPU default is ``ngf=32, n_blocks=3``.
"""
from __future__ import annotations

import torch
import torch.nn as nn


class FourierUnit(nn.Module):
    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.conv = nn.Conv2d(cin * 2, cout * 2, 1, bias=False)
        self.bn = nn.BatchNorm2d(cout * 2)
        self.act = nn.ReLU(True)

    def forward(self, x):
        b, c, h, w = x.shape
        dtype = x.dtype
        f = torch.fft.rfft2(x.float(), norm="ortho")                    # (b, c, h, w/2+1)
        f = torch.cat([f.real, f.imag], dim=1).to(dtype)
        f = self.act(self.bn(self.conv(f)))
        re, im = f.float().chunk(2, dim=1)
        return torch.fft.irfft2(torch.complex(re, im), s=(h, w), norm="ortho").to(dtype)


class SpectralTransform(nn.Module):
    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.conv1 = nn.Sequential(nn.Conv2d(cin, cout // 2, 1, bias=False),
                                   nn.BatchNorm2d(cout // 2), nn.ReLU(True))
        self.fu = FourierUnit(cout // 2, cout // 2)
        self.conv2 = nn.Conv2d(cout // 2, cout, 1, bias=False)

    def forward(self, x):
        x = self.conv1(x)
        return self.conv2(x + self.fu(x))


class FFC(nn.Module):
    """Local/global split convolution: l->l, g->l, l->g are 3x3 convs, g->g is spectral."""

    def __init__(self, cin: int, cout: int, ratio: float = 0.75):
        super().__init__()
        self.gin, self.gout = int(cin * ratio), int(cout * ratio)
        lin, lout = cin - self.gin, cout - self.gout
        self.l2l = nn.Conv2d(lin, lout, 3, padding=1, padding_mode="reflect", bias=False)
        self.l2g = nn.Conv2d(lin, self.gout, 3, padding=1, padding_mode="reflect", bias=False)
        self.g2l = nn.Conv2d(self.gin, lout, 3, padding=1, padding_mode="reflect", bias=False)
        self.g2g = SpectralTransform(self.gin, self.gout)
        self.bn_l, self.bn_g = nn.BatchNorm2d(lout), nn.BatchNorm2d(self.gout)
        self.act = nn.ReLU(True)

    def forward(self, xl, xg):
        yl = self.l2l(xl) + self.g2l(xg)
        yg = self.l2g(xl) + self.g2g(xg)
        return self.act(self.bn_l(yl)), self.act(self.bn_g(yg))


class FFCResBlock(nn.Module):
    def __init__(self, ch: int, ratio: float):
        super().__init__()
        self.a = FFC(ch, ch, ratio)
        self.b = FFC(ch, ch, ratio)

    def forward(self, xl, xg):
        yl, yg = self.b(*self.a(xl, xg))
        return xl + yl, xg + yg


class LaMaGenerator(nn.Module):
    def __init__(self, in_ch: int = 4, out_ch: int = 3, ngf: int = 32, n_down: int = 3,
                 n_blocks: int = 3, ratio: float = 0.75):
        super().__init__()
        layers = [nn.ReflectionPad2d(3), nn.Conv2d(in_ch, ngf, 7), nn.BatchNorm2d(ngf), nn.ReLU(True)]
        ch = ngf
        for _ in range(n_down):
            layers += [nn.Conv2d(ch, ch * 2, 3, 2, 1), nn.BatchNorm2d(ch * 2), nn.ReLU(True)]
            ch *= 2
        self.down = nn.Sequential(*layers)
        self.split = int(ch * ratio)
        self.blocks = nn.ModuleList(FFCResBlock(ch, ratio) for _ in range(n_blocks))
        up = []
        for _ in range(n_down):
            up += [nn.ConvTranspose2d(ch, ch // 2, 3, 2, 1, output_padding=1), nn.BatchNorm2d(ch // 2),
                   nn.ReLU(True)]
            ch //= 2
        up += [nn.ReflectionPad2d(3), nn.Conv2d(ch, out_ch, 7)]
        self.up = nn.Sequential(*up)

    def forward(self, x):
        x = self.down(x)
        xl, xg = x[:, : x.shape[1] - self.split], x[:, x.shape[1] - self.split:]
        for blk in self.blocks:
            xl, xg = blk(xl, xg)
        return torch.sigmoid(self.up(torch.cat([xl, xg], 1)))

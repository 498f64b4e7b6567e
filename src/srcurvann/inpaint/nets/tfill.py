"""TFill (Zheng et al. 2022, "Bridging global context interactions for high-fidelity image
completion"): a transformer over patch tokens infers the hole's content with image-wide context,
then a CNN refines it with an attention-aware layer.

Generator, compacted:

- **Restrictive encoder**: a ``patch`` x ``patch`` convolution with stride ``patch`` turns
  non-overlapping patches of ``[masked image, mask]`` into tokens (the reference's point: no
  receptive-field overlap, so a token sees only its own patch and hole pixels do not leak into
  visible tokens), plus fixed 2-D sinusoidal position codes (fixed rather than learned, so one
  network takes any image size).
- **Masked transformer**: ``n_layers`` pre-norm layers of multi-head self-attention and an MLP.
  Attention logits get ``log(visibility of the key)`` added, the visibility starting as the
  fraction of known pixels in each token's patch (floored at 0.02) and, after each layer, set to
  the attention-weighted visibility each token gathered, so tokens deep in the hole become usable
  keys once they have drawn on visible ones (the reference's mask-updating attention).
- **Decoder**: tokens back to a map, ``log2(patch)`` nearest 2x upsamplings with 3x3 convs, a 3x3
  head: the coarse image.
- **Refinement**: on ``[composite of the coarse image, mask]``: a 7x7 stem and two stride-2 convs
  to 1/4 resolution, ``n_res`` residual blocks, the *attention-aware layer* (self-attention over
  the 1/4 features whose output is mixed with the local features by a learned sigmoid gate), then
  two upsamplings and a 7x7 head.

In training mode ``forward`` returns ``(refined, [coarse])`` (the coarse image gets the
aux-weighted L1, as the reference supervises both stages); in eval mode the refined image.
Discriminator: LaMa's PatchGAN with the non-saturating loss and R1 (scheme ``ns_r1``).

Sizes: the reference works at 256 pixels with a 512-wide token embedding and about a dozen
transformer layers; the CPU default is ``dim=128, n_layers=4, heads=4, patch=8, ngf=16, n_res=2``.
"""
from __future__ import annotations

import math

import torch
import torch.nn as nn
import torch.nn.functional as F

from srcurvann.inpaint.nets.common import pad_to_multiple


def sincos_2d(h: int, w: int, dim: int, device=None):
    """(h*w, dim) fixed 2-D sinusoidal position codes (half the channels per axis)."""
    q = dim // 4
    freq = torch.exp(-math.log(10000.0) * torch.arange(q, device=device) / q)
    ys, xs = torch.meshgrid(torch.arange(h, device=device), torch.arange(w, device=device),
                            indexing="ij")
    parts = []
    for t in (ys.flatten().float(), xs.flatten().float()):
        a = t[:, None] * freq[None]
        parts += [a.sin(), a.cos()]
    return torch.cat(parts, 1)


class MaskedAttentionLayer(nn.Module):
    def __init__(self, dim: int, heads: int, mlp: int = 2):
        super().__init__()
        self.heads = heads
        self.norm1, self.norm2 = nn.LayerNorm(dim), nn.LayerNorm(dim)
        self.qkv, self.proj = nn.Linear(dim, 3 * dim), nn.Linear(dim, dim)
        self.mlp = nn.Sequential(nn.Linear(dim, mlp * dim), nn.GELU(), nn.Linear(mlp * dim, dim))

    def forward(self, x, vis):
        b, n, d = x.shape
        q, k, v = self.qkv(self.norm1(x)).view(b, n, 3, self.heads, d // self.heads).unbind(2)
        q, k, v = (t.transpose(1, 2) for t in (q, k, v))                 # (b, heads, n, dh)
        logits = q @ k.transpose(-1, -2) / math.sqrt(d // self.heads)
        logits = logits + vis.clamp_min(0.02).log().to(logits.dtype)[:, None, None, :]
        attn = logits.softmax(-1)
        x = x + self.proj((attn @ v).transpose(1, 2).reshape(b, n, d))
        x = x + self.mlp(self.norm2(x))
        vis = (attn.float().mean(1) @ vis[..., None]).squeeze(-1)      # gathered visibility
        return x, vis


class AttentionAware(nn.Module):
    """Self-attention over a feature map, gated against the local features."""

    def __init__(self, ch: int):
        super().__init__()
        self.q, self.k, self.v = (nn.Conv2d(ch, ch // 4, 1), nn.Conv2d(ch, ch // 4, 1),
                                  nn.Conv2d(ch, ch, 1))
        self.gate = nn.Conv2d(2 * ch, ch, 3, padding=1)

    def forward(self, x):
        b, c, h, w = x.shape
        q, k = self.q(x).flatten(2), self.k(x).flatten(2)                  # (b, c/4, hw)
        attn = (q.transpose(1, 2) @ k / math.sqrt(q.shape[1])).softmax(-1)  # (b, hw, hw)
        glob = (self.v(x).flatten(2) @ attn.transpose(1, 2)).view(b, c, h, w)
        g = torch.sigmoid(self.gate(torch.cat([x, glob], 1)))
        return x + g * glob


class _Res(nn.Module):
    def __init__(self, ch):
        super().__init__()
        self.body = nn.Sequential(nn.Conv2d(ch, ch, 3, padding=1, padding_mode="reflect"),
                                  nn.InstanceNorm2d(ch), nn.ReLU(True),
                                  nn.Conv2d(ch, ch, 3, padding=1, padding_mode="reflect"),
                                  nn.InstanceNorm2d(ch))

    def forward(self, x):
        return x + self.body(x)


class TFillGenerator(nn.Module):
    def __init__(self, in_ch: int = 4, out_ch: int = 3, dim: int = 128, n_layers: int = 4,
                 heads: int = 4, patch: int = 8, ngf: int = 16, n_res: int = 2):
        super().__init__()
        if patch & (patch - 1) or patch < 2:
            raise ValueError(f"TFill: patch must be a power of two >= 2, got {patch}")
        if dim % 4 or dim % heads:
            raise ValueError(f"TFill: dim ({dim}) must be a multiple of 4 and of heads ({heads})")
        self.patch, self.dim = patch, dim
        self.embed = nn.Conv2d(in_ch, dim, patch, stride=patch)
        self.layers = nn.ModuleList(MaskedAttentionLayer(dim, heads) for _ in range(n_layers))
        self.norm = nn.LayerNorm(dim)
        up, ch = [], dim
        for _ in range(int(math.log2(patch))):
            nxt = max(ch // 2, 16)
            up += [nn.Upsample(scale_factor=2, mode="nearest"), nn.Conv2d(ch, nxt, 3, padding=1),
                   nn.GELU()]
            ch = nxt
        self.coarse_head = nn.Sequential(*up, nn.Conv2d(ch, out_ch, 3, padding=1))
        self.refine_down = nn.Sequential(
            nn.ReflectionPad2d(3), nn.Conv2d(in_ch, ngf, 7), nn.ReLU(True),
            nn.Conv2d(ngf, 2 * ngf, 3, 2, 1), nn.ReLU(True),
            nn.Conv2d(2 * ngf, 4 * ngf, 3, 2, 1), nn.ReLU(True),
            *[_Res(4 * ngf) for _ in range(n_res)])
        self.aal = AttentionAware(4 * ngf)
        self.refine_up = nn.Sequential(
            _Res(4 * ngf), nn.Upsample(scale_factor=2, mode="nearest"),
            nn.Conv2d(4 * ngf, 2 * ngf, 3, padding=1), nn.ReLU(True),
            nn.Upsample(scale_factor=2, mode="nearest"), nn.Conv2d(2 * ngf, ngf, 3, padding=1),
            nn.ReLU(True), nn.ReflectionPad2d(3), nn.Conv2d(ngf, out_ch, 7))

    def forward(self, x):
        x, crop = pad_to_multiple(x, max(self.patch, 4))
        masked, mask = x[:, :3], x[:, 3:4]
        t = self.embed(x)                                                    # (b, dim, h, w)
        b, d, h, w = t.shape
        tok = t.flatten(2).transpose(1, 2) + sincos_2d(h, w, d, x.device).to(t.dtype)
        vis = 1.0 - F.avg_pool2d(mask.float(), self.patch).flatten(1)        # (b, hw)
        for layer in self.layers:
            tok, vis = layer(tok, vis)
        t = self.norm(tok).transpose(1, 2).reshape(b, d, h, w)
        coarse = torch.sigmoid(self.coarse_head(t))
        comp = coarse * mask + masked * (1 - mask)
        refined = torch.sigmoid(self.refine_up(self.aal(self.refine_down(torch.cat([comp, mask], 1)))))
        if not self.training:
            return crop(refined)
        return crop(refined), [crop(coarse)]

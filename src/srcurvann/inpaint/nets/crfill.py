"""CR-Fill (Zeng et al. 2021, "CR-Fill: generative image inpainting with auxiliary contextual
reconstruction"): a coarse-to-fine network without an attention layer at inference, trained with
an auxiliary *contextual reconstruction* (CR) branch that teaches its features to find the known
patches that explain the hole.

Generator (after the reference's DeepFill v2 layout with its attention branch removed):

- **Coarse network**: 5x5 stem, two stride-2 downsamplings to 1/4 resolution, 3x3 convs dilated by
  2, 4, 8, 16, two nearest-neighbour 2x upsamplings, a 3x3 head; ELU activations as in DeepFill.
- **Refinement network**: the same encoder-dilated-decoder layout on ``[composite of the coarse
  result, mask]``.
- **CR branch** (training only, no parameters of its own): at the refinement network's 1/4
  resolution features, every location is compared with every strictly-known location by cosine
  similarity of 3x3 feature patches; a softmax (scale 10) over the known locations weights the
  4x4 pixel patches of the *known input image* there, and folding those back gives the auxiliary
  image. It is trained with L1 against the truth in the hole (``train.loss.aux``), so gradients
  shape the features that the refinement network itself uses. The reference also puts an
  adversarial term on the auxiliary image; it is left out here.

In training mode ``forward`` returns ``(refined, [coarse, auxiliary])``, both extras trained with
the aux-weighted masked L1 (the reference weights its coarse L1 like the refined one); in eval mode
the refined image alone.

Discriminator: SN-PatchGAN (spectral-normalized PatchGAN on ``[image, mask]``) with the hinge loss
(scheme ``hinge``), as DeepFill v2 and CR-Fill use.

Sizes: the reference uses DeepFill v2's widths at ``cnum = 48`` (its channel-reduced variant);
the CPU default is ``cnum=16``.
"""
from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F

from srcurvann.inpaint.nets.common import pad_to_multiple


def _conv(cin, cout, k=3, stride=1, dilation=1, act=True):
    pad = dilation * (k // 2)
    layers = [nn.Conv2d(cin, cout, k, stride, pad, dilation=dilation)]
    if act:
        layers.append(nn.ELU(inplace=True))
    return nn.Sequential(*layers)


class _Stage(nn.Module):
    """Encoder (to 1/4) -> dilated convs -> decoder; ``forward`` also returns the 1/4 features."""

    def __init__(self, in_ch: int, c: int, out_ch: int = 3):
        super().__init__()
        self.enc = nn.Sequential(_conv(in_ch, c, 5), _conv(c, 2 * c, 3, 2), _conv(2 * c, 2 * c),
                                 _conv(2 * c, 4 * c, 3, 2), _conv(4 * c, 4 * c), _conv(4 * c, 4 * c))
        self.dilated = nn.Sequential(*[_conv(4 * c, 4 * c, dilation=d) for d in (2, 4, 8, 16)])
        self.dec = nn.Sequential(_conv(4 * c, 4 * c), _conv(4 * c, 4 * c),
                                 nn.Upsample(scale_factor=2, mode="nearest"), _conv(4 * c, 2 * c),
                                 _conv(2 * c, 2 * c), nn.Upsample(scale_factor=2, mode="nearest"),
                                 _conv(2 * c, c), _conv(c, c // 2), _conv(c // 2, out_ch, act=False))

    def forward(self, x):
        f = self.enc(x)
        return self.dec(self.dilated(f)), f


def contextual_reconstruction(feat, image, mask, *, patch: int = 4, scale: float = 10.0):
    """The CR branch: rebuild ``image`` from its known ``patch``x``patch`` pixel patches, weighted
    by the softmax of feature-patch cosine similarity over strictly-known locations.

    ``feat`` (B,C,h,w) at 1/``patch`` of the image (B,3,h*patch,w*patch); ``mask`` (B,1,H,W), 1 =
    hole. A sample without any known location gets its input back unchanged.
    """
    b, c, h, w = feat.shape
    known = (F.max_pool2d(mask, patch, patch) < 0.5).float().flatten(1)          # (B, hw)
    q = F.normalize(F.unfold(feat, 3, padding=1), dim=1)                          # (B, 9C, hw)
    sim = torch.einsum("bcq,bck->bqk", q, q) * scale                               # (B, hw, hw)
    sim = sim.masked_fill(known[:, None, :] < 0.5, float("-inf"))
    has = known.sum(1) > 0
    attn = torch.softmax(torch.where(has[:, None, None], sim, torch.zeros_like(sim)), dim=-1)
    values = F.unfold(image * (1 - mask), patch, stride=patch)                    # (B, 3pp, hw)
    out = F.fold(torch.einsum("bvk,bqk->bvq", values, attn), (h * patch, w * patch), patch,
                 stride=patch)
    return torch.where(has[:, None, None, None], out, image)


class CRFillGenerator(nn.Module):
    def __init__(self, in_ch: int = 4, out_ch: int = 3, cnum: int = 16):
        super().__init__()
        self.coarse = _Stage(in_ch, cnum, out_ch)
        self.refine = _Stage(in_ch, cnum, out_ch)

    def forward(self, x):
        x, crop = pad_to_multiple(x, 4)
        masked, mask = x[:, :3], x[:, 3:4]
        coarse = (torch.tanh(self.coarse(x)[0]) + 1) / 2
        comp = coarse * mask + masked * (1 - mask)
        y, feat = self.refine(torch.cat([comp, mask], 1))
        refined = (torch.tanh(y) + 1) / 2
        if not self.training:
            return crop(refined)
        aux = contextual_reconstruction(feat.float(), masked.float(), mask.float())
        return crop(refined), [crop(coarse), crop(aux)]

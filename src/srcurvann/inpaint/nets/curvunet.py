"""CurvUNet: a small scalar residual U-Net, the learned curvature prior of the repair.

Not one of the paper's networks: a CPU-sized model trained on the repair-time pairs of the
``roi_pairs`` stage, where the input is what the repair renders (the ROI's curvature with the
Liepa fill inside) and the target is the ground truth's curvature over the same ROI.

- **Scalar encoding**: it reads and writes the colormap parameter ``t`` directly (no rainbow).
- **Input** (B,3,H,W): ``t`` of the rendering *unmasked* (the fill's own curvature inside the
  hole is information), the hole mask, the patch's validity mask.
- **Residual head**: the output is ``t + r``; the last convolution starts at zero, so the
  untrained network is the identity source (the repair's neutral element) and training can only
  learn corrections to the fill.
- **Offset output** (``output="offset"``): the network predicts the truth's offset along the
  fill's normals over the ROI's length instead (:mod:`srcurvann.roi.image`, "Offsets"); the output
  is ``r`` alone, unbounded, so the untrained network is again the identity (no vertex moves).
  Its input's ``t`` is then the scale-free curvature (:func:`srcurvann.roi.image.scale_free_t`).
- **Body**: ``levels`` resolutions, two 3x3 convolutions with GroupNorm and SiLU each, stride-2
  convolutions down, bilinear upsampling and skip concatenation up; ``ch`` channels at the top,
  doubling per level up to ``max_ch``. Inputs are padded (replicate) to a multiple of
  ``2**(levels-1)`` and cropped back.
- **Scale head** (``scale=True``): a second output, the per-pixel log scale ``log b`` of a Laplace
  likelihood of the truth about the prediction (``forward(x, scale=True)`` returns ``(t + r,
  log b)``; plain ``forward`` returns the prediction alone, so every other caller is unchanged).
  It is one block on the top level's features *detached* from the trunk, plus the input: training
  it can never change the prediction, so a scale head fitted after the fact to a trained network
  calibrates that very network (:mod:`srcurvann.inpaint.train`, ``train.loss.nll``). Its last
  convolution starts at zero with the bias at ``log 0.05`` (about the trained networks' hole L1 in
  ``t``), and ``log b`` is clamped to [``LOG_B_MIN``, ``LOG_B_MAX``].
"""
from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F

from srcurvann.inpaint.nets.common import pad_to_multiple


def _norm(c: int) -> nn.GroupNorm:
    g = next(d for d in (8, 4, 2, 1) if c % d == 0)
    return nn.GroupNorm(g, c)


class _Block(nn.Sequential):
    def __init__(self, cin: int, cout: int):
        super().__init__(nn.Conv2d(cin, cout, 3, padding=1), _norm(cout), nn.SiLU(inplace=True),
                         nn.Conv2d(cout, cout, 3, padding=1), _norm(cout), nn.SiLU(inplace=True))


LOG_B_MIN, LOG_B_MAX = -9.0, 1.0         # b from about 1e-4 to 2.7, in t units
LOG_B_INIT = -3.0                          # b = 0.05 before training


class CurvUNet(nn.Module):
    in_channels = 3

    OUTPUTS = ("residual", "offset")

    def __init__(self, ch: int = 16, max_ch: int = 64, levels: int = 4, scale: bool = False,
                 output: str = "residual"):
        super().__init__()
        if levels < 1:
            raise ValueError("curvunet: levels must be at least 1")
        if output not in self.OUTPUTS:
            raise ValueError(f"curvunet: unknown output '{output}' (expected one of {self.OUTPUTS})")
        self.output = output
        chs = [min(ch * 2 ** i, max_ch) for i in range(levels)]
        self.levels = levels
        self.inc = _Block(self.in_channels, chs[0])
        self.down = nn.ModuleList(nn.Conv2d(a, a, 3, stride=2, padding=1) for a in chs[:-1])
        self.enc = nn.ModuleList(_Block(a, b) for a, b in zip(chs[:-1], chs[1:]))
        self.dec = nn.ModuleList(_Block(b + a, a) for a, b in zip(chs[:-1], chs[1:]))
        self.head = nn.Conv2d(chs[0], 1, 1)
        nn.init.zeros_(self.head.weight)
        nn.init.zeros_(self.head.bias)
        self.has_scale = bool(scale)
        if self.has_scale:
            self.scale_block = _Block(chs[0] + self.in_channels, chs[0])
            self.scale_head = nn.Conv2d(chs[0], 1, 1)
            nn.init.zeros_(self.scale_head.weight)
            nn.init.constant_(self.scale_head.bias, LOG_B_INIT)

    def forward(self, x, scale: bool = False):
        """``(B,3,H,W)`` -> the prediction ``(B,1,H,W)``; with ``scale`` (needs the scale head)
        ``(prediction, log b)``, both ``(B,1,H,W)``."""
        if scale and not self.has_scale:
            raise ValueError("curvunet: this network has no scale head (generator scale: false)")
        t = x[:, :1]
        xp, crop = pad_to_multiple(x, 2 ** (self.levels - 1))
        h = self.inc(xp)
        skips = []
        for down, enc in zip(self.down, self.enc):
            skips.append(h)
            h = enc(down(h))
        for dec, skip in zip(reversed(self.dec), reversed(skips)):
            h = F.interpolate(h, size=skip.shape[-2:], mode="bilinear", align_corners=False)
            h = dec(torch.cat([h, skip], 1))
        r = crop(self.head(h))
        pred = r if self.output == "offset" else t + r
        if not scale:
            return pred
        log_b = self.scale_head(self.scale_block(torch.cat([h.detach(), xp], 1)))
        return pred, crop(log_b).clamp(LOG_B_MIN, LOG_B_MAX)

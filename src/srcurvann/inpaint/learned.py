"""A trained generator behind the :class:`~srcurvann.inpaint.base.Inpainter` interface.

Rainbow networks complete RGB images; scalar ones (``scalar = True``) complete ``t`` images
(:meth:`Inpainter.complete_t`), and RGB images by decoding them to ``t`` first. A network of
offsets (``field == "offset"``: CurvUNet's ``output="offset"``) predicts a float image instead
(:meth:`LearnedInpainter.complete_field`), which only an offset source reads. Model files are
read by :func:`srcurvann.inpaint.factory.load_model` (the format: :mod:`.modelfile`)."""
from __future__ import annotations

import numpy as np
import torch

from srcurvann.inpaint.base import Inpainter


class LearnedInpainter(Inpainter):
    def __init__(self, arch: str, G, device, batch: int = 16):
        from srcurvann.inpaint.nets import ARCHS

        self.name, self.G, self.device, self.batch = arch, G.eval(), device, batch
        self.encoding = ARCHS[arch].encoding
        # NHWC where it measured faster (benchmarks/inference.py); the same outputs to ~1e-5
        self.memory = torch.channels_last if ARCHS[arch].channels_last else torch.contiguous_format
        self.G.to(memory_format=self.memory)
        self.scalar = self.encoding == "scalar"

    @torch.inference_mode()
    def _run(self, x, hole, valid, scale: bool = False, clamp: bool = True):
        """The generator on (B,C,H,W) float inputs in its encoding, in batches; with ``scale``
        (a network with a scale head) also its Laplace scale ``b`` (B,1,H,W); ``clamp``: the
        output clipped to [0, 1], an image's range."""
        from srcurvann.inpaint.nets import generator_input

        out, scales = [], []
        for i in range(0, len(x), self.batch):
            xi = torch.from_numpy(np.ascontiguousarray(x[i:i + self.batch])).float().to(self.device)
            m = torch.from_numpy(hole[i:i + self.batch, None].astype(np.float32)).to(self.device)
            v = torch.from_numpy(valid[i:i + self.batch, None].astype(np.float32)).to(self.device)
            xi = generator_input(self.encoding, xi, m, v).contiguous(memory_format=self.memory)
            if scale:
                y, log_b = self.G(xi, scale=True)
                scales.append(torch.exp(log_b.float()).cpu().numpy())
            else:
                y = self.G(xi)
            y = y.float()
            out.append((y.clamp(0, 1) if clamp else y).cpu().numpy())
        return (np.concatenate(out), np.concatenate(scales)) if scale else np.concatenate(out)

    @property
    def field(self) -> str:
        """What the network predicts: ``"curvature"`` (a ``t`` image) or ``"offset"``."""
        return "offset" if getattr(self.G, "output", "residual") == "offset" else "curvature"

    def complete_field(self, x, hole, valid):
        """An offset network's prediction ``(H, W)`` float from its input ``x`` ``(H, W)`` (the
        scale-free curvature) and the ``hole`` and ``valid`` masks ``(H, W)`` bool; unclamped.
        With a scale head, ``last_scale`` is its Laplace scale ``(H, W)`` (else None)."""
        y = self._fill_field(np.asarray(x)[None], np.asarray(hole)[None], np.asarray(valid)[None])
        if self.last_scale is not None:
            self.last_scale = self.last_scale[0]
        return y[0]

    def _fill_field(self, x, hole, valid):
        """:meth:`complete_field` on a batch: ``x`` ``(B, H, W)`` float, ``hole`` and ``valid``
        ``(B, H, W)`` bool; ``last_scale`` ``(B, H, W)`` or None."""
        if self.field != "offset":
            raise TypeError(f"{self.name}: predicts curvature, not offsets")
        x = np.asarray(x, np.float32)[:, None]
        self.last_scale = None
        if not self.has_scale:
            return self._run(x, hole, valid, clamp=False)[:, 0]
        y, b = self._run(x, hole, valid, scale=True, clamp=False)
        self.last_scale = b[:, 0]
        return y[:, 0]

    @property
    def has_scale(self) -> bool:
        """Whether the network predicts a per-pixel scale of its error (a scale head)."""
        return bool(getattr(self.G, "has_scale", False))

    def _fill_t(self, t, hole, valid):
        x = np.asarray(t, np.float32)[:, None]
        if not self.has_scale:
            self.last_scale = None
            return self._run(x, hole, valid)[:, 0]
        y, b = self._run(x, hole, valid, scale=True)
        self.last_scale = b[:, 0]
        return y[:, 0]

    def _fill(self, images, hole, valid):
        if self.scalar:
            from srcurvann.images.colormap import color_to_t, t_to_color

            return t_to_color(self._fill_t(color_to_t(images), hole, valid))
        y = self._run(images.transpose(0, 3, 1, 2).astype(np.float32) / 255, hole, valid)
        return np.rint(y.transpose(0, 2, 3, 1) * 255).astype(np.uint8)

"""A trained generator behind the :class:`~srcurvann.inpaint.base.Inpainter` interface.

Rainbow networks complete RGB images; scalar ones (``scalar = True``) complete ``t`` images
(:meth:`Inpainter.complete_t`), and RGB images by decoding them to ``t`` first."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from srcurvann.inpaint.base import Inpainter


class LearnedInpainter(Inpainter):
    def __init__(self, arch: str, G, device, batch: int = 16):
        from srcurvann.inpaint.nets import ARCHS

        self.name, self.G, self.device, self.batch = arch, G.eval(), device, batch
        self.encoding = ARCHS[arch].encoding
        self.scalar = self.encoding == "scalar"

    @classmethod
    def load(cls, path, *, expect_arch: str | None = None, device=None):
        """Load ``model.pt`` (from the train stage) with ``weights_only=True`` and strict keys;
        an ensemble file (:func:`srcurvann.inpaint.ensemble.pack`) gives an
        :class:`~srcurvann.inpaint.ensemble.Ensemble` of its members."""
        from srcurvann.inpaint.nets import build
        from srcurvann.inpaint.train import CheckpointError, load_state

        path = Path(path)
        if not path.is_file():
            raise CheckpointError(f"{path}: no such model file (train it with the train stage, "
                                  f"or pass --checkpoint)")
        try:
            ck = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as exc:
            raise CheckpointError(f"{path}: not a readable checkpoint: {exc}") from exc
        if not isinstance(ck, dict) or "arch" not in ck or "state_dict" not in ck:
            raise CheckpointError(f"{path}: not a srcurvann model file (needs arch, generator, "
                                  f"state_dict)")
        if expect_arch is not None and ck["arch"] != expect_arch:
            raise CheckpointError(f"{path}: holds a '{ck['arch']}' model, '{expect_arch}' requested")
        dev = torch.device(device or ("cuda" if torch.cuda.is_available() else "cpu"))

        def nets(states, label):
            out = []
            for i, state in enumerate(states):
                G, _, _, _ = build(ck["arch"], ck.get("generator"))
                load_state(G, state, path, label.format(i=i))
                out.append(cls(ck["arch"], G.to(dev), dev))
            return out

        if "members" not in ck:
            return nets([ck["state_dict"]], "generator")[0]
        from srcurvann.inpaint.ensemble import Ensemble       # an ensemble file (ensemble.pack)

        small = None
        if ck.get("small"):                   # the members that serve small holes
            small = Ensemble(nets(ck["small"]["members"], "small member {i}"),
                             gain=ck["small"].get("gain", 1.0))
        return Ensemble(nets(ck["members"], "member {i}"), gate=ck.get("gate"),
                        gain=ck.get("gain", 1.0), check=ck.get("check", "agreement"),
                        small=small, small_edges=ck.get("small_edges", 0),
                        small_diameter=ck.get("small_diameter", 0.0))

    @torch.no_grad()
    def _run(self, x, hole, valid):
        """The generator on (B,C,H,W) float inputs in its encoding, in batches."""
        from srcurvann.inpaint.nets import generator_input

        out = []
        for i in range(0, len(x), self.batch):
            xi = torch.from_numpy(np.ascontiguousarray(x[i:i + self.batch])).float().to(self.device)
            m = torch.from_numpy(hole[i:i + self.batch, None].astype(np.float32)).to(self.device)
            v = torch.from_numpy(valid[i:i + self.batch, None].astype(np.float32)).to(self.device)
            y = self.G(generator_input(self.encoding, xi, m, v)).float().clamp(0, 1)
            out.append(y.cpu().numpy())
        return np.concatenate(out)

    def _fill_t(self, t, hole, valid):
        return self._run(np.asarray(t, np.float32)[:, None], hole, valid)[:, 0]

    def _fill(self, images, hole, valid):
        if self.scalar:
            from srcurvann.images.colormap import color_to_t, t_to_color

            return t_to_color(self._fill_t(color_to_t(images), hole, valid))
        y = self._run(images.transpose(0, 3, 1, 2).astype(np.float32) / 255, hole, valid)
        return np.rint(y.transpose(0, 2, 3, 1) * 255).astype(np.uint8)

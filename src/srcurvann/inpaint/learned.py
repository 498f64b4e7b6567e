"""A trained generator behind the :class:`~srcurvann.inpaint.base.Inpainter` interface."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from srcurvann.inpaint.base import Inpainter


class LearnedInpainter(Inpainter):
    def __init__(self, arch: str, G, device, batch: int = 16):
        self.name, self.G, self.device, self.batch = arch, G.eval(), device, batch

    @classmethod
    def load(cls, path, *, expect_arch: str | None = None, device=None):
        """Load ``model.pt`` (from the train stage) with ``weights_only=True`` and strict keys."""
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
        G, _, _, _ = build(ck["arch"], ck.get("generator"))
        load_state(G, ck["state_dict"], path, "generator")
        dev = torch.device(device or ("cuda" if torch.cuda.is_available() else "cpu"))
        return cls(ck["arch"], G.to(dev), dev)

    @torch.no_grad()
    def _fill(self, images, hole, valid):
        from srcurvann.inpaint.nets.common import net_input

        out = []
        for i in range(0, len(images), self.batch):
            x = torch.from_numpy(images[i:i + self.batch].transpose(0, 3, 1, 2).copy()).float() / 255
            m = torch.from_numpy(hole[i:i + self.batch, None].astype(np.float32))
            y = self.G(net_input(x.to(self.device), m.to(self.device))).float().clamp(0, 1)
            out.append(np.rint(y.cpu().numpy().transpose(0, 2, 3, 1) * 255).astype(np.uint8))
        return np.concatenate(out)

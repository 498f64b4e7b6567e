"""Several trained scalar networks as one image source: their mean, and a per-hole gate on their
agreement that needs no ground truth.

**Ensemble.** The completed ``t`` image is the mean of the members' (networks trained from
different seeds make partly independent errors, which averaging cancels).

**Agreement gate.** Where the members disagree about a hole, none of them knows it: the gate
measures, over the hole's pixels, the members' spread about their mean relative to the size of
the correction the mean makes, ``r = mean|p_i - p| / mean|p - t|`` (``t`` the rendering, i.e.
the fill's own curvature), and keeps the fraction ``w = clip((hi - r) / (hi - lo), 0, 1)`` of the
correction: ``t + w (p - t)``. ``w = 0`` is the identity source, which leaves the fill where Liepa
put it up to the fairing (never worse than Liepa on the dev set). ``gate = None`` is the plain
mean. The last call's figures are kept in :attr:`Ensemble.last` (per image: ``agreement`` r and
``weight`` w) for the repair's per-hole record.

An ensemble ships as one model file: ``{"arch", "generator", "members": [state dicts], "gate":
[lo, hi] or None}`` (:func:`pack`), which :func:`srcurvann.inpaint.factory.get_inpainter` and
``srcurvann repair --checkpoint`` load like any model file.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from srcurvann.inpaint.base import Inpainter


class Ensemble(Inpainter):
    scalar = True

    def __init__(self, members, *, gate=None, name: str | None = None):
        if not members:
            raise ValueError("an ensemble needs at least one member")
        if any(not getattr(m, "scalar", False) for m in members):
            raise ValueError("ensemble members must be scalar (t) networks")
        self.members = list(members)
        self.gate = None if gate is None else (float(gate[0]), float(gate[1]))
        if self.gate is not None and not self.gate[0] < self.gate[1]:
            raise ValueError(f"ensemble gate {gate}: need lo < hi")
        self.name = name or members[0].name
        self.last = []

    @classmethod
    def load(cls, paths, *, expect_arch: str | None = None, gate=None, device=None):
        """An ensemble of the model files ``paths`` (each loaded with ``weights_only=True``)."""
        from srcurvann.inpaint.learned import LearnedInpainter

        members = [LearnedInpainter.load(p, expect_arch=expect_arch, device=device)
                   for p in paths]
        return cls(members, gate=gate)

    def _fill_t(self, t, hole, valid):
        preds = np.stack([np.asarray(m._fill_t(t, hole, valid), np.float64)
                          for m in self.members])                       # (k, B, H, W)
        mean = preds.mean(0)
        self.last = []
        if self.gate is None and len(self.members) == 1:
            return mean
        out = mean.copy()
        for b in range(len(t)):
            h = hole[b] & valid[b]
            if not h.any():
                self.last.append({"agreement": 0.0, "weight": 1.0})
                continue
            spread = float(np.abs(preds[:, b][:, h] - mean[b][h]).mean())
            corr = float(np.abs(mean[b][h] - t[b][h]).mean())
            r = spread / max(corr, 1e-9)
            w = 1.0
            if self.gate is not None:
                lo, hi = self.gate
                w = float(np.clip((hi - r) / (hi - lo), 0.0, 1.0))
                out[b] = t[b] + w * (mean[b] - t[b])
            self.last.append({"agreement": round(r, 4), "weight": round(w, 4)})
        return out


def pack(paths, out, *, gate=None) -> None:
    """Write the model files ``paths`` (one architecture, the same sizes) as one ensemble file."""
    import io

    import torch

    from srcurvann.core.atomic import write_bytes

    cks = [torch.load(p, map_location="cpu", weights_only=True) for p in paths]
    arch, gen = cks[0]["arch"], cks[0].get("generator")
    for p, ck in zip(paths, cks):
        if ck["arch"] != arch or ck.get("generator") != gen:
            raise ValueError(f"{p}: another architecture or size than {paths[0]}")
    obj = {"arch": arch, "generator": gen, "members": [ck["state_dict"] for ck in cks],
           "state_dict": cks[0]["state_dict"], "gate": list(gate) if gate is not None else None,
           "discriminator": cks[0].get("discriminator"), "D": cks[0].get("D", {}),
           "sources": [Path(p).name for p in paths], "step": cks[0].get("step")}
    buf = io.BytesIO()
    torch.save(obj, buf)
    write_bytes(out, buf.getvalue())

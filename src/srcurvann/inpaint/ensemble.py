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

**Self-check gate** (``check="self"``; one member is enough). Where the truth is known, on the
ring of known pixels around the hole (``band`` pixels wide), a residual network should return its
input; its error there, ``e = mean|p - t|`` over that ring, is its noise level on this image.
A hole correction that is not well above it is not to be trusted: the gate's statistic is then
``r = e / mean|p - t|`` over the hole, with the same ``lo``/``hi`` ramp: a correction that is
small against the network's own noise is not trusted.

**Routing by hole size.** ``small`` (another :class:`Ensemble`) serves the holes of at most
``small_edges`` boundary edges, and the holes whose boundary's diameter is at most
``small_diameter`` of the mesh's bounding-box diagonal however many edges they have
(:meth:`for_hole`; the repair's image source asks with the ROI's boundary). A prior trained on
many small holes is better there and worse on large ones. The edge count alone depends on the
mesh's density (the same small hole in a scan subdivided once has twice the edges), so the
diameter keeps a small hole small at every resolution.

**Scale.** After each call, :attr:`last_scale` holds the mean prediction's per-pixel Laplace
scale (:func:`combined_scale`: the members' own scale heads and their disagreement), which the
repair's confidence weighting reads (:class:`srcurvann.roi.source.Confident`).

**Gain.** ``gain`` g scales the (gated) correction: ``t + g w (p - t)``. A network trained on
the L1 of the image regresses toward the median of what it cannot tell apart and so shrinks its
corrections; the repair's deformation rewards their full size. ``gain = 1`` is the plain mean.

An ensemble ships as one model file: ``{"arch", "generator", "members": [state dicts], "gain",
"check", "gate": [lo, hi] or None}`` (and ``"small"``, ``"small_edges"`` when it routes) (:func:`srcurvann.inpaint.modelfile.pack`), which
:func:`srcurvann.inpaint.factory.load_model` and ``srcurvann repair --checkpoint`` load like any
model file.
"""
from __future__ import annotations

import numpy as np
from scipy import ndimage

from srcurvann.inpaint.base import Inpainter


CHECKS = ("agreement", "self")


def combined_scale(scales, preds):
    """The Laplace scale ``b`` (B,H,W) of the members' mean prediction: the law of total
    variance over the members, ``2 b^2 = mean_i 2 b_i^2 + var_i p_i`` (a Laplace law of scale
    ``b`` has variance ``2 b^2``), from each member's own scale ``scales[i]`` (B,H,W; None for a
    member without a scale head, which then adds its disagreement only) and the members'
    predictions ``preds`` (k,B,H,W). None when no member has a scale and there is one member.

    Why: seeds that disagree about a pixel are a second, independent sign that none of them
    knows it; the total variance counts both without a parameter."""
    have = [np.asarray(b, np.float64) for b in scales if b is not None]
    if not have and len(preds) < 2:
        return None
    var = preds.var(0) if len(preds) > 1 else 0.0
    own = np.mean([b * b for b in have], 0) if have else 0.0
    return np.sqrt(own + 0.5 * var)


class Ensemble(Inpainter):
    scalar = True

    def __init__(self, members, *, gate=None, gain: float = 1.0, check: str = "agreement",
                 band: int = 6, small: "Ensemble | None" = None, small_edges: int = 0,
                 small_diameter: float = 0.0, name: str | None = None):
        if not members:
            raise ValueError("an ensemble needs at least one member")
        if any(not getattr(m, "scalar", False) for m in members):
            raise ValueError("ensemble members must be scalar (t) networks")
        if any(m.field != "curvature" for m in members):
            raise ValueError("ensemble members must predict curvature (an offset network is "
                             "used alone)")
        self.members = list(members)
        self.gate = None if gate is None else (float(gate[0]), float(gate[1]))
        if self.gate is not None and not self.gate[0] < self.gate[1]:
            raise ValueError(f"ensemble gate {gate}: need lo < hi")
        if check not in CHECKS:
            raise ValueError(f"unknown ensemble check '{check}' (expected one of {CHECKS})")
        if check == "agreement" and gate is not None and len(members) < 2:
            raise ValueError("an agreement gate needs at least two members")
        self.check, self.band = check, int(band)
        self.stat = "agreement" if check == "agreement" else "noise"   # the record's key
        self.gain = float(gain)
        self.small, self.small_edges = small, int(small_edges)
        self.small_diameter = float(small_diameter)
        if not self.gain > 0:
            raise ValueError(f"ensemble gain {gain}: need a positive gain")
        self.name = name or members[0].name
        self.last = []

    @property
    def routes(self) -> bool:
        return self.small is not None

    def for_hole(self, edges: int, diameter: float | None = None) -> "Ensemble":
        """The ensemble that serves a hole of ``edges`` boundary edges whose boundary's diameter
        is ``diameter`` (a fraction of the mesh's bounding-box diagonal; None: unknown)."""
        if self.small is not None and (edges <= self.small_edges or (
                diameter is not None and diameter <= self.small_diameter)):
            return self.small
        return self

    def _fill_t(self, t, hole, valid):
        preds = np.stack([np.asarray(m._fill_t(t, hole, valid), np.float64)
                          for m in self.members])                       # (k, B, H, W)
        mean = preds.mean(0)
        self.last_scale = combined_scale([getattr(m, "last_scale", None) for m in self.members],
                                         preds)
        self.last = []
        if self.gate is None and len(self.members) == 1 and self.gain == 1.0:
            return mean
        out = mean.copy()
        for b in range(len(t)):
            h = hole[b] & valid[b]
            if not h.any():
                self.last.append({self.stat: 0.0, "weight": 1.0})
                continue
            corr = float(np.abs(mean[b][h] - t[b][h]).mean())
            if self.check == "self":
                ring = ndimage.binary_dilation(h, iterations=self.band) & valid[b] & ~h
                spread = float(np.abs(mean[b][ring] - t[b][ring]).mean()) if ring.any() else 0.0
            else:
                spread = float(np.abs(preds[:, b][:, h] - mean[b][h]).mean())
            r = spread / max(corr, 1e-9)
            w = 1.0
            if self.gate is not None:
                lo, hi = self.gate
                w = float(np.clip((hi - r) / (hi - lo), 0.0, 1.0))
            if self.gate is not None or self.gain != 1.0:
                out[b] = t[b] + self.gain * w * (mean[b] - t[b])
            self.last.append({self.stat: round(r, 4), "weight": round(w, 4)})
        return out

"""One ``Inpainter`` interface for every method, so later stages take a method by name.

An inpainter maps a batch of curvature images with hole masks to completed images:

    out = inpainter(images, masks, valid)

``images`` (B,H,W,3) uint8 RGB, ``masks`` (B,H,W) bool (True = hole), ``valid`` (B,H,W) bool (True
= inside the patch). The result is (B,H,W,3) uint8 and always a composite: pixels outside
``masks & valid`` are returned unchanged, so known surface is never altered.

Names: ``lama``, ``aot`` (and any other architecture in :mod:`srcurvann.inpaint.nets`) load a
generator checkpoint; ``biharmonic``, ``telea``, ``ns`` are classical and need none.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

CLASSICAL = ("biharmonic", "telea", "ns")


class Inpainter:
    """Base class: subclasses implement :meth:`_fill` on one batch."""

    name = "?"

    def __call__(self, images, masks, valid):
        images = np.asarray(images, dtype=np.uint8)
        masks = np.asarray(masks, dtype=bool)
        valid = np.asarray(valid, dtype=bool)
        single = images.ndim == 3
        if single:
            images, masks, valid = images[None], masks[None], valid[None]
        if images.shape[:3] != masks.shape or masks.shape != valid.shape or images.shape[-1] != 3:
            raise ValueError(f"{self.name}: expected (B,H,W,3) images and (B,H,W) masks, got "
                             f"{images.shape}, {masks.shape}, {valid.shape}")
        hole = masks & valid
        filled = np.asarray(self._fill(images, hole, valid), dtype=np.uint8)
        out = np.where(hole[..., None], filled, images)
        return out[0] if single else out

    def _fill(self, images, hole, valid):  # pragma: no cover - interface
        raise NotImplementedError


def available():
    """Every method name ``get_inpainter`` knows."""
    from srcurvann.inpaint.nets import ARCHS

    return tuple(ARCHS) + CLASSICAL


def get_inpainter(name: str, *, checkpoint=None, device=None) -> Inpainter:
    """The inpainter called ``name``.

    Parameters
    ----------
    name : str
        One of :func:`available`.
    checkpoint : path-like, optional
        For learned methods: a ``model.pt`` written by the train stage (default
        ``models/NAME/model.pt``).
    device : str, optional
        ``cuda``/``cpu``; default: CUDA when available.
    """
    if name in CLASSICAL:
        from srcurvann.inpaint.classical import ClassicalInpainter

        return ClassicalInpainter(name)
    from srcurvann.inpaint.nets import ARCHS

    if name not in ARCHS:
        raise ValueError(f"unknown inpainter '{name}' (expected one of {available()})")
    from srcurvann.inpaint.learned import LearnedInpainter

    path = Path(checkpoint) if checkpoint is not None else Path("models") / name / "model.pt"
    return LearnedInpainter.load(path, expect_arch=name, device=device)

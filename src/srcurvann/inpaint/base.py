"""One ``Inpainter`` interface for every method, so later stages take a method by name.

An inpainter maps a batch of curvature images with hole masks to completed images:

    out = inpainter(images, masks, valid)

``images`` (B,H,W,3) uint8 RGB, ``masks`` (B,H,W) bool (True = hole), ``valid`` (B,H,W) bool (True
= inside the patch). The result is (B,H,W,3) uint8 and always a composite: pixels outside
``masks & valid`` are returned unchanged, so known surface is never altered.

Inpainters that work on the scalar colormap parameter (``scalar = True``: the classical ones and
the scalar networks) also complete ``t`` images directly, without the 8-bit colormap round trip:

    t_out = inpainter.complete_t(t, masks, valid)      # (B,H,W) float in [0, 1]

An inpainter that knows how wrong it may be (a network with a scale head, an ensemble) leaves
``last_scale``, the per-pixel Laplace scale ``b`` of its last ``complete_t`` (B,H,W): the
expected absolute error of each completed pixel; None where it has no such estimate.

Names: ``lama``, ``aot`` (and any other architecture in :mod:`srcurvann.inpaint.nets`) load a
generator checkpoint; ``biharmonic``, ``telea``, ``ns`` are classical and need none;
``identity`` returns its input (the neutral source of a repair). The factory that picks one by
name, :func:`srcurvann.inpaint.factory.get_inpainter`, sits above both implementations.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

CLASSICAL = ("biharmonic", "telea", "ns", "identity")
# the numbers of test-time dihedral views (srcurvann.inpaint.views), here so that the command's
# argument parser and the settings check them without importing torch
VIEWS = (1, 2, 4, 8)
# weights trained by the project and shipped with the package (see models/MODEL_CARD.md)
SHIPPED = Path(__file__).resolve().parents[1] / "models"


def shipped_model(arch: str = "curvunet"):
    """The shipped checkpoint of ``arch`` (``srcurvann/models/ARCH.pt``), or None."""
    p = SHIPPED / f"{arch}.pt"
    return p if p.is_file() else None


class Inpainter:
    """Base class: subclasses implement :meth:`_fill` on one batch."""

    name = "?"
    scalar = False            # True: also completes t images (:meth:`complete_t`)
    last = ()                 # per image of the last call: a gate's record (ensembles)
    routes = False            # True: :meth:`for_hole` may hand a hole to another inpainter
    render = None             # the model file's render contract (modelfile.render_contract)
    source_file = None        # the model file it was loaded from
    last_scale = None         # (B,H,W) predicted Laplace scale of the last call's t images, or None
    field = "curvature"       # what it completes; "offset": a network of offsets (learned.py)

    def for_hole(self, edges: int, diameter: float | None = None) -> "Inpainter":
        """The inpainter that serves a hole of ``edges`` boundary edges whose boundary's diameter
        is ``diameter`` (a fraction of the bounding-box diagonal): itself, unless it routes
        holes by size (:class:`srcurvann.inpaint.ensemble.Ensemble`)."""
        return self

    @staticmethod
    def _batch(x, masks, valid, ndim):
        x, masks, valid = np.asarray(x), np.asarray(masks, dtype=bool), np.asarray(valid, dtype=bool)
        single = x.ndim == ndim - 1
        if single:
            x, masks, valid = x[None], masks[None], valid[None]
        return x, masks, valid, single

    def complete_t(self, t, masks, valid):
        """Complete ``(B,H,W)`` (or one ``(H,W)``) float ``t`` images; a composite like
        :meth:`__call__` (``t`` outside ``masks & valid`` is returned unchanged)."""
        if not self.scalar:
            raise TypeError(f"{self.name}: works on RGB images only")
        t, masks, valid, single = self._batch(np.asarray(t, np.float64), masks, valid, 3)
        if t.shape != masks.shape or masks.shape != valid.shape:
            raise ValueError(f"{self.name}: expected (B,H,W) t images and masks, got {t.shape}, "
                             f"{masks.shape}, {valid.shape}")
        hole = masks & valid
        out = np.where(hole, np.asarray(self._fill_t(t, hole, valid), np.float64), t)
        return out[0] if single else out

    def _fill_t(self, t, hole, valid):  # pragma: no cover - interface
        raise NotImplementedError

    def __call__(self, images, masks, valid):
        images, masks, valid, single = self._batch(np.asarray(images, np.uint8), masks, valid, 4)
        if images.shape[:3] != masks.shape or masks.shape != valid.shape or images.shape[-1] != 3:
            raise ValueError(f"{self.name}: expected (B,H,W,3) images and (B,H,W) masks, got "
                             f"{images.shape}, {masks.shape}, {valid.shape}")
        hole = masks & valid
        filled = np.asarray(self._fill(images, hole, valid), dtype=np.uint8)
        out = np.where(hole[..., None], filled, images)
        return out[0] if single else out

    def _fill(self, images, hole, valid):  # pragma: no cover - interface
        raise NotImplementedError


def model_file(models, name: str) -> Path:
    """Architecture ``name``'s model in folder ``models``: ``models/NAME/model.pt`` (the train
    stage's layout), else ``models/NAME.pt`` (the shipped weights' layout, so
    ``src/srcurvann/models`` works as a models folder), else the first, for the error message."""
    nested, flat = Path(models) / name / "model.pt", Path(models) / f"{name}.pt"
    return flat if not nested.is_file() and flat.is_file() else nested

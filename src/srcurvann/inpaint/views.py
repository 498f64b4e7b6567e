"""Test-time dihedral views: a scalar inpainter's completion, or an offset network's prediction,
averaged over rotated and flipped copies of its input.

A hole's image is a disk parametrization whose rotation and reflection are arbitrary (the
boundary map's start vertex and the loop's direction), and the networks are trained with a
random one of the 8 dihedral transforms per sample, so each transform is an equally valid view
of the same hole. A trained network is only approximately equivariant: its prediction differs
from view to view by an error of its own, and the mean over views cancels part of it, as an
ensemble of networks would, at the cost of one more inference per view.

``views`` picks the first transforms of :data:`ORDER`: 2 adds the mirror image, 4 the half
turn of both, 8 all of them.
"""
from __future__ import annotations

import numpy as np

from srcurvann.data import dihedral
from srcurvann.inpaint.base import VIEWS, Inpainter  # noqa: F401 (VIEWS: its home is base)
from srcurvann.inpaint.ensemble import combined_scale

# transforms of srcurvann.data.dihedral (0-3: quarter turns; 4-7: a mirror, then the turns),
# ordered so that the first 2, 4 or 8 are closed groups: identity, mirror, half turn, ...
ORDER = (0, 4, 2, 6, 1, 5, 3, 7)


def undo_dihedral(a, k: int):
    """The inverse of ``srcurvann.data.dihedral(a, k)`` on the last two axes of ``a``."""
    a = a[..., ::-1] if k >= 4 else a
    return np.ascontiguousarray(np.rot90(a, -(k % 4), axes=(-2, -1)))


class DihedralViews(Inpainter):
    """``inner``'s ``t`` completion averaged over ``views`` dihedral transforms of its input.

    Every view of a batch goes to ``inner`` in one call, so a network sees ``B * views``
    images at once. Routing by hole size (:meth:`for_hole`) is ``inner``'s; ``last`` holds
    ``inner``'s record of the untransformed view, and ``last_scale`` the views' combined scale
(:func:`~srcurvann.inpaint.ensemble.combined_scale`: the inner scale and the views' spread).

    Parameters
    ----------
    inner : Inpainter
        A scalar inpainter (``scalar = True``).
    views : int
        1, 2, 4 or 8 (:data:`VIEWS`); 1 returns ``inner``'s completion unchanged.
    """

    scalar = True

    def __init__(self, inner: Inpainter, views: int):
        if not getattr(inner, "scalar", False):
            raise ValueError(f"{inner.name}: dihedral views need a scalar (t) inpainter")
        if views not in VIEWS:
            raise ValueError(f"views must be one of {VIEWS} (got {views})")
        self.inner, self.views = inner, int(views)
        self.name, self.render = inner.name, inner.render
        self.source_file = inner.source_file
        self.last = ()

    @property
    def routes(self) -> bool:
        return self.inner.routes

    def for_hole(self, edges: int, diameter: float | None = None) -> "DihedralViews":
        served = self.inner.for_hole(edges, diameter)
        return self if served is self.inner else DihedralViews(served, self.views)

    @property
    def field(self) -> str:
        return getattr(self.inner, "field", "curvature")

    def complete_field(self, x, hole, valid):
        """An offset network's prediction ``(H, W)`` averaged over the views of its input ``x``
        ``(H, W)`` and masks (``inner.complete_field``'s contract); ``last_scale`` the views'
        combined scale ``(H, W)``. An offset is a scalar on the surface, so a transformed view's
        prediction is transformed back and nothing else."""
        batch = (np.asarray(a)[None] for a in (x, hole, valid))
        out = self._over_views(self.inner._fill_field, *batch)
        if self.last_scale is not None:
            self.last_scale = self.last_scale[0]
        return out[0]

    def _fill_t(self, t, hole, valid):
        out = self._over_views(self.inner._fill_t, t, hole, valid)
        self.last = tuple(self.inner.last[:len(t)]) if self.inner.last else ()
        return out

    def _over_views(self, fill, x, hole, valid):
        """``fill`` (an inner batch method, ``(B, H, W)`` in and out) over every view of the
        batch in one call, each prediction transformed back; the mean ``(B, H, W)``, with
        ``last_scale`` the views' combined scale."""
        ks = ORDER[:self.views]
        B = len(x)
        stack = [np.concatenate([dihedral(a, k) for k in ks]) for a in (x, hole, valid)]
        pred = np.asarray(fill(*stack), np.float64)                       # (views * B, H, W)
        back = np.stack([undo_dihedral(pred[j * B:(j + 1) * B], k) for j, k in enumerate(ks)])
        scale = getattr(self.inner, "last_scale", None)
        own = [None] if scale is None else [undo_dihedral(np.asarray(scale)[j * B:(j + 1) * B], k)
                                            for j, k in enumerate(ks)]
        self.last_scale = combined_scale(own, back)
        return back.mean(0)

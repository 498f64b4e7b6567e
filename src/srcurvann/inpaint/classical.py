"""Classical inpainters: biharmonic (scikit-image), Telea and Navier-Stokes (OpenCV), and the
identity.

They work on the decoded colormap parameter ``t`` (a scalar), not on the rainbow RGB: blending
two rainbow colors leaves the colormap curve (red and blue blend to purple), and decoding such a
color gives curvature that was never there. So an RGB image is decoded (:func:`color_to_t`), the
scalar is inpainted, and the result colored again; a repair that has the rendered ``t`` image
(:meth:`Inpainter.complete_t`) skips the 8-bit round trip altogether. Pixels outside the patch
are first replaced by their nearest known patch pixel, so no method blends the background into
the hole at the patch border; then the hole is filled. OpenCV's methods take ``radius`` = 5
pixels of context (``cv2.inpaint``'s ``inpaintRadius``, on a 16-bit single-channel image).

``identity`` returns its input unchanged: in a repair it is the neutral image source (the target
is the fill's own curvature, so the deformation must leave the fill where it is). It has no row
in the image table, where it would copy the test image's hidden pixels.
"""
from __future__ import annotations

import numpy as np
from scipy.ndimage import distance_transform_edt

from srcurvann.core.extras import require
from srcurvann.images.colormap import color_to_t, t_to_color
from srcurvann.images.render import T_SCALE
from srcurvann.inpaint.base import CLASSICAL, Inpainter

# the pipeline extra's package each classical method imports (srcurvann.core.extras)
NEEDS = {"biharmonic": ("skimage",), "telea": ("cv2",), "ns": ("cv2",)}


def fill_outside(image, known):
    """Copy into every unknown pixel the value of its nearest known pixel."""
    if known.all() or not known.any():
        return image
    _, (ri, ci) = distance_transform_edt(~known, return_indices=True)
    return image[ri, ci]


class ClassicalInpainter(Inpainter):
    scalar = True

    def __init__(self, name: str, radius: int = 5):
        if name not in CLASSICAL:
            raise ValueError(f"unknown classical inpainter '{name}' (expected one of {CLASSICAL})")
        if name in NEEDS:                     # before any work: a missing extra is one line
            require(f"the {name} inpainter", NEEDS[name])
        self.name, self.radius = name, radius

    def _one_t(self, t, hole, valid):
        """Inpaint one float ``t`` image (H, W) inside ``hole``."""
        if not hole.any() or self.name == "identity":
            return t
        known = valid & ~hole
        base = fill_outside(np.asarray(t, np.float64), known)
        if self.name == "biharmonic":
            from skimage.restoration import inpaint_biharmonic

            return inpaint_biharmonic(base, hole)
        import cv2

        flag = cv2.INPAINT_TELEA if self.name == "telea" else cv2.INPAINT_NS
        # 16-bit: OpenCV's Telea returns garbage on float32 images (seen with 4.x)
        u16 = np.rint(np.clip(base, 0.0, 1.0) * T_SCALE).astype(np.uint16)
        out = cv2.inpaint(u16, hole.astype(np.uint8), self.radius, flag)
        return out.astype(np.float64) / T_SCALE

    def _fill_t(self, t, hole, valid):
        return np.stack([np.clip(self._one_t(i, h, v), 0.0, 1.0)
                         for i, h, v in zip(t, hole, valid)])

    def _fill(self, images, hole, valid):
        if self.name == "identity":
            return images
        return t_to_color(self._fill_t(color_to_t(images), hole, valid))

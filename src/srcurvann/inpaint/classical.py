"""Classical inpainters: biharmonic (scikit-image), Telea and Navier-Stokes (OpenCV).

They work on the RGB image, as the paper's general-purpose comparisons do. Pixels outside the
patch (black background) are first replaced by their nearest known patch pixel, so no method
blends the background into the hole at the patch border; then the hole is filled. OpenCV's
methods take ``radius`` = 5 pixels of context (``cv2.inpaint``'s ``inpaintRadius``).
"""
from __future__ import annotations

import numpy as np
from scipy.ndimage import distance_transform_edt

from srcurvann.inpaint.base import CLASSICAL, Inpainter


def fill_outside(image, known):
    """Copy into every unknown pixel the value of its nearest known pixel."""
    if known.all() or not known.any():
        return image
    _, (ri, ci) = distance_transform_edt(~known, return_indices=True)
    return image[ri, ci]


class ClassicalInpainter(Inpainter):
    def __init__(self, name: str, radius: int = 5):
        if name not in CLASSICAL:
            raise ValueError(f"unknown classical inpainter '{name}' (expected one of {CLASSICAL})")
        self.name, self.radius = name, radius

    def _one(self, img, hole, valid):
        if not hole.any():
            return img
        known = valid & ~hole
        base = fill_outside(img, known)     # background and hole take the nearest known pixel
        if self.name == "biharmonic":
            from skimage.restoration import inpaint_biharmonic

            out = inpaint_biharmonic(base.astype(np.float64) / 255.0, hole, channel_axis=-1)
            return np.clip(np.rint(out * 255.0), 0, 255).astype(np.uint8)
        import cv2

        flag = cv2.INPAINT_TELEA if self.name == "telea" else cv2.INPAINT_NS
        return cv2.inpaint(np.ascontiguousarray(base), hole.astype(np.uint8), self.radius, flag)

    def _fill(self, images, hole, valid):
        return np.stack([self._one(i, h, v) for i, h, v in zip(images, hole, valid)])

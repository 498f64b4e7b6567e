"""The normalized frame every stage works in: bounding-box center at the origin, diagonal 1."""
from __future__ import annotations

import numpy as np


def normalize(V):
    """Center on the bounding-box center and scale the box diagonal to 1.

    Parameters
    ----------
    V : (n,3) float array

    Returns
    -------
    Vn : (n,3) float64 array, ``(V - center) * scale``
    center : (3,) float64 array
    scale : float; the original frame is ``Vn / scale + center``
    """
    V = np.asarray(V, dtype=np.float64)
    lo, hi = V.min(0), V.max(0)
    center = (lo + hi) / 2.0
    scale = 1.0 / float(np.linalg.norm(hi - lo))
    return (V - center) * scale, center, scale

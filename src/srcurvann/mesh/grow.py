"""Growing vertex sets ring by ring over a mesh: the shared step of the benchmark holes
(:mod:`srcurvann.dataset.perforate`) and the training-image hole masks
(:mod:`srcurvann.images.masks`)."""
from __future__ import annotations

import numpy as np


def grow_holes(V, A, seeds, target: int):
    """Grow every seed ring by ring over adjacency ``A`` until ``target`` vertices are selected.

    Returns
    -------
    label : (n,) int64 array, the hole of each selected vertex (index into ``seeds``), -1 elsewhere.
    """
    n = len(V)
    label = np.full(n, -1, dtype=np.int64)
    label[seeds] = np.arange(len(seeds))
    count = len(np.unique(seeds))
    while count < target:
        sel = label >= 0
        # the hole each ring vertex joins: the lowest-numbered selected neighbor's hole
        ring_of = np.full(n, -1, dtype=np.int64)
        for h in range(len(seeds) - 1, -1, -1):
            touch = (A @ (label == h).astype(np.float64)) > 0
            ring_of[touch & ~sel] = h
        ring = np.flatnonzero(ring_of >= 0)
        if len(ring) == 0:
            break
        need = target - count
        if len(ring) > need:
            dist = np.sum((V[ring] - V[seeds[ring_of[ring]]]) ** 2, axis=1)
            ring = ring[np.lexsort((ring, dist))[:need]]
        label[ring] = ring_of[ring]
        count += len(ring)
    return label

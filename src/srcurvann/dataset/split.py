"""Model-level train/val/test split.

Each model gets a stable pseudo-random rank from ``sha256(seed:name)``; the lowest ranks are the
test models, the next the validation models, the rest training. Ranks do not depend on the other
models, so adding a model to the data set moves at most the boundary models between splits, and the
split is the same on every machine. Counts are ``round(fraction * n)``, with at least one test
(and one validation) model whenever the fraction is positive and there are two or more models.
"""
from __future__ import annotations

import numpy as np

from srcurvann.core.seeding import stable_unit

SPLITS = ("train", "val", "test")


def assign_splits(names, *, test_fraction: float, val_fraction: float, seed: int) -> dict:
    """Map each model name to ``"train"``, ``"val"`` or ``"test"``.

    Parameters
    ----------
    names : sequence of str
    test_fraction : float in [0, 1]
        Share of all models held out for testing (the benchmark).
    val_fraction : float in [0, 1]
        Share of the remaining models used for validation images.
    seed : int
    """
    for key, val in (("test_fraction", test_fraction), ("val_fraction", val_fraction)):
        if not 0.0 <= val <= 1.0:
            raise ValueError(f"split.{key} must lie in [0, 1], got {val}")
    names = sorted(set(names))
    n = len(names)
    ranked = sorted(names, key=lambda s: (stable_unit(seed, s), s))

    def count(frac, total):
        k = int(np.floor(frac * total + 0.5))
        if frac > 0 and total >= 2:
            k = max(k, 1)
        return min(k, total)

    n_test = count(test_fraction, n)
    n_val = count(val_fraction, n - n_test)
    out = {}
    for i, name in enumerate(ranked):
        out[name] = "test" if i < n_test else ("val" if i < n_test + n_val else "train")
    return out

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


def source_group(name: str, pattern: str) -> str:
    """The source group of model ``name``: the match of the regular expression ``pattern`` at the
    start of the name (its first group when it has one), else the whole name."""
    import re

    m = re.match(pattern, name)
    if m is None or not m.group(0):
        return name
    return m.group(1) if m.groups() and m.group(1) else m.group(0)


def source_folds(names, *, k: int, pattern: str, seed: int) -> dict:
    """Map each model name to ``(group, fold)``, ``fold`` in ``0 .. k-1``, for cross-validation by
    source: every model of a group (:func:`source_group`: a collection, or a class within one)
    lands in the same fold, so a fold's shapes are unlike the other folds' and a model trained on
    the others never saw its collection. Groups are dealt largest first (ties by a stable rank
    from ``seed``) to the fold holding the fewest models so far (ties: the lowest fold), which
    balances the folds' sizes as far as whole groups allow.

    Raises
    ------
    ValueError
        For ``k < 2`` or fewer groups than folds.
    """
    names = sorted(set(names))
    groups = {}
    for n in names:
        groups.setdefault(source_group(n, pattern), []).append(n)
    if k < 2 or len(groups) < k:
        raise ValueError(f"folds: {k} folds of {len(groups)} source groups (need k >= 2 and at "
                         f"least k groups; see folds.pattern)")
    order = sorted(groups, key=lambda g: (-len(groups[g]), stable_unit(seed, g), g))
    size = [0] * k
    out = {}
    for g in order:
        f = min(range(k), key=lambda i: (size[i], i))
        size[f] += len(groups[g])
        out.update({n: (g, f) for n in groups[g]})
    return out

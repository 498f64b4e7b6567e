"""Independent, order-free random streams derived from the params seed.

Every random decision takes a ``numpy.random.Generator`` made by :func:`rng_for` from the global
seed and string keys (stage name, model name, ...). Streams for different keys are independent,
so the perforation holes of a model never repeat its training masks, and a model's stream does not
depend on which other models are in the data set or in what order workers process them.
"""
from __future__ import annotations

import hashlib

import numpy as np


def _words(key) -> list[int]:
    digest = hashlib.sha256(str(key).encode("utf-8")).digest()
    return [int.from_bytes(digest[i:i + 4], "little") for i in range(0, 16, 4)]


def rng_for(seed: int, *keys) -> np.random.Generator:
    """A generator seeded by ``seed`` and the string form of each key.

    Parameters
    ----------
    seed : int
        The params seed.
    *keys : str or int
        Stream names, e.g. ``("perforate", "bunny")``.
    """
    entropy = [int(seed) & 0xFFFFFFFF]
    for key in keys:
        entropy.extend(_words(key))
    return np.random.default_rng(np.random.SeedSequence(entropy))


def stable_unit(seed: int, key) -> float:
    """A deterministic number in [0, 1) for ``(seed, key)``; used to rank models for splits."""
    digest = hashlib.sha256(f"{int(seed)}:{key}".encode("utf-8")).digest()
    return int.from_bytes(digest[:8], "little") / 2.0**64

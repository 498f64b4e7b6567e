"""The inpainter factory: an :class:`~srcurvann.inpaint.base.Inpainter` by name, classical
(:mod:`.classical`) or learned (:mod:`.learned`). It sits above the interface and both
implementations, so none of them imports another's module."""
from __future__ import annotations

from pathlib import Path

from srcurvann.inpaint.base import CLASSICAL, Inpainter, model_file  # noqa: F401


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
        :func:`model_file` of ``models``).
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

    path = Path(checkpoint) if checkpoint is not None else model_file("models", name)
    return LearnedInpainter.load(path, expect_arch=name, device=device)

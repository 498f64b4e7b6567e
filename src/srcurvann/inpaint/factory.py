"""The inpainter factory: an :class:`~srcurvann.inpaint.base.Inpainter` by name, classical
(:mod:`.classical`) or learned (:mod:`.learned`, :mod:`.ensemble`), and the loader of model files
(:mod:`.modelfile`). It sits above the interface and every implementation, so none of them
imports another's module."""
from __future__ import annotations

from pathlib import Path

from srcurvann.inpaint.base import CLASSICAL, Inpainter, model_file  # noqa: F401


def available():
    """Every method name ``get_inpainter`` knows."""
    from srcurvann.inpaint.nets import ARCHS

    return tuple(ARCHS) + CLASSICAL


def load_model(path, *, expect_arch: str | None = None, device=None) -> Inpainter:
    """The inpainter of one model file (strict keys, ``weights_only=True``): a
    :class:`~srcurvann.inpaint.learned.LearnedInpainter`, or for an ensemble file an
    :class:`~srcurvann.inpaint.ensemble.Ensemble` of its members (and its small-hole members).

    Raises
    ------
    CheckpointError
        The file is missing, unreadable, of another architecture, or its weights do not fit.
    """
    import torch

    from srcurvann.inpaint.ensemble import Ensemble
    from srcurvann.inpaint.learned import LearnedInpainter
    from srcurvann.inpaint.modelfile import load_state, read, render_contract
    from srcurvann.inpaint.nets import build

    path = Path(path)
    ck = read(path, expect_arch=expect_arch)
    dev = torch.device(device or ("cuda" if torch.cuda.is_available() else "cpu"))

    def nets(states, label):
        out = []
        for i, state in enumerate(states):
            G, _, _, _ = build(ck["arch"], ck.get("generator"))
            load_state(G, state, path, label.format(i=i))
            out.append(LearnedInpainter(ck["arch"], G.to(dev), dev))
        return out

    contract = render_contract(ck)
    views = int(ck.get("views", 1))
    if "members" not in ck:
        return _stamp(nets([ck["state_dict"]], "generator")[0], contract, path, views)
    small = None
    if ck.get("small"):                   # the members that serve small holes
        small = Ensemble(nets(ck["small"]["members"], "small member {i}"),
                         gain=ck["small"].get("gain", 1.0))
    return _stamp(Ensemble(nets(ck["members"], "member {i}"), gate=ck.get("gate"),
                           gain=ck.get("gain", 1.0), check=ck.get("check", "agreement"),
                           small=small, small_edges=ck.get("small_edges", 0),
                           small_diameter=ck.get("small_diameter", 0.0)), contract, path, views)


def _stamp(inpainter, contract, path, views: int = 1):
    """Record the file's render contract, path and views (``default_views``: what
    ``repair.views`` null takes) on the inpainter (and its small members)."""
    for inp in (inpainter, getattr(inpainter, "small", None)):
        if inp is not None:
            inp.render, inp.source_file, inp.default_views = contract, str(path), views
    return inpainter


def load_ensemble(paths, *, expect_arch: str | None = None, gate=None, gain: float = 1.0,
                  check: str = "agreement", device=None):
    """An :class:`~srcurvann.inpaint.ensemble.Ensemble` of the model files ``paths``."""
    from srcurvann.inpaint.ensemble import Ensemble

    members = [load_model(p, expect_arch=expect_arch, device=device) for p in paths]
    contracts = {str(m.render) for m in members}
    if len(contracts) > 1:
        raise ValueError(f"{', '.join(map(str, paths))}: members rendered differently ({contracts})")
    return _stamp(Ensemble(members, gate=gate, gain=gain, check=check), members[0].render,
                  "+".join(map(str, paths)))


def get_inpainter(name: str, *, checkpoint=None, device=None) -> Inpainter:
    """The inpainter called ``name``.

    Parameters
    ----------
    name : str
        One of :func:`available`.
    checkpoint : path-like, optional
        For learned methods: a model file (default :func:`model_file` of ``models``).
    device : str, optional
        ``cuda``/``cpu``; default: CUDA when available.
    """
    if name in CLASSICAL:
        from srcurvann.inpaint.classical import ClassicalInpainter

        return ClassicalInpainter(name)
    from srcurvann.inpaint.nets import ARCHS

    if name not in ARCHS:
        raise ValueError(f"unknown inpainter '{name}' (expected one of {available()})")
    path = Path(checkpoint) if checkpoint is not None else model_file("models", name)
    return load_model(path, expect_arch=name, device=device)

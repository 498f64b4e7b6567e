"""The model-file format: what the train stage writes and every inference loader reads.

A *model file* is a ``torch.save`` dict ``{"arch", "generator" (its size keywords),
"state_dict", ...}`` (the train stage adds the discriminator, step and fingerprints). An
*ensemble file* adds ``"members"`` (state dicts of one architecture and size), ``"gain"``,
``"check"``, ``"gate"`` and, when it routes holes by size, ``"small"`` (``{"members", "gain"}``),
``"small_edges"`` and ``"small_diameter"`` (:class:`srcurvann.inpaint.ensemble.Ensemble`).
A packed file (ensemble or offset network) also records ``"views"``, the dihedral views a repair
takes when ``repair.views`` is null.
Files are read with ``weights_only=True``: a model file runs no code when loaded.

**Render contract.** ``"render"``: ``{"image_size", "margin", "param", "transform", "scale"}``, the
settings the training images were rendered with (``patches.*`` and ``curvature.*``). A repair
shows the network images made the same way or refuses (:func:`render_contract`); a file without
one (older files, the classical sources) is not checked.

This module owns the format (read, check, pack, unpack); it imports no network and no
inpainter, so the trainer, the single-network inpainter and the ensemble share it without
importing one another.
"""
from __future__ import annotations

import io
from pathlib import Path

import torch

from srcurvann.core.atomic import write_bytes
from srcurvann.inpaint.base import VIEWS


class CheckpointError(ValueError):
    """A model file or checkpoint that cannot be read or does not fit; the message names the file
    and the reason."""


def save(path, obj: dict) -> None:
    """Write ``obj`` with ``torch.save``, atomically (temp file, then rename)."""
    buf = io.BytesIO()
    torch.save(obj, buf)
    write_bytes(path, buf.getvalue())


def read(path, *, expect_arch: str | None = None) -> dict:
    """The dict of a model or ensemble file, checked for the keys every loader needs.

    Raises
    ------
    CheckpointError
        No such file, not a readable ``torch.save`` file, no ``arch``/``state_dict``, or another
        architecture than ``expect_arch``.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such model file (train it with the train stage, "
                              f"or pass --checkpoint)")
    try:
        ck = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise CheckpointError(f"{path}: not a readable checkpoint: {exc}") from exc
    if not isinstance(ck, dict) or "arch" not in ck or "state_dict" not in ck:
        raise CheckpointError(f"{path}: not a srcurvann model file (needs arch, generator, "
                              f"state_dict)")
    if expect_arch is not None and ck["arch"] != expect_arch:
        raise CheckpointError(f"{path}: holds a '{ck['arch']}' model, '{expect_arch}' requested")
    return ck


RENDER_KEYS = ("image_size", "margin", "param", "transform", "scale")


def render_contract(ck: dict) -> dict | None:
    """The render contract a model file's dict records (module notes), or None."""
    r = ck.get("render")
    return None if r is None else {k: r[k] for k in RENDER_KEYS}


def with_render(path, render: dict, out) -> None:
    """``path`` written to ``out`` with the render contract ``render`` recorded (the weights as
    they are): for files made before the contract existed."""
    ck = read(path)
    save(out, {**ck, "render": {k: render[k] for k in RENDER_KEYS}})


def load_state(module, state: dict, path, what: str, optional: tuple = ()) -> None:
    """``load_state_dict(strict=True)`` with an error naming the file and the mismatched keys.

    ``optional``: key prefixes that ``state`` may lack (they keep ``module``'s values): a network
    given a new head, such as CurvUNet's scale head (``scale_``), fine-tuned from a file made
    before it."""
    own = set(module.state_dict())
    lacking = own - set(state)
    if optional and lacking and all(k.startswith(tuple(optional)) for k in lacking):
        state = {**{k: v for k, v in module.state_dict().items() if k in lacking}, **state}
    try:
        module.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        own, theirs = set(module.state_dict()), set(state)
        miss, extra = sorted(own - theirs)[:5], sorted(theirs - own)[:5]
        raise CheckpointError(f"{path}: {what} does not match this architecture: missing keys "
                              f"{miss}, unexpected keys {extra}; "
                              f"{str(exc).splitlines()[-1].strip()[:300]}") from exc


def pack(paths, out, *, gate=None, gain: float = 1.0, check: str = "agreement",
         small=None, small_edges: int = 0, small_diameter: float = 0.0,
         small_gain: float = 1.0, provenance: dict | None = None, views: int = 1) -> None:
    """Write the model files ``paths`` (one architecture, the same sizes) as one ensemble file
    (an offset network, ``generator.output: offset``, as a model file of its own: one path, no
    small-hole members, with its provenance);
    ``small`` (model files) serve holes of at most ``small_edges`` boundary edges or at most
    ``small_diameter`` across (:meth:`srcurvann.inpaint.ensemble.Ensemble.for_hole`), with
    ``small_gain``. The file records each member's training ``history`` (the runs that made it,
    with their true steps), ``views``, the dihedral views a repair takes of each image when its
    ``repair.views`` is null (the number the file was cross-validated with), and, when given,
    ``provenance`` (the commit and params digest of the pipeline run that packed it)."""
    if views not in VIEWS:
        raise ValueError(f"{out}: views must be one of {VIEWS} (got {views})")
    cks = [read(p) for p in paths]
    arch, gen = cks[0]["arch"], cks[0].get("generator")
    scks = [read(p) for p in small or []]
    contract = render_contract(cks[0])
    if (gen or {}).get("output") == "offset":
        if len(cks) != 1 or scks or gate is not None or gain != 1.0:
            raise ValueError(f"{paths[0]}: an offset network is packed alone (one model file; no "
                             f"small-hole members, gate or gain: an ensemble averages curvature)")
        obj = {k: cks[0][k] for k in ("arch", "generator", "state_dict", "step", "render",
                                      "history") if cks[0].get(k) is not None}
        obj["views"] = int(views)
        if provenance is not None:
            obj["provenance"] = dict(provenance)
        save(out, obj)
        return
    for p, ck in zip([*paths, *(small or [])], cks + scks):
        if ck["arch"] != arch or ck.get("generator") != gen:
            raise ValueError(f"{p}: another architecture or size than {paths[0]}")
        if render_contract(ck) != contract:
            raise ValueError(f"{p}: rendered with {render_contract(ck)}, {paths[0]} with "
                             f"{contract}: members must share their render contract")
    obj = {"arch": arch, "generator": gen, "members": [ck["state_dict"] for ck in cks],
           "state_dict": cks[0]["state_dict"], "gate": list(gate) if gate is not None else None,
           "gain": float(gain), "check": check,
           "discriminator": cks[0].get("discriminator"), "D": cks[0].get("D", {}),
           "sources": [Path(p).name for p in paths], "step": cks[0].get("step"),
           "views": int(views)}
    if contract is not None:
        obj["render"] = contract
    obj["history"] = {"members": [ck.get("history") for ck in cks],
                      "small": [ck.get("history") for ck in scks]}
    if provenance is not None:
        obj["provenance"] = dict(provenance)
    if scks:
        obj["small"] = {"members": [ck["state_dict"] for ck in scks], "gain": float(small_gain),
                        "sources": [Path(p).name for p in small]}
        obj["small_edges"] = int(small_edges)
        obj["small_diameter"] = float(small_diameter)
    save(out, obj)


def unpack(path, out_dir) -> dict:
    """Write each member of the ensemble file ``path`` as a model file of its own under
    ``out_dir`` (``member-K.pt``; ``small-K.pt`` for the small-hole members): the inverse of
    :func:`pack`. Returns the paths and the file's routing and gains: ``{"members", "small",
    "small_edges", "small_diameter", "gain", "small_gain"}``."""
    ck = read(path)
    if "members" not in ck:
        raise ValueError(f"{path}: not an ensemble file (no 'members'); it is a model file")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    small = ck.get("small") or {}
    res = {"members": [], "small": [], "small_edges": int(ck.get("small_edges", 0)),
           "small_diameter": float(ck.get("small_diameter", 0.0)),
           "gain": float(ck.get("gain", 1.0)), "small_gain": float(small.get("gain", 1.0))}
    for kind, sds in (("member", ck["members"]), ("small", small.get("members", []))):
        for k, sd in enumerate(sds):
            obj = {"arch": ck["arch"], "generator": ck.get("generator"), "state_dict": sd}
            if render_contract(ck) is not None:
                obj["render"] = render_contract(ck)
            if kind == "member" and k == 0 and ck.get("step") is not None:
                obj["step"] = ck["step"]
            hist = (ck.get("history") or {}).get("members" if kind == "member" else "small")
            if hist and k < len(hist) and hist[k] is not None:
                obj["history"] = hist[k]
            p = out_dir / f"{kind}-{k}.pt"
            save(p, obj)
            res["members" if kind == "member" else "small"].append(p)
    return res


def replace_members(path, large, out) -> None:
    """The ensemble file ``path`` written to ``out`` with its large-hole members replaced by the
    model files ``large``; its small-hole members, routing and gains are kept."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        got = unpack(path, tmp)
        pack(list(large), out, gain=got["gain"], small=got["small"] or None,
             small_edges=got["small_edges"], small_diameter=got["small_diameter"],
             small_gain=got["small_gain"])

"""Self-adaptation at repair time (``repair.adapt``, ``srcurvann repair --adapt N``): the prior
fine-tuned on the scan's own surface before it repairs the scan.

A self-prior next to the learned one, as Point2Mesh (one of the paper's baselines) fits a network
to the one shape it repairs. Next to the holes the surface is known: probes
(:mod:`srcurvann.repair.probe`, cut where the gate's would be: ``probe_distance``,
``probe_match``, over ``probe_holes`` holes spread over the sizes, ``adapt_probes`` per hole)
remove holes of the real holes' sizes from it and fill them with Liepa at the repair's densities.
Each probe gives one training pair per density (coarse and fine, as the ``roi_pairs`` stage's
pairs): the image the repair renders of its fill, and the true surface's curvature over the same
parametrization (:class:`srcurvann.roi.source.Oracle` on the cut). Each network is then
fine-tuned ``adapt`` Adam steps (``adapt_lr``) on batches of ``adapt_batch`` of those pairs, one
random dihedral transform per batch, on the training's pixel loss (L1 in the hole plus 0.1 x L1
over the rest of the disk); an ensemble's members each on the pairs its routing would hand them.
Batch normalization keeps the training set's statistics (eval mode): a few dozen images of one
surface would replace them.

Scalar (``t``) networks only (the shipped CurvUNet); any other source is left as it is. Cost: a
fill and two renders per probe, then ``adapt`` steps per network, all local to the probed holes.
Deterministic: the draws come from a generator seeded with the number of pairs.
"""
from __future__ import annotations

import copy
import time

import numpy as np

from srcurvann.images.curvature import mean_curvature
from srcurvann.repair.probe import probed_holes, probes_of
from srcurvann.repair.settings import RepairSettings
from srcurvann.roi.context import hole_roi
from srcurvann.roi.holes import point_diameter
from srcurvann.roi.image import render_roi
from srcurvann.roi.source import ImageInpainting, Oracle

KNOWN_WEIGHT = 0.1      # the training's l1_known over l1_hole (prior/params.yaml: base)


def probe_pairs(fill, vf, holes: list, s: RepairSettings, *, tries: int = 4) -> list:
    """Training pairs cut from the known surface next to ``holes`` (module notes).

    Returns
    -------
    list of dict: ``t`` (H,W) float32 the rendering, ``target`` (H,W) float32 the truth's,
    ``mask``, ``valid`` (H,W) bool, and the probe's ``edges`` and ``diameter`` (for routing).
    """
    pairs = []
    for i in probed_holes(holes, s.probe_holes):
        for p in probes_of(fill, vf, holes[i], s, count=s.adapt_probes, tries=tries):
            oracle = Oracle(*p.gt, s.render)
            for ctx in (p.coarse, p.fine):
                pair = _pair(ctx, oracle, s)
                if pair is not None:
                    pairs.append(pair)
    return pairs


def _pair(ctx, oracle, s: RepairSettings) -> dict | None:
    """The rendering of one probe fill's ROI and the truth's over it, or None."""
    if ctx is None:
        return None
    roi, _ = hole_roi(ctx, context=s.context, max_rings=s.max_rings)
    if roi is None:
        return None
    try:
        img = render_roi(roi, mean_curvature(ctx.V, ctx.F)[roi.ctx_ids], s.render)
        target = oracle(img)
    except (ValueError, np.linalg.LinAlgError, RuntimeError):
        return None
    hole = img.mask & img.valid
    if target is img.t or not hole.any():
        return None
    return {"t": img.t.astype(np.float32), "target": np.asarray(target, np.float32),
            "mask": hole, "valid": img.valid,
            "edges": int(sum(len(lp) for lp in roi.loops)),
            "diameter": point_diameter(roi.V[roi.ring])}


def finetune(G, pairs: list, *, steps: int, lr: float, batch: int):
    """A copy of the scalar generator ``G`` fine-tuned on ``pairs`` (module notes)."""
    import torch

    from srcurvann.inpaint.nets import generator_input

    G = copy.deepcopy(G).eval()
    dev = next(G.parameters()).device
    stack = {k: torch.from_numpy(np.stack([p[k] for p in pairs]).astype(np.float32))[:, None]
             for k in ("t", "target", "mask", "valid")}
    stack = {k: v.to(dev) for k, v in stack.items()}
    opt = torch.optim.Adam(G.parameters(), lr=lr)
    gen = torch.Generator().manual_seed(len(pairs))
    n = len(pairs)
    for _ in range(steps):
        idx = torch.randperm(n, generator=gen)[:batch].to(dev)
        k = int(torch.randint(8, (1,), generator=gen))
        x, y, m, v = (_dihedral(stack[key][idx], k) for key in ("t", "target", "mask", "valid"))
        pred = G(generator_input("scalar", x, m, v)).float()
        hole, known = m * v, (1 - m) * v
        err = (pred - y).abs()
        loss = (hole * err).sum() / hole.sum().clamp_min(1) + \
            KNOWN_WEIGHT * (known * err).sum() / known.sum().clamp_min(1)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    return G.eval()


def _dihedral(x, k: int):
    """The ``k``-th (0..7) rotation and flip of ``(B,C,H,W)`` images."""
    import torch

    x = torch.rot90(x, k % 4, dims=(-2, -1))
    return torch.flip(x, dims=(-1,)) if k >= 4 else x


def adapt_inpainter(inp, pairs: list, s: RepairSettings):
    """``inp`` with every scalar network fine-tuned on the pairs that reach it: an ensemble's
    small members on the pairs its routing hands them, the others on the rest; an inpainter
    without networks is returned as it is."""
    from srcurvann.inpaint.ensemble import Ensemble
    from srcurvann.inpaint.learned import LearnedInpainter

    if not pairs:
        return inp
    if isinstance(inp, Ensemble):
        new = copy.copy(inp)
        mine = pairs
        if inp.small is not None:
            to_small = [inp.for_hole(p["edges"], p["diameter"]) is inp.small for p in pairs]
            mine = [p for p, sm in zip(pairs, to_small) if not sm]
            new.small = adapt_inpainter(inp.small, [p for p, sm in zip(pairs, to_small) if sm], s)
        new.members = [adapt_inpainter(m, mine, s) for m in inp.members]
        new.last = []
        return new
    if isinstance(inp, LearnedInpainter) and inp.scalar:
        new = copy.copy(inp)
        new.G = finetune(inp.G, pairs, steps=s.adapt, lr=s.adapt_lr, batch=s.adapt_batch)
        return new
    return inp


def adapt_source(fill, vf, holes: list, source, s: RepairSettings):
    """``source`` adapted to the mesh when ``s.adapt`` steps are asked for and it wraps a network
    (:class:`~srcurvann.roi.source.ImageInpainting`); returns ``(source, record)``, the record
    (``pairs``, ``steps``, ``seconds``) None when nothing was adapted."""
    inner = getattr(source, "inpainter", None)
    if s.adapt <= 0 or inner is None or not holes:
        return source, None
    t0 = time.perf_counter()
    pairs = probe_pairs(fill, vf, holes, s)
    if not pairs:
        return source, {"pairs": 0, "steps": 0, "seconds": round(time.perf_counter() - t0, 3)}
    tuned = ImageInpainting(adapt_inpainter(inner, pairs, s))
    return tuned, {"pairs": len(pairs), "steps": s.adapt,
                   "seconds": round(time.perf_counter() - t0, 3)}

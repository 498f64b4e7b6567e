"""Glue between params and :func:`repair.core.repair_mesh`: keyword arguments, image sources by
name (inpainters, the oracle) and the classical baselines, behind one ``run_method``."""
from __future__ import annotations

import time

import numpy as np

from srcurvann.repair.core import ImageInpainting, Oracle, repair_mesh

BASELINES = ("liepa", "meshfix", "spsr", "pymeshlab_close_holes")
COMPLETION = ("point2mesh", "sal")          # learned per-mesh shape completion (completion.py)


def repair_kwargs(cfg) -> dict:
    """``repair_mesh`` keywords from the params (image settings shared with the patches stage,
    so the network sees images made the way it was trained)."""
    r = cfg.repair
    return dict(deform=r.deform, image_size=cfg.patches.image_size, margin=cfg.patches.margin,
                param=cfg.patches.param, transform=cfg.curvature.transform,
                scale=float(cfg.curvature.scale), context=r.context, max_rings=r.max_rings,
                color_threshold=r.color_threshold, max_iters=r.max_iters, step=r.step,
                fair_iters=r.fair_iters, coarse_fair_iters=r.coarse_fair_iters,
                fair_accept=bool(r.fair_accept),
                damping=r.damping, normal_only=r.normal_only,
                band_smooth_iters=r.band_smooth_iters, max_hole_fraction=r.max_hole_fraction,
                coarse_density=r.coarse_density, target=r.target, max_hole_edges=r.max_hole_edges,
                max_hole_diameter=r.max_hole_diameter, keep_border=r.keep_border,
                fill_time_limit_s=float(r.fill_time_limit_s), min_new_vertices=r.min_new_vertices,
                probe=r.probe, probe_gains=[float(g) for g in r.probe_gains],
                probe_threshold=float(r.probe_threshold), probe_distance=float(r.probe_distance),
                probe_holes=r.probe_holes, probe_match=float(r.probe_match),
                probe_pool=str(r.probe_pool), probe_fallback=str(r.probe_fallback),
                probe_margin=float(r.probe_margin))


def make_source(name: str, cfg, *, gt=None, checkpoint=None, models="models"):
    """The image source called ``name``: ``oracle`` (needs ``gt = (Vg, Fg, holes record)``) or an
    inpainter (``identity`` and the classical ones need no file; learned ones from
    ``models/NAME/model.pt`` or ``models/NAME.pt`` unless ``checkpoint`` is given)."""
    from srcurvann.inpaint import get_inpainter
    from srcurvann.inpaint.base import CLASSICAL, model_file

    if name == "oracle":
        if gt is None:
            raise ValueError("the oracle needs the ground truth (benchmark meshes only)")
        Vg, Fg, rec = gt
        kept = np.setdiff1d(np.arange(len(Vg)), np.asarray(rec["removed_vertices"], np.int64))
        return Oracle(Vg, Fg, kept, rec["removed_faces"], image_size=cfg.patches.image_size,
                      margin=cfg.patches.margin, param=cfg.patches.param,
                      transform=cfg.curvature.transform, scale=float(cfg.curvature.scale))
    ck = checkpoint
    if ck is None and name not in CLASSICAL:
        ck = model_file(models, name)
    return ImageInpainting(get_inpainter(name, checkpoint=ck))


def run_completion(name: str, V, F, cfg):
    """SAL or Point2Mesh with their params, seeded by ``seed``, stopping at ``completion_budget``
    times ``repair.time_limit_s`` (the hard limit stays the stage's alarm): ``(V, F, info)``."""
    from srcurvann.core.config import to_kwargs
    from srcurvann.repair import completion

    r = cfg.repair
    kw = to_kwargs(getattr(r, name))
    return getattr(completion, name)(np.asarray(V, np.float64), np.asarray(F, np.int64),
                                     seed=int(cfg.seed), seconds=r.completion_budget * r.time_limit_s,
                                     **kw)


def run_baseline(name: str, V, F):
    """A classical repair: ``(V, F, notes)``; ``liepa`` is the coarse fill alone."""
    V = np.asarray(V, np.float64)
    F = np.asarray(F, np.int64)
    if name == "liepa":
        r = repair_mesh(V, F, None)
        return r.V, r.F, r.warnings
    if name == "meshfix":
        import pymeshfix

        mf = pymeshfix.MeshFix(V, F)
        mf.repair()
        return np.asarray(mf.points, np.float64), np.asarray(mf.faces, np.int64), []
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(V, F))
    if name == "pymeshlab_close_holes":
        ms.meshing_close_holes(maxholesize=len(F), newfaceselected=False)
    elif name == "spsr":
        ms.compute_normal_per_vertex()
        # one thread: its OpenMP team spins badly when other processes share the cores
        ms.generate_surface_reconstruction_screened_poisson(depth=8, preclean=True, threads=1)
    else:
        raise ValueError(f"unknown repair method '{name}'")
    m = ms.current_mesh()
    return np.asarray(m.vertex_matrix(), np.float64), np.asarray(m.face_matrix(), np.int64), []


def run_method(method: str, V, F, cfg, *, gt=None, checkpoint=None, models="models"):
    """Repair with ``method`` (a baseline, ``oracle``, or an inpainter name); returns
    ``(V, F, info)`` with ``info`` holding seconds, warnings and per-hole records."""
    t0 = time.perf_counter()
    if method in BASELINES:
        V2, F2, notes = run_baseline(method, V, F)
        info = {"warnings": list(notes), "holes": []}
    elif method in COMPLETION:
        V2, F2, info = run_completion(method, V, F, cfg)
        info["holes"] = []
    else:
        src = make_source(method, cfg, gt=gt, checkpoint=checkpoint, models=models)
        r = repair_mesh(V, F, src, **repair_kwargs(cfg))
        V2, F2, info = r.V, r.F, {"warnings": r.warnings, "holes": r.holes}
    info["seconds"] = time.perf_counter() - t0
    info["method"] = method
    return V2, F2, info

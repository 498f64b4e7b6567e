"""Repair quality against Liepa alone, per perforated mesh: how image sources are judged and how
checkpoints are chosen.

Data: a folder holding ``selected/`` and ``perforated/`` (the outputs of those stages: e.g. the
validation models of ``../shared/meshes/train-real`` with ``perforate.splits=[val]``, or the dev
meshes with ``split.test_fraction=1``). A method is ``liepa`` or ``SOURCE[@CHECKPOINT][:DEFORM]``:
SOURCE ``oracle``, ``identity`` or any inpainter name, CHECKPOINT one model file or several
joined by ``+`` (an ensemble, :class:`srcurvann.inpaint.ensemble.Ensemble`), DEFORM ``fairing``
or ``paper``. Every method but ``liepa`` runs in each mode: ``fine`` (``repair.coarse_density:
null``) and ``c2f`` (coarse to fine at the params' density, or 0.8 when they say null).

The error of a repair is the mean distance from points sampled on the ground truth's hole faces
to the repaired surface (:func:`srcurvann.evaluate.metrics.hole_distance`); per method the
figures are the median over meshes of the per-mesh ratio to Liepa's error, how many meshes are
better than Liepa, and the worst ratio. That distance is one-sided: a new vertex shot out of the
surface (a spike) barely moves it. So each repair also records its *spike*: the largest
distance from a new vertex to the ground truth, in bounding-box diagonals of the ground truth
(``spike`` per mesh; the table prints the worst over meshes). The identity rows are the floor (the machinery around
the network must cost nothing), the oracle rows the ceiling.

:func:`learning_curve` evaluates a training run's snapshots this way and picks the one with the
lowest median ratio (ties: the lower worst ratio), on a validation split, never the dev set.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np


def rows_of(methods, modes):
    """Row names: ``liepa`` once, every other method once per mode (``METHOD/MODE``)."""
    out = []
    for m in methods:
        if m == "liepa":
            out.append("liepa")
        else:
            out += [f"{m}/{mode}" for mode in modes]
    return out


def make_method_source(spec: str, render, gt, models):
    """The image source of a method spec ``SOURCE[@CHECKPOINT[+CHECKPOINT...]]`` (module notes)."""
    from srcurvann.repair.run import make_source

    src, _, ck = spec.partition("@")
    if "+" in ck:
        from srcurvann.inpaint.factory import load_ensemble
        from srcurvann.roi.source import ImageInpainting

        return ImageInpainting(load_ensemble(ck.split("+"), expect_arch=src))
    return make_source(src, render, gt=gt, models=models, checkpoint=ck or None)


def mesh_errors(name, *, data, rows, params, overrides, models, c2f_density, presets=()):
    """Hole error, spike and seconds of every row on one mesh: ``{"err", "spike", "secs",
    "faces"}``."""
    import dataclasses

    from srcurvann.core.config import load_params
    from srcurvann.dataset.perforate import load_case
    from srcurvann.evaluate.metrics import hole_distance, new_vertex_spike
    from srcurvann.repair.core import repair_mesh
    from srcurvann.repair.settings import RepairSettings

    base = RepairSettings.from_config(load_params(params, overrides, presets))
    c = load_case(data, name)
    Vp, Fp, Vg, Fg, rec = c.V, c.F, c.Vg, c.Fg, c.record
    err, secs, spike = {}, {}, {}
    for row in rows:
        m, mode = (row, "") if row == "liepa" else row.rsplit("/", 1)
        spec, _, deform = m.partition(":")
        s = dataclasses.replace(base, deform=deform or base.deform,
                                coarse_density=None if mode in ("", "fine") else c2f_density)
        source = None if spec == "liepa" else make_method_source(spec, s.render, (Vg, Fg, rec),
                                                                 models)
        t0 = time.perf_counter()
        r = repair_mesh(Vp, Fp, source, s)
        secs[row] = time.perf_counter() - t0
        err[row] = hole_distance(Vg, Fg, rec["removed_faces"], r.V, r.F)["mean"]
        spike[row] = new_vertex_spike(Vg, Fg, r.V, r.n_original)
    return {"err": err, "secs": secs, "spike": spike, "faces": len(Fp)}


def summarize(err, names, rows):
    """Per row: ``(median ratio to liepa, count better, worst ratio)``."""
    out = {}
    for row in rows:
        ratios = np.array([err[n][row] / err[n]["liepa"] for n in names])
        out[row] = (float(np.median(ratios)), int((ratios < 1 - 1e-9).sum()), float(ratios.max()))
    return out


def ratio_table(data, methods, *, modes=("fine", "c2f"), params="params.yaml", overrides=(),
                models=None, workers: int = 2, scheduler=None, limit=None, names=None,
                presets=()) -> dict:
    """Every method's per-mesh error on the meshes of ``data`` (module notes): all of them, or
    those of ``names`` that ``data`` has; ``params`` with ``presets`` and ``overrides`` as
    :func:`srcurvann.core.config.load_params` merges them.

    Returns
    -------
    dict with ``names`` (meshes), ``rows``, ``per_mesh`` (name -> mesh_errors), ``summary``
    (row -> (median ratio, better, worst)), ``failed`` (name -> reason), ``c2f_density``.
    """
    from srcurvann.core.config import load_params
    from srcurvann.core.executor import map_items
    from srcurvann.dataset.perforate import case_names

    methods = list(methods)
    if "liepa" not in methods:
        methods = ["liepa", *methods]
    cfg = load_params(params, list(overrides), list(presets))
    c2f = cfg.repair.coarse_density if cfg.repair.coarse_density is not None else 0.8
    rows = rows_of(methods, modes)
    data = Path(data)
    names = [n for n in case_names(data) if names is None or n in set(names)][:limit]
    res = map_items(mesh_errors, names, workers=workers, scheduler=scheduler, desc="ratios",
                    data=str(data), rows=rows, params=str(params), overrides=list(overrides),
                    presets=list(presets),
                    models=None if models is None else str(models), c2f_density=c2f)
    ok = {n: r.value for n, r in zip(names, res) if r.ok}
    failed = {n: r.error for n, r in zip(names, res) if not r.ok}
    good = [n for n in names if n in ok]
    summ = summarize({n: ok[n]["err"] for n in good}, good, rows) if good else {}
    return {"names": good, "rows": rows, "per_mesh": ok, "summary": summ, "failed": failed,
            "c2f_density": c2f}


def format_table(t: dict) -> str:
    """The per-row summary as text (median ratio, better on, worst, seconds)."""
    lines = [f"{'method':>40} {'median ratio':>12} {'better on':>9} {'worst':>6} "
             f"{'median s':>9} {'max s':>7} {'spike':>7}"]
    n = len(t["names"])
    for row in t["rows"]:
        med, better, worst = t["summary"][row]
        s = [t["per_mesh"][m]["secs"][row] for m in t["names"]]
        spike = max(t["per_mesh"][m]["spike"][row] for m in t["names"])
        label = row if len(row) <= 40 else "..." + row[-37:]
        lines.append(f"{label:>40} {med:>12.3f} {better:>5}/{n:<3} {worst:>6.3f} "
                     f"{np.median(s):>9.2f} {max(s):>7.2f} {spike:>7.4f}")
    return "\n".join(lines)


def learning_curve(checkpoints, data, *, arch: str = "curvunet", mode: str = "c2f",
                   modes=("fine", "c2f"), **kw) -> dict:
    """Each checkpoint's figures on ``data``, and the best one by ``mode``'s median ratio (ties:
    the lower worst ratio). ``kw`` goes to :func:`ratio_table`.

    Returns
    -------
    dict with ``table`` (the :func:`ratio_table`), ``curve`` (per checkpoint and mode: median,
    better, worst) and ``best`` (the chosen checkpoint's path).
    """
    checkpoints = [str(c) for c in checkpoints]
    methods = ["identity"] + [f"{arch}@{c}" for c in checkpoints]
    t = ratio_table(data, methods, modes=modes, **kw)
    curve = [{"checkpoint": c, **{m: t["summary"][f"{arch}@{c}/{m}"] for m in modes}}
             for c in checkpoints]
    best = min(curve, key=lambda r: (r[mode][0], r[mode][2]))["checkpoint"] if curve else None
    return {"table": t, "curve": curve, "best": best, "mode": mode}

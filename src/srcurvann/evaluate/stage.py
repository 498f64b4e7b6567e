"""The ``evaluate`` stage: Hausdorff metrics of every repair, tables, box plots and figures.

Reads the ``repair`` stage's ``runs.csv``; a method that failed on a model (in repair, or here)
is counted in ``failures`` and never silently dropped. Writes ``metrics/hausdorff.json`` (per
method: mean and median of every metric over the models it repaired, and failures),
``reports/hausdorff.csv`` (per model and method), ``reports/hausdorff.md`` (the paper's tables:
per model for the first ``table_models`` models and for the whole set, then the summary),
``reports/hausdorff_box.png`` and, for the first ``figures`` models, ``reports/figures/NAME.png``:
ground truth, perforated input and every repair colored by signed distance to the ground truth.
"""
from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

from srcurvann.core.atomic import write_csv, write_json, write_text
from srcurvann.core.executor import map_items
from srcurvann.core.timings import read_timings, write_timings
from srcurvann.evaluate.hausdorff import METRICS, evaluate_repair, signed_distance
from srcurvann.mesh.io import load_mesh

COLUMNS = ("model", "method", "ok", *METRICS, "reason")


def evaluate_item(item, *, perforated, selected, repaired, samples, hole_samples, seed):
    method, name = item
    Vg, Fg = load_mesh(Path(selected) / "meshes" / f"{name}.ply")
    Vp, _ = load_mesh(Path(perforated) / "meshes" / f"{name}.ply")
    rec = json.loads((Path(perforated) / "holes" / f"{name}.json").read_text())
    V, F = load_mesh(Path(repaired) / method / f"{name}.ply")
    m = evaluate_repair(Vg, Fg, rec["removed_faces"], Vp, V, F, samples=samples,
                        hole_samples=hole_samples, seed=seed)
    return {"model": name, "method": method, "ok": True,
            **{k: round(v, 8) for k, v in m.items()}, "reason": ""}


def summarize(rows, methods):
    out = {}
    for m in methods:
        ok = [r for r in rows if r["method"] == m and r["ok"] is True]
        s = {"models": len(ok), "failures": sum(1 for r in rows if r["method"] == m and r["ok"] is not True)}
        for k in METRICS:
            vals = np.array([float(r[k]) for r in ok]) if ok else np.array([np.nan])
            s[f"{k}_mean"] = None if np.isnan(vals).all() else round(float(np.mean(vals)), 8)
            s[f"{k}_median"] = None if np.isnan(vals).all() else round(float(np.median(vals)), 8)
        out[m] = s
    return out


def _fmt(v, digits=4):
    return "fail" if v is None or v == "" else f"{float(v):.{digits}f}"


def markdown(rows, summary, methods, *, table_models: int) -> str:
    models = sorted({r["model"] for r in rows})
    by = {(r["model"], r["method"]): r for r in rows}

    def cell(model, m):
        r = by.get((model, m))
        if r is None or r["ok"] is not True:
            return "fail"
        return f"{float(r['hausdorff_max']):.4f} / {float(r['hausdorff_mean']):.5f}"

    def per_model(names, title):
        lines = [f"### {title}", "", "Hausdorff max / mean (whole surface, x bounding-box diagonal)", "",
                 "| Model | " + " | ".join(methods) + " |", "|---|" + "---:|" * len(methods)]
        lines += [f"| {n} | " + " | ".join(cell(n, m) for m in methods) + " |" for n in names]
        return lines

    lines = per_model(models[:table_models], f"Selected models ({min(table_models, len(models))})")
    lines += [""] + per_model(models, f"Whole set ({len(models)} models)")
    lines += ["", "### Summary (mean over models; hole = ground truth's removed surface)", "",
              "| Method | models | failures | Hausdorff max | Hausdorff mean | hole mean | hole max | "
              "new-vertex mean | hole normal (deg) |", "|---|" + "---:|" * 8]
    for m in methods:
        s = summary[m]
        lines.append(f"| {m} | {s['models']} | {s['failures']} | {_fmt(s['hausdorff_max_mean'])} | "
                     f"{_fmt(s['hausdorff_mean_mean'], 5)} | {_fmt(s['hole_gt_mean_mean'], 5)} | "
                     f"{_fmt(s['hole_gt_max_mean'])} | {_fmt(s['hole_new_mean_mean'], 5)} | "
                     f"{_fmt(s['hole_normal_deg_mean'], 2)} |")
    return "\n".join(lines) + "\n"


def box_plot(rows, methods, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from srcurvann.viz import save_png

    fig, axes = plt.subplots(1, 2, figsize=(4 + 1.1 * len(methods), 4))
    for ax, key, title in ((axes[0], "hole_gt_mean", "hole region: mean distance"),
                           (axes[1], "hausdorff_max", "whole surface: Hausdorff max")):
        data = [[float(r[key]) for r in rows if r["method"] == m and r["ok"] is True] or [np.nan]
                for m in methods]
        ax.boxplot(data, showfliers=True)
        ax.set_xticks(range(1, len(methods) + 1), methods, rotation=45, ha="right")
        ax.set_title(title)
        ax.set_yscale("log")
        ax.set_ylabel("x bounding-box diagonal")
    fig.tight_layout()
    save_png(fig, path)


def figure(name, methods, *, perforated, selected, repaired, path, azim=35.0, elev=20.0):
    """Ground truth, input and each repair colored by signed distance to the ground truth."""
    from srcurvann.viz import mesh_sheet

    Vg, Fg = load_mesh(Path(selected) / "meshes" / f"{name}.ply")
    Vp, Fp = load_mesh(Path(perforated) / "meshes" / f"{name}.ply")
    meshes, values, titles = [(Vg, Fg), (Vp, Fp)], [None, None], ["ground truth", "perforated"]
    for m in methods:
        p = Path(repaired) / m / f"{name}.ply"
        if p.is_file():
            V, F = load_mesh(p)
            meshes.append((V, F))
            values.append(signed_distance(V, Vg, Fg))
            titles.append(m)
    lim = max([float(np.percentile(np.abs(v), 99)) for v in values if v is not None] + [1e-6])
    mesh_sheet(meshes, path, titles=titles, values=values, cols=min(len(meshes), 5), size=3.0,
               cmap="coolwarm", vlim=(-lim, lim), azim=azim, elev=elev)


def evaluate_dataset(perforated, selected, repaired, metrics_path, reports, *, evaluate: dict,
                     seed: int, workers: int = 1, scheduler=None) -> dict:
    repaired, reports = Path(repaired), Path(reports)
    runs = list(csv.DictReader(open(repaired / "runs.csv")))
    methods = list(dict.fromkeys(r["method"] for r in runs))
    todo = [(r["method"], r["name"]) for r in runs if r["ok"] == "True"]
    res = map_items(evaluate_item, todo, names=[f"{m}/{n}" for m, n in todo], workers=workers,
                    scheduler=scheduler, desc="evaluate", perforated=str(perforated),
                    selected=str(selected), repaired=str(repaired), samples=evaluate["samples"],
                    hole_samples=evaluate["hole_samples"], seed=seed)
    rows = [r.value if r.ok else dict.fromkeys(COLUMNS, "") | {"model": n, "method": m, "ok": False,
                                                               "reason": r.error}
            for (m, n), r in zip(todo, res)]
    rows += [dict.fromkeys(COLUMNS, "") | {"model": r["name"], "method": r["method"], "ok": False,
                                           "reason": f"repair failed: {r['reason']}"}
             for r in runs if r["ok"] != "True"]
    rows.sort(key=lambda r: (r["model"], methods.index(r["method"])))
    summary = summarize(rows, methods)
    write_csv(reports / "hausdorff.csv", rows, COLUMNS)
    write_json(metrics_path, summary)
    write_text(reports / "hausdorff.md", markdown(rows, summary, methods,
                                                  table_models=evaluate["table_models"]))
    box_plot(rows, methods, reports / "hausdorff_box.png")
    for name in sorted({r["model"] for r in rows})[: evaluate["figures"]]:
        figure(name, methods, perforated=perforated, selected=selected, repaired=repaired,
               path=reports / "figures" / f"{name}.png")
    secs = read_timings("repair") or {}
    write_timings("evaluate", {m: {"seconds_per_mesh_mean": round(float(np.mean(list(v.values()))), 4),
                                   "seconds_per_mesh_median": round(float(np.median(list(v.values()))), 4),
                                   "meshes": len(v)} for m, v in secs.items() if v})
    for m in methods:
        s = summary[m]
        print(f"evaluate: {m}: {s['models']} models, {s['failures']} failures, hole mean "
              f"{_fmt(s['hole_gt_mean_mean'], 5)}, Hausdorff max {_fmt(s['hausdorff_max_mean'])}",
              file=sys.stderr)
    return summary

"""The ``repair`` stage: every perforated test mesh, repaired by every method in
``repair.methods``, through the shared executor (one item per mesh and method).

Outputs (one folder, swapped in whole): ``METHOD/NAME.ply`` (the repair, in the perforated mesh's
frame), ``METHOD/NAME.json`` (per-hole records, warnings) and ``runs.csv`` (one row per mesh and
method, failures included with their reason). Seconds per mesh and method go to
``timings/repair.json`` (:mod:`srcurvann.core.timings`), not into the tracked outputs. A learned
method without a trained model fails with that reason; ``repair.time_limit_s`` bounds one item (SIGALRM in the worker process;
not enforced on Dask's threaded workers).
"""
from __future__ import annotations

import signal
import sys
from contextlib import contextmanager
from pathlib import Path

from srcurvann.core.atomic import staged_dir, write_csv, write_json
from srcurvann.core.executor import map_items
from srcurvann.core.timings import write_timings
from srcurvann.mesh.io import save_ply

RUN_COLUMNS = ("method", "name", "ok", "vertices", "faces", "holes_deformed",
               "warnings", "reason")


@contextmanager
def time_limit(seconds: float, what: str):
    """Raise ``TimeoutError`` after ``seconds`` (main thread of a process only; else no limit)."""
    def _alarm(signum, frame):
        raise TimeoutError(f"{what}: over repair.time_limit_s={seconds:g} s")

    try:
        old = signal.signal(signal.SIGALRM, _alarm)
    except ValueError:             # not the main thread (e.g. a Dask worker thread)
        yield
        return
    signal.setitimer(signal.ITIMER_REAL, float(seconds))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def repair_item(item, *, perforated, selected, out_dir, cfg, models):
    from srcurvann.dataset.perforate import load_case
    from srcurvann.repair.run import run_method

    method, name = item
    c = load_case(".", name, perforated=perforated, selected=selected)
    Vp, Fp = c.V, c.F
    gt = (c.Vg, c.Fg, c.record) if method == "oracle" else None
    with time_limit(cfg.repair.time_limit_s, f"{method} on {name}"):
        V, F, info = run_method(method, Vp, Fp, cfg, gt=gt, models=models)
    save_ply(Path(out_dir) / method / f"{name}.ply", V, F)
    seconds = info.pop("seconds")
    info |= {"name": name, "vertices": len(V), "faces": len(F), "input_vertices": len(Vp)}
    write_json(Path(out_dir) / method / f"{name}.json", info)
    return {"method": method, "name": name, "ok": True, "seconds": round(seconds, 4),
            "vertices": len(V), "faces": len(F),
            "holes_deformed": sum(1 for h in info["holes"] if h.get("deformed")),
            "warnings": "; ".join(info["warnings"]), "reason": ""}


def repair_dataset(perforated, selected, out, *, cfg, models="models", workers=1,
                   scheduler=None) -> list:
    perforated = Path(perforated)
    names = sorted(p.stem for p in (perforated / "meshes").glob("*.ply"))
    methods = list(cfg.repair.methods)
    items = [(m, n) for m in methods for n in names]
    with staged_dir(out) as stage:
        for m in methods:
            (stage / m).mkdir()
        res = map_items(repair_item, items, names=[f"{m}/{n}" for m, n in items], workers=workers,
                        scheduler=scheduler, desc="repair", perforated=str(perforated),
                        selected=str(selected), out_dir=str(stage), cfg=cfg, models=str(models))
        rows = []
        for (m, n), r in zip(items, res):
            rows.append(r.value if r.ok else dict.fromkeys(RUN_COLUMNS, "") |
                        {"method": m, "name": n, "ok": False, "reason": r.error})
        write_csv(stage / "runs.csv", rows, RUN_COLUMNS)
    secs = {}
    for r in rows:
        if r["ok"] is True:
            secs.setdefault(r["method"], {})[r["name"]] = r["seconds"]
    write_timings("repair", secs)
    for m in methods:
        ok = [r for r in rows if r["method"] == m and r["ok"] is True]
        print(f"repair: {m}: {len(ok)} of {len(names)} meshes", file=sys.stderr)
    for r in rows:
        if r["ok"] is not True:
            print(f"  failed {r['method']} on {r['name']}: {r['reason']}", file=sys.stderr)
    return rows

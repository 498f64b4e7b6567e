"""Broken meshes through ``srcurvann repair``: how many come out closed, manifold, oriented and
with no self-intersection a fill added, and what the defects cost in faces.

    python benchmarks/defects.py [--bad ../shared/meshes/bad ../shared/meshes/defects]
        [--decimate ../shared/meshes/dev ../shared/meshes/train-real --ratio 0.05 --limit 40]
        [--inpainter identity] [--set repair.join_parts=all ...]

Inputs: every mesh file of the ``--bad`` folders as it is; the meshes of the ``--decimate``
folders decimated hard by pymeshlab's quadric edge collapse to ``--ratio`` of their faces (which
makes non-manifold edges the way published low-resolution scans have them); and the meshes of
the ``--damage`` folders damaged on purpose (:func:`damaged`: a flipped patch, repeated faces, a
non-manifold fin, a zero-area sliver and a few faces removed, seeded). Each goes through
``srcurvann.repair.run.repair_arrays`` (the command's path, probe gate off for speed). Scored
independently by pymeshlab: boundary loops, non-manifold edges and vertices, and faces its
per-face self-intersection test selects, in the cleaned input and in the output. Prints one row
per mesh (``crossed``: input faces removed because a fill crossed them,
:mod:`srcurvann.repair.resolve`) and the totals: faces removed by reason, holes left open by
reason. ``--set KEY=VALUE`` (repeatable) overrides a parameter, as ``dvc exp run -S`` would,
for a variant's row.
"""
from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path

import numpy as np


def _why(reason: str) -> str:
    """A hole's reason without its numbers, to count reasons."""
    import re

    return re.sub(r"\d+(\.\d+)?", "N", reason.split(";")[0])[:70]


def pymeshlab_scores(V, F) -> dict:
    """Topology and self-intersection figures of pymeshlab (an independent scorer)."""
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.asarray(V, np.float64), np.asarray(F, np.int32)))
    t = ms.get_topological_measures()
    ms.compute_selection_by_self_intersections_per_face()
    return {"boundary_edges": int(t["boundary_edges"]),
            "nonmanifold_edges": int(t["non_two_manifold_edges"]),
            "nonmanifold_vertices": int(t["non_two_manifold_vertices"]),
            "self_intersecting": int(ms.current_mesh().selected_face_number())}


def decimated(path: Path, ratio: float):
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(path))
    n = ms.current_mesh().face_number()
    ms.meshing_decimation_quadric_edge_collapse(targetfacenum=max(int(n * ratio), 100),
                                                preservetopology=False)
    m = ms.current_mesh()
    return np.asarray(m.vertex_matrix(), np.float64), np.asarray(m.face_matrix(), np.int64)


def damaged(V, F, seed: int = 0):
    """``(V, F)`` with defects of every kind the repair removes, seeded: a flipped patch (the
    faces nearest a random vertex), three repeated faces, a fin on a random edge, a zero-area
    sliver on another, and a hole of a few faces."""
    rng = np.random.default_rng(seed)
    V, F = np.asarray(V, np.float64), np.asarray(F, np.int64).copy()
    c = V[rng.integers(len(V))]
    d = np.linalg.norm(V[F].mean(1) - c, axis=1)
    F[np.argsort(d)[:20]] = F[np.argsort(d)[:20]][:, ::-1]              # a flipped patch
    hole = np.argsort(np.linalg.norm(V[F].mean(1) - V[rng.integers(len(V))], axis=1))[:6]
    keep = np.ones(len(F), bool)
    keep[hole] = False
    F = F[keep]
    e = F[rng.integers(len(F))][:2]
    diag = float(np.linalg.norm(np.ptp(V, 0)))
    fin = (V[e[0]] + V[e[1]]) / 2 + 0.05 * diag * rng.normal(size=3)
    g = F[rng.integers(len(F))][:2]
    V = np.vstack([V, fin, (V[g[0]] + V[g[1]]) / 2])
    n = len(V)
    extra = [[e[0], e[1], n - 2], [g[0], n - 1, g[1]], *F[rng.integers(len(F), size=3)]]
    return V, np.vstack([F, extra])


def main():
    from srcurvann.api import image_source, load_config, settings_for
    from srcurvann.mesh.io import MESH_EXTENSIONS, MeshError, load_mesh
    from srcurvann.repair.run import RepairError, clean_input, repair_arrays

    here = Path(__file__).resolve().parents[1]
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bad", type=Path, nargs="*",
                    default=[here.parent / "shared/meshes/bad", here.parent / "shared/meshes/defects"])
    ap.add_argument("--decimate", type=Path, nargs="*", default=[here.parent / "shared/meshes/dev"])
    ap.add_argument("--ratio", type=float, default=0.05)
    ap.add_argument("--damage", type=Path, nargs="*", default=[here.parent / "shared/meshes/dev"])
    ap.add_argument("--limit", type=int, default=40, help="meshes per --decimate folder")
    ap.add_argument("--inpainter", default="identity")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a params override, e.g. repair.join_parts=all (repeatable)")
    args = ap.parse_args()
    settings = settings_for(load_config(overrides=args.set), probe=0)
    source, _ = image_source(settings, inpainter=args.inpainter)
    cases = []
    for d in args.bad:
        cases += [(f"{d.name}/{p.name}", p, None) for p in sorted(d.rglob("*"))
                  if p.is_file() and p.suffix.lower().lstrip(".") in MESH_EXTENSIONS]
    for d in args.decimate:
        files = sorted(p for p in d.rglob("*") if p.is_file()
                       and p.suffix.lower().lstrip(".") in MESH_EXTENSIONS)[:args.limit]
        cases += [(f"{d.name}/{p.name}@{args.ratio:g}", p, args.ratio) for p in files]
    for d in args.damage:
        files = sorted(p for p in d.rglob("*") if p.is_file()
                       and p.suffix.lower().lstrip(".") in MESH_EXTENSIONS)[:args.limit]
        cases += [(f"{d.name}/{p.name}+damage", p, "damage") for p in files]
    totals, kinds = Counter(), Counter()
    reasons = Counter()
    print(f"{'mesh':<48} {'faces':>7} {'removed':>8} {'holes':>6} {'open':>5} {'crossed':>7} "
          f"{'nm':>4} {'winding':>7} {'x in':>5} {'x out':>5} {'s':>6}")
    for label, path, ratio in cases:
        try:
            if ratio == "damage":
                V, F = damaged(*load_mesh(path))
            else:
                V, F = decimated(path, ratio) if ratio else load_mesh(path)
        except (MeshError, Exception) as exc:        # noqa: BLE001 - counted, not fatal
            totals["unreadable"] += 1
            print(f"{label:<48} unreadable: {str(exc)[:60]}")
            continue
        totals["meshes"] += 1
        t0 = time.perf_counter()
        try:
            Vo, Fo, _, rep = repair_arrays(V, F, source, settings, name=label)
        except RepairError as exc:
            totals["refused"] += 1
            print(f"{label:<48} refused: {str(exc)[:70]}")
            continue
        secs = time.perf_counter() - t0
        cl = clean_input(V, F, settings)
        x_in = pymeshlab_scores(cl.V, cl.F)["self_intersecting"]
        out = pymeshlab_scores(Vo, Fo)
        ck = rep.checks
        totals["repaired"] += 1
        totals["clean"] += bool(ck["manifold"] and ck["oriented"] and ck["closed"])
        totals["nonmanifold_out"] += bool(out["nonmanifold_edges"])
        totals["added_crossing"] += out["self_intersecting"] > x_in
        totals["left_open"] += rep.count("skipped")
        totals["left_open_outside_soup"] += rep.count("skipped") * ("cube-soup" not in label)
        kinds.update(rep.removed)
        crossed = rep.crossed.get("faces", 0)
        kinds.update({"crossed by a fill": crossed})
        reasons.update(_why(h["reason"]) for h in rep.holes if h["status"] == "skipped")
        print(f"{label[:48]:<48} {len(F):>7} {sum(rep.removed.values()):>8} {len(rep.holes):>6} "
              f"{rep.count('skipped'):>5} {crossed:>7} {out['nonmanifold_edges']:>4} "
              f"{ck['inconsistent_edges']:>7} {x_in:>5} {out['self_intersecting']:>5} {secs:>6.1f}")
    print(f"\n{totals['meshes']} meshes ({totals['unreadable']} unreadable): {totals['repaired']} "
          f"repaired, {totals['refused']} refused; {totals['clean']} checked closed (but for "
          f"{totals['left_open']} holes left open with a reason), manifold and oriented; "
          f"{totals['nonmanifold_out']} with a non-manifold edge; {totals['added_crossing']} with "
          f"more self-intersecting faces than their cleaned input")
    print("faces removed: " + ", ".join(f"{k} {v}" for k, v in kinds.most_common()))
    print(f"holes left open: {totals['left_open']} ({totals['left_open_outside_soup']} outside "
          f"the cube soup), by reason: " + "; ".join(f"{k}: {v}" for k, v in reasons.most_common()))


if __name__ == "__main__":
    main()

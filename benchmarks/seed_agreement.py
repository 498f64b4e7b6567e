"""How far two rows of a cross-validation run lie apart, per fold: two seeds of one recipe,
or a recipe and its reference.

    python benchmarks/seed_agreement.py --src DIR --rows ema ema_s1 [--reference model]

``DIR`` holds ``stages.cv_repair``'s ``fold-K.json`` files, each with the named rows (as
``ROW/c2f`` methods). Each mesh's ratio is its hole-region error over Liepa's. Prints a
markdown table per fold: meshes won / lost by each row against ``--reference``, the median
absolute gap of the two rows' log ratios, their Spearman rank correlation, and the meshes one
row puts below Liepa and the other above. Then each row's meshes above 1.10 and its three worst.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def fold_ratios(path, rows, mode="c2f"):
    """``{row: {mesh: error / Liepa's}}`` of one fold's JSON."""
    d = json.loads(Path(path).read_text())
    out = {}
    for r in rows:
        pm = d["variants"][r]["per_mesh"]
        out[r] = {n: m["err"][f"{r}/{mode}"] / m["err"]["liepa"] for n, m in pm.items()
                  if f"{r}/{mode}" in m["err"] and m["err"]["liepa"] > 0}
    return out


def main(argv=None):
    from scipy.stats import spearmanr

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--src", required=True, type=Path)
    ap.add_argument("--rows", nargs=2, required=True)
    ap.add_argument("--reference", default="model")
    ap.add_argument("--mode", default="c2f")
    a = ap.parse_args(argv)
    rows = [a.reference, *a.rows]
    folds = sorted(a.src.glob("fold-*.json"))
    x, y = a.rows
    print(f"| fold | {x} vs {a.reference} (won / lost) | {y} vs {a.reference} | "
          f"median abs log gap | Spearman | one below Liepa, the other above |")
    print("|---|---|---|---|---|---|")
    pooled = {r: [] for r in rows}
    for path in folds:
        R = fold_ratios(path, rows, a.mode)
        names = sorted(set.intersection(*(set(R[r]) for r in rows)))
        v = {r: np.array([R[r][n] for n in names]) for r in rows}
        for r in rows:
            pooled[r] += list(zip(v[r].tolist(), names))
        wl = [f"{int((v[r] < v[a.reference]).sum())} / {int((v[r] > v[a.reference]).sum())}"
              for r in a.rows]
        gap = float(np.median(np.abs(np.log(v[x]) - np.log(v[y]))))
        rho = float(spearmanr(v[x], v[y])[0])
        split = int(((v[x] < 1) != (v[y] < 1)).sum())
        print(f"| {path.stem} | {wl[0]} | {wl[1]} | {gap:.3f} | {rho:.2f} | "
              f"{split} of {len(names)} |")
    for r in rows:
        worst = sorted(pooled[r], reverse=True)
        print(f"{r}: {sum(q > 1.10 for q, _ in worst)} meshes above 1.10; worst "
              + ", ".join(f"{n} {q:.3f}" for q, n in worst[:3]))


if __name__ == "__main__":
    main()

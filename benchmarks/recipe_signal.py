"""Does a mesh's sharpness tell where one CV row beats another? Per held-out mesh, the log ratio
of two rows' hole errors beside the mesh's share of sharp edges.

    python benchmarks/recipe_signal.py --repairs prior/cv/recipe/repairs \
        --selected prior/data/selected --rows model anneal anneal_s1

``--repairs`` holds a CV table's fold files (``fold-K.json``, as ``stages.cv_repair`` writes
them); the first of ``--rows`` is the reference (a ``VARIANT:ROW`` key, or a variant of one
row). Per mesh of ``--selected`` it measures

- ``sharp``: the share of the edge length whose dihedral angle exceeds ``--angle`` degrees;
- ``angle``: the edge-length-weighted mean dihedral angle (radians);

and prints, for each other row, the Spearman correlation of each signal with
``log(err_row / err_reference)`` over all meshes and per fold, and the AUC with which the signal
ranks the meshes the row loses above those it wins (0.5: no signal).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def row_errors(repairs) -> tuple[dict, dict]:
    """``({VARIANT:ROW: {mesh: err / liepa}}, {mesh: fold})`` of every fold file under
    ``repairs`` (:func:`srcurvann.prior.cv.fold_ratios`)."""
    from srcurvann.prior.cv import fold_ratios, read_folds

    ratio, _, fold, _ = fold_ratios(read_folds(sorted(Path(repairs).glob("fold-*.json"))))
    return ratio, fold


def row_key(ratio: dict, name: str) -> str:
    """The row ``name`` names: a ``VARIANT:ROW`` key, or a variant of one row."""
    keys = [name] if name in ratio else [k for k in ratio if k.split(":")[0] == name]
    if len(keys) != 1:
        raise SystemExit(f"--rows {name}: not one row of {sorted(ratio)}")
    return keys[0]


def sharpness(V, F, angle_deg: float = 30.0) -> tuple[float, float]:
    """``(sharp, angle)`` of a mesh ``V (n, 3)``, ``F (m, 3)``: the share of the interior edges'
    length whose dihedral angle exceeds ``angle_deg``, and the length-weighted mean angle."""
    import trimesh

    tm = trimesh.Trimesh(V, F, process=False)
    ang = tm.face_adjacency_angles
    e = tm.vertices[tm.face_adjacency_edges]
    w = np.linalg.norm(e[:, 0] - e[:, 1], axis=1)
    return (float((w * (ang > np.radians(angle_deg))).sum() / w.sum()),
            float((w * ang).sum() / w.sum()))


def auc(signal, lost) -> float:
    """The probability that a lost mesh's signal exceeds a won one's (ties count a half)."""
    from scipy.stats import mannwhitneyu

    lost = np.asarray(lost, bool)
    if lost.all() or not lost.any():
        return float("nan")
    return float(mannwhitneyu(signal[lost], signal[~lost]).statistic / (lost.sum() * (~lost).sum()))


def main():
    from scipy.stats import spearmanr

    from srcurvann.mesh.io import load_mesh

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repairs", required=True)
    ap.add_argument("--selected", required=True)
    ap.add_argument("--rows", nargs="+", required=True, help="the reference first")
    ap.add_argument("--angle", type=float, default=30.0)
    a = ap.parse_args()
    ratio, fold = row_errors(a.repairs)
    rows = [row_key(ratio, r) for r in a.rows]
    ref = ratio[rows[0]]
    meshes = sorted(ref)
    sig = np.array([sharpness(*load_mesh(Path(a.selected) / "meshes" / f"{m}.ply"), a.angle)
                    for m in meshes])                                  # (meshes, 2)
    folds = np.array([fold[m] for m in meshes])
    for row in rows[1:]:
        gain = np.log([ratio[row][m] / ref[m] for m in meshes])
        print(f"{row} against {rows[0]}: {int((gain < 0).sum())} won, {int((gain > 0).sum())} lost")
        for j, name in enumerate(("sharp", "angle")):
            per = "; ".join(f"fold {k} {spearmanr(sig[folds == k, j], gain[folds == k])[0]:+.2f}"
                            for k in sorted(set(folds)))
            print(f"  {name}: rho {spearmanr(sig[:, j], gain)[0]:+.2f} ({per}), "
                  f"AUC of the lost {auc(sig[:, j], gain > 0):.2f}")


if __name__ == "__main__":
    main()

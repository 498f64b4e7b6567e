"""Does a signal the repair can see tell where the prior's correction is right? Per image, the
prior's correction against the truth's, beside candidate confidence signals.

    python benchmarks/confidence.py --data prior/data --folds prior/data/folds.csv --fold 0 \
        --model prior/cv/models/fold0/model.pt --out /tmp/conf-0.json

Each held-out mesh of ``--fold`` is repaired coarse to fine with the fold's model (one view, the
CV reference). Every image the repair asks for is also completed under the other dihedral views
and rendered from the ground truth (the oracle). Per image it records, over the hole's pixels,
with ``t`` the rendering (the identity), ``p`` the prior's completion, ``o`` the truth's and
``p_k`` the views':

- ``g_opt``: the gain that would have been best, ``<p - t, o - t> / |p - t|^2``;
- ``e_id``, ``e_p``: mean ``|t - o|`` and ``|p - o|``;
- ``corr``: mean ``|p - t|`` (the correction's size), ``spread``: mean over pixels of the views'
  standard deviation; their ratio is a signal-to-noise the repair could compute.

It prints the rank correlations of the signals with ``g_opt`` and with ``e_p / e_id``, and the
median ``g_opt`` per quartile of each signal.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


class Recording:
    """The prior's completion (1 view), recording the statistics above for every call."""

    def __init__(self, inner, oracle, views: int):
        from srcurvann.inpaint.views import ORDER

        self.inner, self.oracle, self.ks = inner, oracle, ORDER[:views]
        self.name, self.probe_ok, self.last = inner.name, False, None
        self.render, self.source_file = inner.render, inner.source_file
        self.rows = []

    def set_frame(self, center, s):
        self.oracle.set_frame(center, s)

    def __call__(self, img):
        from srcurvann.data import dihedral
        from srcurvann.inpaint.views import undo_dihedral

        hole = img.mask & img.valid
        t = img.t
        views = [undo_dihedral(self.inner.complete_t(dihedral(t, k), dihedral(img.mask, k),
                                                     dihedral(img.valid, k)), k) for k in self.ks]
        p = views[0]
        o = np.asarray(self.oracle(img), np.float64)
        d, e = (p - t)[hole], (o - t)[hole]
        if hole.sum() >= 16 and np.dot(d, d) > 0:
            self.rows.append({
                "pixels": int(hole.sum()), "g_opt": float(np.dot(d, e) / np.dot(d, d)),
                "e_id": float(np.abs(e).mean()), "e_p": float(np.abs(p - o)[hole].mean()),
                "corr": float(np.abs(d).mean()),
                "spread": float(np.std(np.stack(views), 0)[hole].mean())})
        return p


def mesh_rows(name, data, model, views):
    from srcurvann.core.config import load_params
    from srcurvann.dataset.perforate import load_case
    from srcurvann.inpaint import get_inpainter
    from srcurvann.repair.core import repair_mesh
    from srcurvann.repair.settings import RepairSettings
    from srcurvann.roi.source import Oracle

    s = RepairSettings.from_config(load_params("params.yaml", []))
    c = load_case(data, name)
    rec = Recording(get_inpainter("curvunet", checkpoint=model), Oracle.from_record(
        c.Vg, c.Fg, c.record, s.render), views)
    repair_mesh(c.V, c.F, rec, s)
    return [{"mesh": name, **r} for r in rec.rows]


def main():
    from scipy.stats import spearmanr

    from srcurvann.core.executor import map_items
    from srcurvann.data import fold_models

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--folds", type=Path, required=True)
    ap.add_argument("--fold", type=int, required=True)
    ap.add_argument("--model", type=Path, required=True)
    ap.add_argument("--views", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--limit", type=int, default=None, help="the first N meshes only")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    names = sorted(n for n in fold_models(args.folds, args.fold)
                   if (args.data / "perforated" / "meshes" / f"{n}.ply").exists())[:args.limit]
    res = map_items(mesh_rows, names, names=names, workers=args.workers, desc="confidence",
                    data=args.data, model=args.model, views=args.views)
    rows = [r for x in res if x.ok for r in x.value]
    if args.out:
        args.out.write_text(json.dumps(rows))
    g = np.array([r["g_opt"] for r in rows])
    rel = np.array([r["e_p"] / max(r["e_id"], 1e-12) for r in rows])
    sig = {k: np.array([r[k] for r in rows]) for k in ("corr", "spread", "pixels")}
    sig["snr"] = sig["corr"] / np.maximum(sig["spread"], 1e-12)
    print(f"{len(rows)} images from {sum(x.ok for x in res)} meshes; g_opt median "
          f"{np.median(g):.2f}, e_p / e_id median {np.median(rel):.3f}")
    for k, v in sig.items():
        q = np.quantile(v, [0.25, 0.5, 0.75])
        bins = np.digitize(v, q)
        per = " ".join(f"{np.median(g[bins == b]):.2f}" for b in range(4))
        print(f"{k:7s} rho(g_opt) {spearmanr(v, g)[0]:+.2f}  rho(e_p/e_id) "
              f"{spearmanr(v, rel)[0]:+.2f}  g_opt by quartile {per}")


if __name__ == "__main__":
    main()

"""What the fairing reads, at repair time: per source, the decoded curvature of its image against
the oracle's at the ROI's new vertices and its ring (the rows the fit samples), the hole
pixels' ``t`` error against the oracle's image, and the repair's ratio to Liepa, on the same
holes. A source is a method as ``benchmarks/repair_oracle.py`` names it (``oracle``,
``curvunet@CKPT``, ``curvunet@A.pt+B.pt``); a ``~dH`` suffix adds ``dH`` to its decoded
curvature inside the hole (a constant bias on the target), to see whether the deformation wants
a biased target.

    python benchmarks/vertex_errors.py --data /tmp/real/val curvunet@CKPT.pt curvunet@CKPT.pt~0.5 \
        oracle [--mode c2f]

``--data`` holds ``selected/`` and ``perforated/`` (as for ``benchmarks/repair_oracle.py``).
The repair is the params' with the probe gate off; ``--mode fine`` sets ``coarse_density``
to null. Errors are weighted by vertices (curvature) or pixels (``t``), over every ROI image
the repair rendered (both passes in c2f). Use the val split, never dev, to choose anything.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


class Probed:
    """A source whose output is also compared with the oracle's on the same ROI image, and
    whose decoded curvature inside the hole is offset by ``dH`` (0: its own image)."""

    def __init__(self, source, oracle, dH, *, transform, scale):
        self.source, self.oracle, self.dH = source, oracle, float(dH)
        self.kw = dict(transform=transform, scale=scale)
        self.name, self.probe_ok, self.last, self.rows = "probed", False, None, []

    def set_frame(self, center, s):
        for src in (self.source, self.oracle):        # the repair's frame, for both oracles
            if hasattr(src, "set_frame"):
                src.set_frame(center, s)

    def __call__(self, img):
        from srcurvann.images.colormap import squash, unsquash
        from srcurvann.repair.core import sample_curvature

        p = np.asarray(self.source(img), np.float64)
        if self.dH:                                   # H = -unsquash(t) (sample_curvature)
            q = squash(unsquash(p, **self.kw) - self.dH, **self.kw)
            p = np.where(img.mask, q, p)
        o = np.asarray(self.oracle(img), np.float64)
        roi, hole = img.roi, img.mask & img.valid

        def dh(idx):
            return (sample_curvature(p, img.uv[idx], **self.kw)
                    - sample_curvature(o, img.uv[idx], **self.kw))

        ef, er = dh(roi.free), dh(roi.ring)
        self.rows.append({"free_abs": float(np.abs(ef).sum()), "free_sum": float(ef.sum()),
                          "nfree": len(ef), "ring_abs": float(np.abs(er).sum()),
                          "nring": len(er), "pix_abs": float(np.abs(p - o)[hole].sum()),
                          "npix": int(hole.sum())})
        return p


def mesh_vertex_errors(name, *, data, specs, mode):
    """One mesh: every source's hole error, and Liepa's, with the sums of :class:`Probed`."""
    from srcurvann.core.config import load_params
    from srcurvann.evaluate.metrics import hole_distance
    from srcurvann.evaluate.ratios import _source
    from srcurvann.mesh.io import load_mesh
    from srcurvann.repair.core import repair_mesh
    from srcurvann.repair.run import make_source, repair_kwargs

    data = Path(data)
    cfg = load_params("params.yaml", ["repair.probe=0"]
                      + (["repair.coarse_density=null"] if mode == "fine" else []))
    kw = repair_kwargs(cfg)
    tkw = dict(transform=cfg.curvature.transform, scale=float(cfg.curvature.scale))
    rec = json.loads((data / "perforated" / "holes" / f"{name}.json").read_text())
    Vp, Fp = load_mesh(data / "perforated" / "meshes" / f"{name}.ply")
    Vg, Fg = load_mesh(data / "selected" / "meshes" / f"{name}.ply")
    gt = (Vg, Fg, rec)

    def err(r):
        return hole_distance(Vg, Fg, rec["removed_faces"], r.V, r.F)["mean"]

    out = {"err": {"liepa": err(repair_mesh(Vp, Fp, None, **kw))}}
    for spec in specs:
        method, _, dH = spec.partition("~")
        p = Probed(_source(method, cfg, gt, "models"), make_source("oracle", cfg, gt=gt),
                   float(dH or 0), **tkw)
        out["err"][spec] = err(repair_mesh(Vp, Fp, p, **kw))
        out[spec] = {k: sum(row[k] for row in p.rows) for k in
                     ("free_abs", "free_sum", "nfree", "ring_abs", "nring", "pix_abs", "npix")}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("sources", nargs="+", help="METHOD[~dH], e.g. curvunet@CKPT.pt~0.7")
    ap.add_argument("--mode", choices=("c2f", "fine"), default="c2f")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    from srcurvann.core.executor import map_items
    from srcurvann.evaluate.ratios import summarize

    names = sorted(f.stem for f in (args.data / "perforated" / "holes").glob("*.json"))
    got = map_items(mesh_vertex_errors, names, workers=args.workers, desc="vertex errors",
                    data=str(args.data), specs=list(args.sources), mode=args.mode)
    for n, r in zip(names, got):
        if not r.ok:
            print(f"FAILED {n}: {r.error}")
    res = {n: r.value for n, r in zip(names, got) if r.ok}
    if args.json:
        args.json.write_text(json.dumps(res, indent=1))
    summ = summarize({n: v["err"] for n, v in res.items()}, list(res), args.sources)
    print(f"{len(res)} meshes from {args.data}, {args.mode}, probe gate off")
    print(f"{'source':>40} {'median':>7} {'gmean':>6} {'worst':>6} {'|dH| new':>8} "
          f"{'dH bias':>8} {'|dH| ring':>9} {'t L1':>7}")
    for s in args.sources:
        a = np.array([v["err"][s] / v["err"]["liepa"] for v in res.values()])
        t = {k: sum(v[s][k] for v in res.values()) for k in next(iter(res.values()))[s]}
        nf, nr, npx = max(t["nfree"], 1), max(t["nring"], 1), max(t["npix"], 1)
        print(f"{s[-40:]:>40} {summ[s][0]:7.3f} {np.exp(np.log(a).mean()):6.3f} "
              f"{summ[s][2]:6.3f} {t['free_abs'] / nf:8.3f} {t['free_sum'] / nf:+8.3f} "
              f"{t['ring_abs'] / nr:9.3f} {t['pix_abs'] / npx:7.4f}")


if __name__ == "__main__":
    main()

"""What the fairing reads, at repair time: per source, the decoded curvature of its image against
the oracle's at the ROI's new vertices and its ring (the rows the fit samples), the hole
pixels' ``t`` error against the oracle's image, and the repair's ratio to Liepa, on the same
holes. A source spec ``CKPT[@dH]`` adds ``dH`` to the decoded curvature inside the hole (a
constant bias on the target), to see whether the deformation wants a biased target.

    python benchmarks/vertex_errors.py --data /tmp/real/val CKPT.pt CKPT.pt@0.5 [--mode c2f]

``--data`` holds ``selected/`` and ``perforated/`` (as for ``benchmarks/repair_oracle.py``).
The repair is the params' with the probe gate off; ``--mode fine`` sets ``coarse_density``
to null. Errors are weighted by vertices (curvature) or pixels (``t``), over every ROI image
the repair rendered (both passes in c2f). Use the val split, never dev, to choose anything.
"""
from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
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
        self.oracle.set_frame(center, s)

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


def mesh_errors(args):
    data, name, specs, mode = args
    from srcurvann.core.config import load_params
    from srcurvann.evaluate.metrics import hole_distance
    from srcurvann.mesh.io import load_mesh
    from srcurvann.repair.core import repair_mesh
    from srcurvann.repair.run import make_source, repair_kwargs

    cfg = load_params("params.yaml", ["repair.probe=0"]
                      + (["repair.coarse_density=null"] if mode == "fine" else []))
    kw = repair_kwargs(cfg)
    tkw = dict(transform=cfg.curvature.transform, scale=float(cfg.curvature.scale))
    rec = json.loads((data / "perforated" / "holes" / f"{name}.json").read_text())
    Vp, Fp = load_mesh(data / "perforated" / "meshes" / f"{name}.ply")
    Vg, Fg = load_mesh(data / "selected" / "meshes" / f"{name}.ply")
    lie = repair_mesh(Vp, Fp, None, **kw)
    e_lie = hole_distance(Vg, Fg, rec["removed_faces"], lie.V, lie.F)["mean"]
    out = {}
    for spec in specs:
        ck, _, dH = spec.partition("@")
        src = (make_source("oracle", cfg, gt=(Vg, Fg, rec)) if ck == "oracle"
               else make_source("curvunet", cfg, checkpoint=ck))
        p = Probed(src, make_source("oracle", cfg, gt=(Vg, Fg, rec)), float(dH or 0), **tkw)
        r = repair_mesh(Vp, Fp, p, **kw)
        e = hole_distance(Vg, Fg, rec["removed_faces"], r.V, r.F)["mean"]
        tot = {k: sum(row[k] for row in p.rows) for k in
               ("free_abs", "free_sum", "nfree", "ring_abs", "nring", "pix_abs", "npix")}
        out[spec] = {"ratio": e / e_lie, **tot}
    return name, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("sources", nargs="+", help="CKPT[@dH] or oracle[@dH]")
    ap.add_argument("--mode", choices=("c2f", "fine"), default="c2f")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    names = sorted(f.stem for f in (args.data / "perforated" / "holes").glob("*.json"))
    res = {}
    with ProcessPoolExecutor(args.workers) as ex:
        for name, out in ex.map(mesh_errors, [(args.data, n, args.sources, args.mode)
                                              for n in names]):
            res[name] = out
    if args.json:
        args.json.write_text(json.dumps(res, indent=1))
    print(f"{len(res)} meshes from {args.data}, {args.mode}, probe gate off")
    print(f"{'source':>40} {'median':>7} {'gmean':>6} {'worst':>6} {'|dH| new':>8} "
          f"{'dH bias':>8} {'|dH| ring':>9} {'t L1':>7}")
    for s in args.sources:
        a = np.array([r[s]["ratio"] for r in res.values()])
        t = {k: sum(r[s][k] for r in res.values()) for k in next(iter(res.values()))[s]}
        nf, nr, npx = max(t["nfree"], 1), max(t["nring"], 1), max(t["npix"], 1)
        print(f"{s[-40:]:>40} {np.median(a):7.3f} {np.exp(np.log(a).mean()):6.3f} "
              f"{a.max():6.3f} {t['free_abs'] / nf:8.3f} {t['free_sum'] / nf:+8.3f} "
              f"{t['ring_abs'] / nr:9.3f} {t['pix_abs'] / npx:7.4f}")


if __name__ == "__main__":
    main()

"""How much the repair loses to errors of a given kind in its target: the oracle's image, or a
share of the oracle's correction, plus a random field of a given smoothness and size, fed to the
repair as its image source. It calibrates what a prior's image errors cost at repair time.

    python benchmarks/target_noise.py --data /tmp/real/val [/tmp/real/val_s1 ...] \
        --specs oracle share:0.5 noise:4:0.03 share:0.5+noise:4:0.02 [--json OUT.json]

A spec is ``oracle``, ``share:A`` (``t + A (oracle - t)``, ``t`` the rendering: A = 0 is the
identity, 1 the oracle), ``noise:SIGMA:AMP`` (the oracle plus Gaussian-smoothed white noise of
``SIGMA`` pixels, scaled so that its mean absolute value over the hole pixels is ``AMP`` in
``t`` units, clipped to [0, 1]; SIGMA 0: unsmoothed), or ``share:A+noise:SIGMA:AMP``. The noise
of each ROI image is seeded by the mesh's name and the image's order, so a run is reproducible.
Every repair takes the params' settings (coarse to fine by default; sources that read the
ground truth are never probed). Prints, per spec, the median ratio to Liepa over the meshes, the
meshes better, the worst and the geometric mean (``--json``: each mesh's hole errors, Liepa's
under ``liepa``). For scale: the shipped prior's hole L1 on the
native-resolution val pairs is 0.046 (``benchmarks/pair_metrics.py``). Use the val split, never
dev.
"""
from __future__ import annotations

import argparse
import json
import zlib
from pathlib import Path

import numpy as np


def parse_spec(spec: str) -> tuple[float, float, float]:
    """``(share, sigma, amp)`` of a spec (module notes)."""
    share, sigma, amp = 1.0, 0.0, 0.0
    for part in spec.split("+"):
        kind, *vals = part.split(":")
        if kind == "oracle" and not vals:
            continue
        if kind == "share" and len(vals) == 1:
            share = float(vals[0])
        elif kind == "noise" and len(vals) == 2:
            sigma, amp = float(vals[0]), float(vals[1])
        else:
            raise ValueError(f"bad spec part '{part}' (oracle, share:A, noise:SIGMA:AMP)")
    return share, sigma, amp


class PerturbedOracle:
    """An image source: ``t + share (oracle - t)`` plus, inside the hole, a random field of
    ``sigma`` pixels' smoothness and mean absolute value ``amp`` (module notes)."""

    probe_ok = False                  # it reads the ground truth, as the oracle does

    def __init__(self, oracle, share: float, sigma: float, amp: float, seed: int):
        self.oracle, self.share, self.sigma, self.amp = oracle, share, sigma, amp
        self.seed, self.calls = seed, 0
        self.name = "perturbed-oracle"

    def set_frame(self, center, s):
        self.oracle.set_frame(center, s)

    def __call__(self, img):
        from scipy.ndimage import gaussian_filter

        self.calls += 1
        t = np.asarray(img.t, np.float64)
        out = t + self.share * (np.asarray(self.oracle(img), np.float64) - t)
        if self.amp == 0 or not img.mask.any():
            return out
        rng = np.random.default_rng([self.seed, self.calls])
        n = rng.standard_normal(t.shape)
        if self.sigma > 0:
            n = gaussian_filter(n, self.sigma, mode="reflect")
        n *= self.amp / np.abs(n[img.mask]).mean()
        return np.where(img.mask, np.clip(out + n, 0.0, 1.0), out)


def mesh_case(item, *, specs, params):
    """Hole error of Liepa's fill (``liepa``) and of every spec on one perforated mesh
    ``(data, name)``."""
    from srcurvann.core.config import load_params
    from srcurvann.evaluate.metrics import hole_distance
    from srcurvann.mesh.io import load_mesh
    from srcurvann.repair.core import repair_mesh
    from srcurvann.repair.run import make_source, repair_kwargs

    data, name = Path(item[0]), item[1]
    cfg = load_params(params, [])
    Vp, Fp = load_mesh(data / "perforated" / "meshes" / f"{name}.ply")
    Vg, Fg = load_mesh(data / "selected" / "meshes" / f"{name}.ply")
    rec = json.loads((data / "perforated" / "holes" / f"{name}.json").read_text())
    kw = repair_kwargs(cfg)

    def err(source):
        r = repair_mesh(Vp, Fp, source, **kw)
        return hole_distance(Vg, Fg, rec["removed_faces"], r.V, r.F)["mean"]

    out = {"liepa": err(None)}
    for spec in specs:
        oracle = make_source("oracle", cfg, gt=(Vg, Fg, rec))
        out[spec] = err(PerturbedOracle(oracle, *parse_spec(spec), seed=zlib.crc32(name.encode())))
    return out


def main():
    from srcurvann.core.executor import map_items

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, nargs="+", required=True)
    ap.add_argument("--specs", nargs="+", default=["oracle", "share:0.5", "noise:4:0.03"])
    ap.add_argument("--params", type=Path, default=Path("params.yaml"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    for s in args.specs:
        parse_spec(s)                                   # fail before any work
    items = [(str(d), p.stem) for d in args.data
             for p in sorted((d / "perforated" / "meshes").glob("*.ply"))]
    res = map_items(mesh_case, items, names=[f"{d}/{n}" for d, n in items], workers=args.workers,
                    desc="target noise", specs=args.specs, params=str(args.params))
    got = {f"{d}/{n}": r.value for (d, n), r in zip(items, res) if r.ok}
    for (d, n), r in zip(items, res):
        if not r.ok:
            print(f"FAILED {d}/{n}: {r.error}")
    from srcurvann.evaluate.ratios import summarize

    print(f"{len(got)} meshes; per spec: median ratio to Liepa, better, worst, geometric mean")
    for s, (med, better, worst) in summarize(got, list(got), args.specs).items():
        gmean = np.exp(np.mean([np.log(g[s] / g["liepa"]) for g in got.values()]))
        print(f"  {s:<28} {med:.3f}, {better}/{len(got)}, worst {worst:.3f}, {gmean:.3f}")
    if args.json:
        from srcurvann.core.atomic import write_json

        write_json(args.json, got)


if __name__ == "__main__":
    main()

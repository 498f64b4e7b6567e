"""What the probe gate sees and what it would decide: per perforated mesh, the pooled probe ratio
of the source at each gain next to the real hole ratio at that gain, and the figures of the
policies a gate could follow (a fixed gain with the identity fallback; the gain the probes like).

    python benchmarks/probe_gate.py --data /tmp/real/val [--checkpoint CURVUNET.pt]
                                    [--gains 0.75 1 1.25 1.5] [--threshold 1.0] [--workers 2]

``--data`` holds ``selected/`` and ``perforated/`` (as for ``benchmarks/repair_oracle.py``). The
repair settings are the params' (coarse to fine by default); the probes are the params'
``repair.probe`` per probed hole (3 when the params say 0). Choose the policy on the train-real
val split, never on the dev set. ``--check`` also places one probe exactly at each benchmark
hole of the ground truth, which must reproduce that hole's real ratio (the probe measures what
a repair would do there; a probe next to a hole differs from the hole by its surface only).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def mesh_study(name, *, data, checkpoint, gains, params, check):
    """Real mesh ratios (gain 0 and each gain) and pooled probe ratios (each gain) of one mesh."""
    import dataclasses

    from srcurvann.core.config import load_params
    from srcurvann.dataset.perforate import load_case
    from srcurvann.evaluate.metrics import hole_distance
    from srcurvann.repair.core import repair_mesh
    from srcurvann.repair.run import make_source
    from srcurvann.repair.settings import RepairSettings
    from srcurvann.roi.source import Scaled

    kw = RepairSettings.from_config(load_params(params, []))
    src = make_source("curvunet", kw.render, checkpoint=checkpoint)
    probes = kw.probe or 3
    c = load_case(data, name)
    Vp, Fp, Vg, Fg, rec = c.V, c.F, c.Vg, c.Fg, c.record
    base = dataclasses.replace(kw, probe=0)

    def err(r):
        return hole_distance(Vg, Fg, rec["removed_faces"], r.V, r.F)["mean"]

    el = err(repair_mesh(Vp, Fp, None, base))
    real = {g: err(repair_mesh(Vp, Fp, Scaled(src, g), base)) / el for g in [0.0, *gains]}
    rp = repair_mesh(Vp, Fp, src, dataclasses.replace(kw, probe=probes,
                                                      probe_gains=tuple(gains),
                                                      probe_threshold=float("inf")))
    out = {"real": real, "probe": rp.probe["ratios"], "probes": rp.probe["probes"],
           "each": rp.probe["each"]}
    if check:
        out["check"] = at_holes(Vp, Fp, Vg, Fg, rec, src, kw)
    return out


def at_holes(Vp, Fp, Vg, Fg, rec, src, kw):
    """``(probe ratio, real ratio)`` per benchmark hole, the probe cut exactly where the hole
    was, on the ground truth (no other hole open)."""
    from srcurvann.evaluate.metrics import hole_distance
    from srcurvann.mesh import topology as topo
    from srcurvann.mesh.grow import grow_holes
    from srcurvann.mesh.normalize import normalize
    import dataclasses

    from srcurvann.repair.core import repair_mesh
    from srcurvann.repair.hole import repair_hole
    from srcurvann.repair.probe import make_probe, probe_error
    from srcurvann.roi.fill import Fill

    _, c, s = normalize(Vp)
    fill = Fill((Vg - c) * s, Fg, len(Vg), len(Fg))
    vf = topo.vertex_faces(Fg, len(Vg))
    seeds = np.asarray(rec["seeds"], np.int64)
    label = grow_holes(Vg, topo.vertex_adjacency(Fg, len(Vg)), seeds, rec["target_vertices"])
    base = dataclasses.replace(kw, probe=0)
    rl, rs = repair_mesh(Vp, Fp, None, base), repair_mesh(Vp, Fp, src, base)
    out = []
    for k, seed in enumerate(seeds):
        size = int((label == k).sum())
        p, _ = make_probe(fill, vf, {"vertices": -np.ones(size, np.int64), "loops": []},
                          int(seed), coarse_density=kw.coarse_density, rings=kw.rings,
                          fill_kw={"time_limit_s": kw.fill_time_limit_s})
        hf = [h["faces"] for h in rec["holes"] if np.isin(Fg[h["faces"]], [seed]).any()]
        if p is None or not hf:
            continue
        pos = repair_hole(p.fine, p.coarse, src, {"deformed": False}, kw)
        e = p.liepa_error if pos is None else probe_error(p.fine, pos, p.truth)
        real = (hole_distance(Vg, Fg, hf[0], rs.V, rs.F)["mean"]
                / hole_distance(Vg, Fg, hf[0], rl.V, rl.F)["mean"])
        out.append((e / p.liepa_error, real))
    return out


def summary(values):
    v = np.asarray(values)
    return f"{np.median(v):.3f}, {int((v < 1 - 1e-9).sum())}/{len(v)}, worst {v.max():.3f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--checkpoint", default="src/srcurvann/models/curvunet.pt")
    ap.add_argument("--gains", type=float, nargs="+", default=[0.75, 1.0, 1.25, 1.5])
    ap.add_argument("--threshold", type=float, default=1.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--params", type=Path, default=Path("params.yaml"))
    ap.add_argument("--check", action="store_true", help="also probe at the benchmark's holes")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    from srcurvann.core.executor import map_items

    from srcurvann.dataset.perforate import case_names

    names = case_names(args.data)
    res = map_items(mesh_study, names, workers=args.workers, desc="probe gate", data=str(args.data),
                    checkpoint=args.checkpoint, gains=args.gains, params=str(args.params),
                    check=args.check)
    ok = {n: r.value for n, r in zip(names, res) if r.ok}
    for n, r in zip(names, res):
        if not r.ok:
            print(f"FAILED {n}: {r.error}")
    gains, tau = args.gains, args.threshold
    print(f"{'mesh':>24} " + " ".join(f"real@{g:g}".rjust(8) for g in [0.0, *gains])
          + " " + " ".join(f"probe@{g:g}".rjust(9) for g in gains))
    for n, v in ok.items():
        pr = [v["probe"].get(g) for g in gains]
        print(f"{n:>24} " + " ".join(f"{v['real'][g]:8.3f}" for g in [0.0, *gains]) + " "
              + " ".join(f"{x:9.3f}" if x is not None else f"{'-':>9}" for x in pr))
    print(f"\n{len(ok)} meshes from {args.data}; median, better than Liepa, worst")
    for g in gains:
        gated = [v["real"][0.0] if (v["probe"].get(g) or 0) > tau else v["real"][g]
                 for v in ok.values()]
        print(f"  {f'gain {g:g}, no gate':<32} {summary([v['real'][g] for v in ok.values()])}")
        print(f"  {f'gain {g:g}, gate at {tau:g}':<32} {summary(gated)}")
    chosen = []
    for v in ok.values():
        known = {g: r for g, r in v["probe"].items() if r is not None}
        g = min(known, key=lambda k: (known[k], k)) if known else 1.0
        chosen.append(v["real"][0.0] if known and known[g] > tau else v["real"][g])
    print(f"  {f'the probes gain, gate at {tau:g}':<32} {summary(chosen)}")
    if args.check:
        pairs = [x for v in ok.values() for x in v.get("check", [])]
        if pairs:
            a, b = np.asarray(pairs).T
            print(f"\nprobes at the benchmark's holes: {len(a)} holes, median |probe - real| "
                  f"{np.median(np.abs(a - b)):.3f}, correlation {np.corrcoef(a, b)[0, 1]:.3f}")
    if args.json:
        args.json.write_text(json.dumps(ok, indent=1, default=str))


if __name__ == "__main__":
    main()

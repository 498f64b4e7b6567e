"""Replay gate policies on stored probes: what other pools, thresholds and fallbacks would have
given, without repairing anything again.

    python benchmarks/probe_gate.py --data /tmp/real/val --gains 0 1 --json /tmp/pg/val.json
    python benchmarks/gate_replay.py --set "draws 0-2" /tmp/pg/val.json /tmp/pg/val_s1.json ... \
                                     [--set NAME FILE ...] [--probes 3]

``probe_gate.py --gains 0 1`` stores, per mesh, the real hole ratio to Liepa of the identity
(gain 0) and of the source (gain 1), and every probe (its hole, Liepa's error, its truth points,
and each gain's ratio). A gate only chooses among those repairs, so a policy's figure per mesh
is the source's real ratio where the pooled probes pass, else the fallback's: the identity's,
or, with the ``probed`` fallback, the identity's where its own pooled probes are at most 1 and
Liepa's (1) where they are above; with ``liepa``, Liepa's (1). ``--gains 0.5 1.0`` lets the
probes choose the gain among those (``repair.probe_gains``). The end-to-end benchmark
reproduces these figures (the model
card: "The gate's pool and fallback").

A policy's ``margin`` (``repair.probe_margin``) lowers its threshold by that many R^2 of error
per probe point over Liepa's (R the probed hole's radius;
:func:`srcurvann.repair.probe.gate_threshold`), from the stored probes alone.

Pools: ``total`` and ``median`` (:func:`srcurvann.repair.probe.pool_ratios`, the repair's);
candidates not in the library: ``holes`` (each probed hole's probes pooled by ``total``, then
the geometric mean over the holes) and ``robust`` (each hole's median ratio, weighted by its
probes' median Liepa error times points). ``--probes K`` keeps the first K probes of each hole
(files stored with more probes per hole: ``repair.probe`` in ``--params`` of probe_gate).
Choose on the val split, never on dev.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

POLICIES = [("total", 1.0, "identity", 0.0), ("total", 0.95, "identity", 0.0),
            ("total", 1.0, "probed", 0.0), ("total", 1.0, "liepa", 0.0),
            ("total", 0.95, "liepa", 0.0), ("total", 0.85, "liepa", 0.0),
            ("total", 1.0, "liepa", 0.01), ("total", 1.0, "liepa", 0.015),
            ("total", 1.0, "liepa", 0.02), ("total", 1.0, "liepa", 0.03),
            ("total", 1.0, "liepa", 0.04), ("total", 1.0, "identity", 0.02),
            ("median", 1.0, "identity", 0.0), ("holes", 1.0, "identity", 0.0),
            ("holes", 1.0, "probed", 0.0), ("holes", 0.95, "probed", 0.0),
            ("robust", 1.0, "identity", 0.0)]


def _by_hole(each):
    holes = {}
    for e in each:
        holes.setdefault(e["hole"], []).append(e)
    return holes.values()


def pooled(each, gain: str, how: str):
    """One figure of the probes ``each`` at ``gain`` (module notes), or None for no probe."""
    from srcurvann.repair.probe import pool_ratios

    if not each:
        return None
    if how in ("total", "median"):
        return pool_ratios([e["ratios"][gain] for e in each], [e["liepa"] for e in each],
                           [e["points"] for e in each], how)
    per, wts = [], []
    for ee in _by_hole(each):
        r = np.array([e["ratios"][gain] for e in ee])
        w = np.array([e["liepa"] * e["points"] for e in ee])
        if how == "holes":
            per.append((w * r).sum() / w.sum())
        elif how == "robust":
            per.append(np.median(r))
            wts.append(np.median(w))
        else:
            raise ValueError(f"unknown pool '{how}'")
    if how == "holes":
        return float(np.exp(np.log(np.maximum(per, 1e-12)).mean()))
    return float(np.dot(per, wts) / np.sum(wts))


def first_probes(each, k: int | None):
    """The first ``k`` probes of every hole (all for None)."""
    if k is None:
        return each
    seen, out = {}, []
    for e in each:
        seen[e["hole"]] = seen.get(e["hole"], 0) + 1
        if seen[e["hole"]] <= k:
            out.append(e)
    return out


def replay(case: dict, how: str, threshold: float, fallback: str, k=None,
           gains=("1.0",), margin: float = 0.0) -> float:
    """A mesh's ratio to Liepa under one gate policy: the real ratio at the gain
    :func:`srcurvann.repair.gate.decide` picks from the pooled probes (``threshold`` less the
    ``margin``, :func:`srcurvann.repair.gate.gate_threshold`), Liepa's 1.0 for none."""
    from srcurvann.repair.gate import decide, gate_threshold
    from srcurvann.repair.probe import pooled_scale

    each = first_probes(case["each"], k)
    ratios = {float(g): pooled(each, g, how) for g in gains}
    if fallback == "probed" and 0.0 not in ratios:
        ratios[0.0] = pooled(each, "0.0", how)
    if margin > 0:
        sc = pooled_scale(each)
        threshold = gate_threshold(threshold, margin, sc["radius2"], sc["liepa"])
    g = decide(ratios, threshold, fallback, [float(x) for x in gains])
    return 1.0 if g is None else case["real"][next(x for x in [*gains, "0.0"] if float(x) == g)]


def summary(v) -> str:
    v = np.asarray(v)
    return (f"{np.median(v):.3f}, {int((v < 1 - 1e-9).sum())}/{len(v)}, {int((v > 1.02).sum())} "
            f"above 1.02, worst {v.max():.3f}; {np.exp(np.log(v).mean()):.3f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", nargs="+", action="append", required=True, metavar="NAME FILE",
                    help="a name and the probe_gate.py --json files of one set of cases")
    ap.add_argument("--probes", type=int, default=None)
    ap.add_argument("--gains", nargs="+", default=["1.0"],
                    help="the gains the probes choose among (stored by probe_gate --gains)")
    args = ap.parse_args()
    sets = {}
    for name, *files in args.set:
        cases = {}
        for f in files:
            for mesh, v in json.loads(Path(f).read_text()).items():
                need = {"0.0", "1.0", *args.gains}
                if not need <= set(v["real"]):
                    raise SystemExit(f"{f}: stored without gains {sorted(need)} "
                                     f"(probe_gate --gains 0 ...)")
                cases[f"{f}:{mesh}"] = v
        sets[name] = cases
    print("| gate (pool, threshold, fallback) | " + " | ".join(
        f"{n} ({len(c)})" for n, c in sets.items()) + " |")
    print("|---" * (len(sets) + 1) + "|")
    print("| no gate | " + " | ".join(summary([v["real"]["1.0"] for v in c.values()])
                                     for c in sets.values()) + " |")
    print("| identity | " + " | ".join(summary([v["real"]["0.0"] for v in c.values()])
                                      for c in sets.values()) + " |")
    for how, tau, fb, margin in POLICIES:
        name = f"{how}, {tau:g}, {fb}" + (f", margin {margin:g}" if margin else "")
        print(f"| {name} | " + " | ".join(
            summary([replay(v, how, tau, fb, args.probes, args.gains, margin)
                     for v in c.values()]) for c in sets.values()) + " |")


if __name__ == "__main__":
    main()

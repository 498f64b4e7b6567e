"""Peak resident memory and wall time of every pipeline stage, each run as its own process.

    python benchmarks/stage_memory.py [--out /tmp/srcurvann-mem] [key=value ...]

Runs the stages in pipeline order into a scratch folder (``--out``) with the repository's
``params.yaml`` plus the overrides (e.g. ``train.steps=20`` to keep training short), and prints
per stage the wall time and the peak RSS of the largest process it ran (the stage or one of its
worker processes; ``getrusage(RUSAGE_CHILDREN)`` of a wrapper process per stage).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

WRAP = ("import resource, subprocess, sys; r = subprocess.run(sys.argv[1:]); "
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, r.returncode)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("/tmp/srcurvann-mem"))
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    o = args.out
    stages = [
        ("generate", ["--out", o / "synthetic"]),
        ("select", ["--src", o / "synthetic", "--out", o / "selected", "--reports", o / "rs"]),
        ("perforate", ["--src", o / "selected", "--out", o / "perforated"]),
        ("patches", ["--src", o / "selected", "--out", o / "patches", "--reports", o / "rp"]),
        ("augment", ["--src", o / "patches", "--out", o / "shards"]),
        ("train", ["--arch", "lama", "--shards", o / "shards", "--out", o / "models" / "lama",
                   "--logs", o / "logs" / "lama"]),
        ("train", ["--arch", "aot", "--shards", o / "shards", "--out", o / "models" / "aot",
                   "--logs", o / "logs" / "aot"]),
        ("evaluate_images", ["--shards", o / "shards", "--models", o / "models",
                             "--out", o / "inpainting.json", "--report", o / "inpainting.md"]),
        ("repair", ["--src", o / "perforated", "--gt", o / "selected", "--models", o / "models",
                    "--out", o / "repaired"]),
        ("evaluate", ["--src", o / "perforated", "--gt", o / "selected", "--repaired",
                      o / "repaired", "--out", o / "hausdorff.json", "--reports", o / "reports"]),
    ]
    print(f"{'stage':>16} {'seconds':>8} {'peak RSS MiB':>13} {'rc':>3}")
    for name, paths in stages:
        cmd = [sys.executable, "-c", WRAP, sys.executable, "-m", f"stages.{name}",
               *map(str, paths), "train.resume=false", *args.overrides]
        t0 = time.perf_counter()
        res = subprocess.run(cmd, capture_output=True, text=True)
        dt = time.perf_counter() - t0
        rss, rc = res.stdout.split()[-2:]
        label = name if name != "train" else f"train {paths[1]}"
        print(f"{label:>16} {dt:>8.1f} {int(rss) / 1024:>13.0f} {rc:>3}", flush=True)


if __name__ == "__main__":
    main()

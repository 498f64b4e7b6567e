"""What a fresh install of the package costs, and how fast its command starts.

    python benchmarks/install.py [--tree DIR] [--extra pipeline] [--keep VENV]

In a new virtual environment (a temporary folder unless ``--keep`` names one): ``pip install
torch==2.13.0`` (the CPU wheel, as the README says), then ``pip install -c constraints.txt
TREE[EXTRA]`` (``--tree``: a checkout, default this one). Prints the seconds of each step, the
packages installed, the environment's size in MB, and the median wall seconds of five runs each
of ``srcurvann repair --help`` and of ``import srcurvann`` (bytecode written by the first).
Give ``--tree`` a worktree of an older commit to measure both side by side.
"""
from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(cmd, **kw) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, **kw)
    return time.perf_counter() - t0


def size_mb(folder: Path) -> float:
    total = 0
    for dirpath, _, files in os.walk(folder):
        for f in files:
            p = Path(dirpath) / f
            if not p.is_symlink():
                total += p.stat().st_size
    return total / 2 ** 20


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", type=Path, default=ROOT)
    ap.add_argument("--extra", default=None, help="an extra to install with it (pipeline, dev)")
    ap.add_argument("--keep", type=Path, default=None, help="make the environment here, keep it")
    args = ap.parse_args()
    tmp = None
    venv = args.keep
    if venv is None:
        tmp = tempfile.mkdtemp(prefix="srcurvann-install-")
        venv = Path(tmp) / "venv"
    try:
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        py = str(venv / "bin" / "python")
        t_torch = run([py, "-m", "pip", "install", "--quiet", "torch==2.13.0"])
        target = str(args.tree.resolve()) + (f"[{args.extra}]" if args.extra else "")
        t_rest = run([py, "-m", "pip", "install", "--quiet", "-c",
                      str(args.tree / "constraints.txt"), target])
        listed = subprocess.run([py, "-m", "pip", "list", "--format=freeze"], check=True,
                                capture_output=True, text=True).stdout.split()
        pkgs = [p for p in listed if not p.lower().startswith(("pip==", "setuptools=="))]
        exe = str(venv / "bin" / "srcurvann")
        run([exe, "repair", "--help"])                  # writes the bytecode once
        helps = [run([exe, "repair", "--help"]) for _ in range(5)]
        imports = [run([py, "-c", "import srcurvann"]) for _ in range(5)]
        print(f"tree {args.tree} extra {args.extra or '-'}")
        print(f"install seconds: torch {t_torch:.1f}, the rest {t_rest:.1f}, "
              f"total {t_torch + t_rest:.1f}")
        print(f"packages: {len(pkgs)} (pip and setuptools not counted)")
        print(f"size: {size_mb(venv):.0f} MB")
        print(f"srcurvann repair --help: {statistics.median(helps):.2f} s (median of 5)")
        print(f"import srcurvann: {statistics.median(imports):.2f} s (median of 5)")
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()

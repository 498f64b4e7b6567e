"""The fairing's linear solves: ``solve_spd`` (LAPACK's dense Cholesky up to ``DENSE_MAX``
unknowns, Eigen's sparse one above) against SuperLU's LU.

    python benchmarks/fairing_solver.py MESH [MESH ...] [--repeats 3]

Repairs each mesh with ``srcurvann repair MESH --inpainter identity`` in this process, recording
every damped normal-equation system the fairing solves (``srcurvann.repair.deform.solve_spd`` is
wrapped for the recording only), then solves each recorded system with both solvers, one after
the other system by system (so a loaded machine slows both alike), and prints per mesh the
systems' sizes, both totals, their ratio and the largest relative difference of the solutions.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.sparse.linalg import spsolve

from srcurvann.cli import main as cli_main
from srcurvann.repair import deform


def record_systems(mesh: Path) -> list:
    """The ``(M, rhs)`` pairs the fairing solves while repairing ``mesh``."""
    systems, solve = [], deform.solve_spd

    def recording(M, rhs):
        systems.append((M.copy(), np.array(rhs)))
        return solve(M, rhs)

    deform.solve_spd = recording
    try:
        with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stderr(io.StringIO()):
            rc = cli_main(["repair", str(mesh), "-o", str(Path(tmp) / "out.ply"),
                           "--inpainter", "identity"])
    finally:
        deform.solve_spd = solve
    if rc != 0:
        raise SystemExit(f"{mesh}: srcurvann repair exited {rc}")
    return systems


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("meshes", nargs="+", type=Path)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    print("| mesh | systems | unknowns median (max) | SuperLU s | Cholesky s | ratio | max rel. diff |")
    print("|---|---|---|---|---|---|---|")
    for mesh in a.meshes:
        systems = record_systems(mesh)
        t_lu = t_ch = 0.0
        diff = 0.0
        for _ in range(a.repeats):
            for M, rhs in systems:
                t0 = time.perf_counter()
                x_lu = spsolve(M, rhs)
                t1 = time.perf_counter()
                x_ch = deform.solve_spd(M, rhs)
                t2 = time.perf_counter()
                t_lu, t_ch = t_lu + t1 - t0, t_ch + t2 - t1
                scale = max(float(np.abs(x_lu).max()), 1e-300)
                diff = max(diff, float(np.abs(x_lu - x_ch).max()) / scale)
        n = [M.shape[0] for M, _ in systems]
        print(f"| {mesh.name} | {len(systems)} | {int(np.median(n))} ({max(n)}) | {t_lu:.2f} | "
              f"{t_ch:.2f} | {t_ch / max(t_lu, 1e-12):.2f} | {diff:.1e} |")


if __name__ == "__main__":
    main()

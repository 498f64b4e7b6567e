"""Seconds per mesh of ``srcurvann repair`` as a user runs it (load, clean, repair, write).

    python benchmarks/cli_repair.py --data /tmp/devrun [--inpainter NAME] [--set key=value ...]

Runs the console command's ``main`` in this process on every ``perforated/meshes/*.ply`` under
``--data`` (the default image source unless ``--inpainter`` names one), and prints seconds per
mesh with the faces and the source used, then the median and the worst. The first call also
pays for imports and for loading the model; it is reported apart.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import tempfile
import time
from pathlib import Path

import numpy as np

from srcurvann.cli import main as cli_main
from srcurvann.dataset.perforate import case_names
from srcurvann.mesh.io import load_mesh


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--inpainter", default=None)
    ap.add_argument("--set", nargs="*", default=[])
    args = ap.parse_args()
    names = [args.data / "perforated" / "meshes" / f"{n}.ply" for n in case_names(args.data)]
    secs = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i, path in enumerate(names):
            argv = ["repair", str(path), "-o", str(Path(tmp) / f"{path.stem}.ply")]
            argv += ["--inpainter", args.inpainter] if args.inpainter else []
            for s in args.set:
                argv += ["--set", s]
            err = io.StringIO()
            t0 = time.perf_counter()
            with contextlib.redirect_stderr(err):
                rc = cli_main(argv)
            dt = time.perf_counter() - t0
            source = next((ln.split("image source ")[1] for ln in err.getvalue().splitlines()
                           if "image source" in ln), "?")
            faces = len(load_mesh(path)[1])
            print(f"{path.stem:>20} {faces:>7} faces  {dt:6.2f} s  rc={rc}  {source}", flush=True)
            if i > 0:
                secs[path.stem] = dt
    v = np.array(list(secs.values()))
    print(f"\n{len(v)} meshes (the first, which loads the model, left out): median {np.median(v):.2f} s, "
          f"worst {v.max():.2f} s ({max(secs, key=secs.get)})")


if __name__ == "__main__":
    main()

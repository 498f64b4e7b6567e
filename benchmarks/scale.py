"""Repair at scan scale: wall seconds and peak memory against mesh size and hole count.

    python benchmarks/scale.py --out /tmp/scale [--mesh ../shared/meshes/dev/armadillo.obj]
        [--tree before=/tmp/baseline] [--cases 86k-5 86k-100 346k-5 346k-100 1.4m-100 5.5m-1000]

Inputs (made once into ``--out/inputs``, seeded): the mesh Loop-subdivided 0, 1, 2 and 3 times
(``86k``, ``346k``, ``1.4m``, ``5.5m`` faces for the dev armadillo), perforated by the benchmark
rule with 5 holes (2-10 % of the vertices, the ``perforate`` defaults), 100 or 1,000 holes (1-2 %
of the vertices in all: 8 to 30 boundary edges each at 1.4m and 5.5m). ``5.5m-1000`` runs only
when ``--cases`` names it (minutes, and about 20 GB to make its input).

Per case and per source tree (``--tree NAME=PATH``: a checkout whose ``src/`` is put first on
``PYTHONPATH``; ``after`` is this checkout and always runs), two child processes:

- ``liepa``: :func:`srcurvann.roi.fill.liepa_fill` alone on the loaded, normalized mesh
  (the seconds of the call, measured inside the child);
- ``repair``: the whole ``srcurvann repair IN -o OUT`` command as a user runs it (load, clean,
  fill, render, inpaint, deform, write), with the default image source of that tree.

With ``--uv``, each case is also written as OBJ twice, untextured and textured (box-projected
corner UVs in six tiles of a 2,048-pixel atlas, as a photogrammetry scan has charts), and this
tree repairs both: the seconds and memory the texture adds (reading ``vt``, carrying the corners,
charting and painting the fill, writing the MTL and the atlas).

A giant hole (``--giant``): a 3,000-edge loop on a tube, repaired by the command; it must come
back in seconds, filled or left open with the reason.

Peak memory is the largest sum of the resident set sizes of the child and all its descendants,
sampled every 50 ms (workers included). Results of trees other than ``after`` are cached in
``--out/results-NAME-COMMIT.json`` by the tree's commit, so the baseline of a fixed commit is
measured once and printed beside every later run; ``--fresh`` measures everything again.
The table ends with each case's ratio after / before.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]
CASES = {"86k-5": (0, 5), "86k-100": (0, 100), "346k-5": (1, 5), "346k-100": (1, 100),
         "1.4m-100": (2, 100), "5.5m-1000": (3, 1000)}
DEFAULT_CASES = ("86k-5", "86k-100", "346k-5", "346k-100", "1.4m-100")   # (5.5m-1000: --cases)
FRACTIONS = {5: (0.02, 0.1), 100: (0.01, 0.02), 1000: (0.01, 0.02)}

LIEPA = """
import json, sys, time
from srcurvann.mesh.io import load_mesh
from srcurvann.mesh.normalize import normalize
try:
    from srcurvann.roi.fill import liepa_fill
except ImportError:                      # a tree from before srcurvann.roi
    from srcurvann.repair.fill import liepa_fill
V, F = load_mesh(sys.argv[1])
Vn = normalize(V)[0]
t0 = time.perf_counter()
fill = liepa_fill(Vn, F)
print(json.dumps({"seconds": time.perf_counter() - t0, "new_vertices": int(len(fill.V) - len(V)),
                  "holes": len(fill.holes)}))
"""


def make_inputs(mesh: Path, out: Path, cases, seed: int = 0) -> dict:
    """``{case: path}`` of the perforated inputs, written once (atomically) into ``out``; beside
    them, ``out/ratio/{selected,perforated}`` holds each case's ground truth and hole record in
    the layout of :mod:`srcurvann.repair.ratios`, so that ``benchmarks/repair_oracle.py
    --data out/ratio`` measures the repair's quality against Liepa on these holes too."""
    from srcurvann.core.atomic import write_json
    import trimesh

    from srcurvann.core.seeding import rng_for
    from srcurvann.dataset.perforate import perforate
    from srcurvann.mesh.io import load_mesh, save_ply

    out.mkdir(parents=True, exist_ok=True)
    paths, base = {}, {}
    for case in cases:
        level, holes = CASES[case]
        path = out / f"{mesh.stem}-{case}.ply"
        paths[case] = path
        if path.is_file():
            continue
        if level not in base:
            V, F = load_mesh(mesh)
            if level:
                V, F = trimesh.remesh.subdivide_loop(V, F, iterations=level)
            base[level] = (np.asarray(V, np.float64), np.asarray(F, np.int64))
        V, F = base[level]
        lo, hi = FRACTIONS[holes]
        p = perforate(V, F, rng=rng_for(seed, "scale", case), n_holes=holes, min_fraction=lo,
                      max_fraction=hi, max_retries=20)
        name = f"{mesh.stem}-{case}"
        save_ply(out / "ratio" / "selected" / "meshes" / f"{name}.ply", V, F)
        save_ply(out / "ratio" / "perforated" / "meshes" / f"{name}.ply", p.V, p.F)
        write_json(out / "ratio" / "perforated" / "holes" / f"{name}.json",
                   {"removed_vertices": p.removed_vertices.tolist(),
                    "removed_faces": p.removed_faces.tolist()})
        save_ply(path, p.V, p.F)
    return paths


def box_uv(V, F):
    """Box-projected corner UVs: each face in the tile of its normal's main axis and sign
    (a 3 x 2 grid), its corners projected on the other two axes. ``(uv (3m,2), fuv (m,3))``."""
    T = V[F]
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    axis = np.abs(n).argmax(1)
    tile = axis * 2 + (n[np.arange(len(F)), axis] > 0)
    lo, hi = V.min(0), V.max(0)
    span = (hi - lo).max()
    other = np.array([[1, 2], [0, 2], [0, 1]])[axis]                     # (m,2)
    P = (T - lo) / span                                                  # (m,3,3) in [0,1]
    uvl = np.take_along_axis(P, other[:, None, :].repeat(3, 1), 2)       # (m,3,2)
    origin = np.stack([tile % 3, tile // 3], 1)[:, None, :]
    uv = ((origin + 0.02 + 0.96 * uvl) / np.array([3.0, 2.0])).reshape(-1, 2)
    return uv, np.arange(3 * len(F)).reshape(-1, 3)


def make_uv_inputs(paths: dict, out: Path) -> dict:
    """``{case: (untextured OBJ, textured OBJ)}`` of each case's input (written once)."""
    import io

    from PIL import Image

    from srcurvann.core.atomic import write_bytes
    from srcurvann.mesh.io import load_mesh, text_bytes
    from srcurvann.mesh.texture import Material, Texture, obj_text

    res = {}
    y, x = np.mgrid[0:2048, 0:2048]
    atlas = np.stack([(x // 64 * 37) % 256, (y // 64 * 53) % 256,
                      np.where((x // 64 + y // 64) % 2, 200, 40)], -1).astype(np.uint8)
    for case, path in paths.items():
        plain, textured = out / f"{path.stem}.obj", out / f"{path.stem}-uv.obj"
        res[case] = (plain, textured)
        if plain.is_file() and textured.is_file():
            continue
        V, F = load_mesh(path)
        write_bytes(plain, text_bytes(V, F, "obj"))
        uv, fuv = box_uv(V, F)
        buf = io.BytesIO()
        Image.fromarray(atlas).save(buf, format="PNG")
        write_bytes(out / "atlas.png", buf.getvalue())
        write_bytes(out / f"{path.stem}-uv.mtl", b"newmtl scan\nKd 1 1 1\nmap_Kd atlas.png\n")
        tex = Texture(uv, fuv, np.zeros(len(F), np.int64), [Material("scan")])
        write_bytes(textured, obj_text(V, F, tex, mtllib=f"{path.stem}-uv.mtl").encode())
    return res


def uv_table(paths: dict, out: Path) -> None:
    """This tree's repair of each case as untextured and as textured OBJ, side by side."""
    pairs = make_uv_inputs(paths, out / "inputs")
    env = dict(os.environ, PYTHONPATH=str(HERE / "src"))
    print(f"\n{'case':>9} {'OBJ s':>8} {'MB':>7} {'OBJ+uv s':>9} {'MB':>7} {'s ratio':>8} {'MB ratio':>9}")
    with tempfile.TemporaryDirectory() as tmp:
        for case, (plain, textured) in pairs.items():
            row = []
            for src in (plain, textured):
                cmd = [sys.executable, "-m", "srcurvann.cli", "repair", str(src), "-o",
                       str(Path(tmp) / src.name)]
                wall, peak, _, err, rc = _run(cmd, env, HERE)
                if rc:
                    raise SystemExit(f"{src}: rc {rc}: {err[-1500:]}")
                row.append((wall, peak))
            (a, pa), (b, pb) = row
            print(f"{case:>9} {a:>8.1f} {pa:>7.0f} {b:>9.1f} {pb:>7.0f} {b / a:>8.2f} "
                  f"{pb / pa:>9.2f}", flush=True)


def _run(cmd, env, cwd):
    """``(wall seconds, peak MB of the process tree, stdout, stderr, returncode)``."""
    import psutil

    t0 = time.perf_counter()
    with tempfile.TemporaryFile() as so, tempfile.TemporaryFile() as se:
        p = subprocess.Popen(cmd, env=env, stdout=so, stderr=se, cwd=cwd)
        proc, peak = psutil.Process(p.pid), 0
        while p.poll() is None:
            try:
                tree = [proc] + proc.children(recursive=True)
                peak = max(peak, sum(c.memory_info().rss for c in tree if c.is_running()))
            except psutil.Error:
                pass
            time.sleep(0.05)
        wall = time.perf_counter() - t0
        so.seek(0)
        se.seek(0)
        return wall, peak / 2**20, so.read().decode(), se.read().decode(), p.returncode


def measure(tree: Path, path: Path, workdir: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree / "src"))
    _, _, out, err, rc = _run([sys.executable, "-c", LIEPA, str(path)], env, tree)
    if rc:
        raise SystemExit(f"liepa_fill failed on {path} with {tree}: {err[-2000:]}")
    fill = json.loads(out.strip().splitlines()[-1])
    dst = workdir / f"{path.stem}-repaired.ply"
    cmd = [sys.executable, "-m", "srcurvann.cli", "repair", str(path), "-o", str(dst)]
    wall, peak, _, err, rc = _run(cmd, env, tree)       # the tree's own params.yaml
    last = [ln for ln in err.splitlines() if " -> " in ln]
    return {"liepa_s": fill["seconds"], "repair_s": wall, "peak_mb": peak, "rc": rc,
            "summary": last[-1] if last else err.strip().splitlines()[-1:]}


def giant_hole(out: Path, n: int = 3000) -> Path:
    """A tube of ``n`` segments closed at one end by a fan: one ``n``-edge hole."""
    from srcurvann.mesh.io import save_ply

    path = out / f"tube-{n}.ply"
    if path.is_file():
        return path
    rows = 8
    th = 2 * np.pi * np.arange(n) / n
    z = np.linspace(0.0, 1.0, rows)
    V = np.c_[np.tile(np.cos(th), rows), np.tile(np.sin(th), rows), np.repeat(z, n)]
    V[:, 2] += 0.05 * np.sin(7 * np.tile(th, rows))              # not planar
    a = np.arange(rows - 1)[:, None] * n + np.arange(n)[None]
    b = np.arange(rows - 1)[:, None] * n + (np.arange(n)[None] + 1) % n
    F = np.concatenate([np.stack([a, b, b + n], -1).reshape(-1, 3),
                        np.stack([a, b + n, a + n], -1).reshape(-1, 3)])
    fan = np.stack([(np.arange(n) + 1) % n, np.arange(n), np.full(n, len(V))], 1)
    save_ply(path, np.vstack([V, [[0.0, 0.0, 0.0]]]), np.concatenate([F, fan]))
    return path


def commit_of(tree: Path) -> str:
    r = subprocess.run(["git", "-C", str(tree), "rev-parse", "--short", "HEAD"],
                       capture_output=True, text=True)
    dirty = subprocess.run(["git", "-C", str(tree), "status", "--porcelain", "src"],
                           capture_output=True, text=True).stdout.strip()
    return (r.stdout.strip() or "unknown") + ("-dirty" if dirty else "")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--mesh", type=Path, default=HERE.parent / "shared/meshes/dev/armadillo.obj")
    ap.add_argument("--tree", action="append", default=[], metavar="NAME=PATH",
                    help="another checkout to measure beside this one (cached by commit)")
    ap.add_argument("--cases", nargs="+", default=list(DEFAULT_CASES), choices=list(CASES))
    ap.add_argument("--fresh", action="store_true", help="ignore cached baseline results")
    ap.add_argument("--skip-after", action="store_true", help="measure only the --tree checkouts")
    ap.add_argument("--giant", action="store_true", help="also time a 3,000-edge hole")
    ap.add_argument("--uv", action="store_true",
                    help="only the textured-against-untextured OBJ table of the cases")
    args = ap.parse_args()
    if args.uv:
        uv_table(make_inputs(args.mesh, args.out / "inputs", args.cases), args.out)
        return
    if args.giant:
        path = giant_hole(args.out)
        with tempfile.TemporaryDirectory() as tmp:
            wall, peak, _, err, rc = _run([sys.executable, "-m", "srcurvann.cli", "repair",
                                           str(path), "-o", str(Path(tmp) / "out.ply")],
                                          dict(os.environ, PYTHONPATH=str(HERE / "src")), HERE)
        said = [ln for ln in err.splitlines() if " -> " in ln or "hole 0" in ln]
        print(f"3,000-edge hole: {wall:.1f} s, rc {rc}, peak {peak:.0f} MB: {' | '.join(said)}")
    paths = make_inputs(args.mesh, args.out / "inputs", args.cases)
    trees = [tuple(t.split("=", 1)) for t in args.tree]
    trees = [(n, Path(p).resolve()) for n, p in trees]
    if not args.skip_after:
        trees.append(("after", HERE))
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, tree in trees:
            cache = args.out / f"results-{name}-{commit_of(tree)}.json"
            res = json.loads(cache.read_text()) if cache.is_file() and name != "after" \
                and not args.fresh else {}
            for case in args.cases:
                if case not in res or res[case]["rc"]:
                    res[case] = measure(tree, paths[case], Path(tmp))
                    print(f"{name:>8} {case:>9}: liepa {res[case]['liepa_s']:7.1f} s, repair "
                          f"{res[case]['repair_s']:7.1f} s, peak {res[case]['peak_mb']:6.0f} MB, "
                          f"rc {res[case]['rc']}", flush=True)
                    if name != "after":
                        cache.write_text(json.dumps(res, indent=1))
            results[name] = (commit_of(tree), res)
    from srcurvann.mesh.io import load_mesh

    print(f"\n{'case':>9} {'faces':>9} " + " ".join(
        f"{n + ' (' + c + ')':>40}" for n, (c, _) in results.items()))
    print(f"{'':>9} {'':>9} " + " ".join(f"{'liepa s':>12} {'repair s':>12} {'peak MB':>13}"
                                         for _ in results))
    for case in args.cases:
        faces = len(load_mesh(paths[case])[1])
        cells = " ".join(f"{r[case]['liepa_s']:>12.1f} {r[case]['repair_s']:>12.1f} "
                         f"{r[case]['peak_mb']:>13.0f}" for _, r in results.values())
        print(f"{case:>9} {faces:>9} {cells}")
    if len(results) > 1 and "after" in results:
        before = [n for n in results if n != "after"][0]
        print(f"\nafter / {before}:")
        for case in args.cases:
            a, b = results["after"][1][case], results[before][1][case]
            print(f"{case:>9}: liepa {a['liepa_s'] / b['liepa_s']:.3f}x, repair "
                  f"{a['repair_s'] / b['repair_s']:.3f}x, peak {a['peak_mb'] / b['peak_mb']:.2f}x")
    a = results.get("after")
    if a and {"346k-100", "1.4m-100"} <= set(args.cases):
        r = a[1]["1.4m-100"]["repair_s"] / a[1]["346k-100"]["repair_s"]
        print(f"\nafter: 346k -> 1.4m faces (100 holes): {r:.2f}x the repair time")


if __name__ == "__main__":
    main()

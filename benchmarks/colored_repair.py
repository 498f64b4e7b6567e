"""A colored scan through ``srcurvann repair``: a mesh with vertex colors, perforated, repaired,
and rendered to PNG.

    python benchmarks/colored_repair.py --out /tmp/colored [--model ../shared/meshes/dev/bunny.off]

The colors: a textured OBJ's texture sampled at the vertices' UV coordinates when it varies,
else a smooth painted field ``c(p) = 127.5 (1 + sin(k . p + phase))`` per channel over the
normalized positions (three frequencies, bands a few holes wide), so the truth is known at any
point. The mesh is cleaned by the repair's own cleaning (the colors follow it), perforated with
the benchmark rule (5 holes, 2-10 % of the vertices; seed 0), written as a colored PLY and
repaired by the CLI with the default image source. Printed: whether the original vertices keep
their colors bit for bit (they must), and the mean color error (0-255) of the new vertices
against the truth (the painted field at the vertex; for a texture, the ground truth's color at
the nearest removed vertex), beside the error of a fill colored by its hole's boundary mean.
``OUT/colored.png`` shows the ground truth, the perforated input and the repair, and close-ups
of the largest hole.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]


def paint(P, lo, hi):
    """A smooth RGB field over points ``P`` in the frame of the box ``lo, hi`` (normalized):
    bands a few holes wide."""
    X = (P - (lo + hi) / 2) / np.linalg.norm(hi - lo)
    k = np.array([[9.0, 4.0, 2.0], [-3.0, 10.0, 5.0], [4.0, -2.0, 11.0]])
    c = 127.5 * (1.0 + np.sin(X @ k.T + np.array([0.3, 1.7, 4.1])))
    return np.c_[np.clip(np.rint(c), 0, 255), np.full(len(P), 255)].astype(np.uint8)


def _texture_colors(m, path):
    """The texture at each vertex's UV, or None when the mesh has none (or a uniform one)."""
    from PIL import Image

    uv = getattr(m.visual, "uv", None)
    mtl = next(path.parent.glob("*.mtl"), None)
    if uv is None or mtl is None:
        return None
    tex = next((ln.split(None, 1)[1].strip() for ln in mtl.read_text().splitlines()
                if ln.startswith("map_Kd")), None)
    if tex is None:
        return None
    img = np.asarray(Image.open(path.parent / tex).convert("RGBA"))
    if len(np.unique(img.reshape(-1, 4), axis=0)) < 2:
        return None
    h, w = img.shape[:2]
    uv = np.asarray(uv, np.float64)
    col = np.clip(np.rint(uv[:, 0] % 1.0 * (w - 1)), 0, w - 1).astype(int)
    row = np.clip(np.rint((1.0 - uv[:, 1] % 1.0) * (h - 1)), 0, h - 1).astype(int)
    return img[row, col]


def main():
    import trimesh

    from srcurvann.api import load_config, settings_for
    from srcurvann.repair.run import clean_input
    from srcurvann.core.seeding import rng_for
    from srcurvann.dataset.perforate import perforate
    from srcurvann.mesh import topology as topo
    from srcurvann.mesh.io import load_mesh_data, save_mesh
    from srcurvann.viz import mesh_sheet

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--model", type=Path, default=HERE.parent / "shared/meshes/dev/bunny.off")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    m = trimesh.load(args.model, force="mesh", process=False)
    color = _texture_colors(m, args.model)
    painted = color is None
    if painted:
        P0 = np.asarray(m.vertices, np.float64)
        color = paint(P0, P0.min(0), P0.max(0))
    c = clean_input(np.asarray(m.vertices), np.asarray(m.faces), settings_for(load_config()),
                    name=str(args.model))
    V, F, notes, color = c.V, c.F, c.notes, np.asarray(color)[c.source]
    lo, hi = np.asarray(m.vertices).min(0), np.asarray(m.vertices).max(0)
    print(f"{args.model.name}: {len(V)} vertices, {len(F)} faces after cleaning ({'; '.join(notes)})")
    p = perforate(V, F, rng=rng_for(0, "colored"), n_holes=5, min_fraction=0.02,
                  max_fraction=0.1, max_retries=20)
    src, dst = args.out / "perforated.ply", args.out / "repaired.ply"
    save_mesh(src, p.V, p.F, {"color": color[p.kept]})
    r = subprocess.run([sys.executable, "-m", "srcurvann.cli", "repair", str(src), "-o", str(dst)],
                       capture_output=True, text=True, cwd=HERE)
    print(r.stderr.strip())
    if r.returncode:
        raise SystemExit(f"repair failed: {r.returncode}")
    rep = load_mesh_data(dst)
    n = len(p.V)
    out_c = rep.attributes["color"]
    print(f"original vertices keep their colors bit for bit: "
          f"{np.array_equal(out_c[:n], color[p.kept])}")
    from scipy.spatial import cKDTree

    if painted:
        truth = paint(rep.V[n:], lo, hi).astype(float)
    else:
        _, j = cKDTree(V[p.removed_vertices]).query(rep.V[n:])
        truth = color[p.removed_vertices][j].astype(float)
    err = np.abs(out_c[n:, :3].astype(float) - truth[:, :3]).mean()
    # the constant baseline: each new vertex gets its hole's boundary mean color
    loops = topo.boundary_loops(p.F)
    new_faces = np.flatnonzero((rep.F >= n).any(1))
    _, comp = topo.face_components(rep.F[new_faces])
    const = np.zeros((len(rep.V) - n, 3))
    for c in np.unique(comp):
        vs = np.unique(rep.F[new_faces[comp == c]])
        new, old = vs[vs >= n], vs[vs < n]
        const[new - n] = color[p.kept][old, :3].mean(0)
    err_c = np.abs(const - truth[:, :3]).mean()
    what = "the painted field" if painted else "the truth's nearest removed vertex"
    print(f"new vertices: {len(rep.V) - n}; mean color error (0-255) against {what}: harmonic "
          f"{err:.2f}, boundary-mean constant {err_c:.2f}; {len(loops)} holes")
    # pictures: whole, and a close-up around the largest hole
    big = loops[0]
    c0 = p.V[big].mean(0)
    rad = 2.5 * np.linalg.norm(p.V[big] - c0, axis=1).max()
    def near(Vx, Fx, cx):
        keep = np.linalg.norm(Vx[Fx].mean(1) - c0, axis=1) < rad
        return Vx, Fx[keep], cx
    from srcurvann.viz import _view

    d = c0 - V.mean(0)
    d /= np.linalg.norm(d)                         # look at the largest hole from outside
    azim, elev = min(((a, e) for a in range(0, 360, 5) for e in range(-80, 85, 5)),
                     key=lambda ae: np.linalg.norm(_view(*ae) @ d - [0.0, -1.0, 0.0]))
    meshes = [(V, F, color[:, :3]), (p.V, p.F, color[p.kept][:, :3]), (rep.V, rep.F, out_c[:, :3])]
    zoom = [near(*x) for x in meshes]
    mesh_sheet([(x[0], x[1]) for x in meshes + zoom], args.out / "colored.png",
               values=[x[2] for x in meshes + zoom], cols=3, size=4.0, azim=azim, elev=15.0,
               titles=["ground truth", "perforated input", "srcurvann repair",
                       "truth, close-up", "input, close-up", "repair, close-up"])
    print(f"wrote {args.out / 'colored.png'}")


if __name__ == "__main__":
    main()

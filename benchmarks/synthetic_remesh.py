"""The procedural shapes' remeshing against pymeshlab's isotropic remeshing, side by side.

    python benchmarks/synthetic_remesh.py [--shapes 8] [--faces 8000] [--grid 96]

For each shape of the default data set (seed 0), the same marching-cubes surface is brought to
``--faces`` triangles by :func:`srcurvann.dataset.synthetic.remesh_on_field` (what ``generate``
uses) and by pymeshlab's isotropic remeshing plus quadric decimation (what it used before).
Per method it prints the seconds, whether the result is a closed manifold, the 1st percentile
and the median of each triangle's smallest angle (degrees), the largest distance from a vertex
to the marching-cubes surface (the shapes span about 2.8), and the md5 of the vertex bytes:
run it from two Python environments to see which method depends on the environment.
"""
from __future__ import annotations

import argparse
import hashlib
import math
import time

import numpy as np


def pymeshlab_remesh(V, F, faces: int):
    """The remeshing ``generate`` used before (isotropic remeshing, then quadric decimation)."""
    import pymeshlab

    from srcurvann.mesh import topology as topo

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=V, face_matrix=F.astype(np.int32)))
    area = math.fsum(topo.face_areas(V, F))
    edge = float(f"{np.sqrt(4.0 * area / (np.sqrt(3.0) * faces)) * 0.9:.9g}")
    ms.meshing_isotropic_explicit_remeshing(iterations=6, targetlen=pymeshlab.PureValue(edge))
    if ms.current_mesh().face_number() > faces:
        ms.meshing_decimation_quadric_edge_collapse(targetfacenum=faces, preservetopology=True,
                                                   preservenormal=True, qualitythr=0.5)
    m = ms.current_mesh()
    return np.asarray(m.vertex_matrix(), np.float64), np.asarray(m.face_matrix(), np.int64)


def smallest_angles(V, F):
    """(m,) the smallest interior angle of each triangle, degrees."""
    P = V[F]
    ang = []
    for i in range(3):
        a, b = P[:, (i + 1) % 3] - P[:, i], P[:, (i + 2) % 3] - P[:, i]
        c = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        ang.append(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))
    return np.min(ang, axis=0)


def main():
    import igl
    from skimage.measure import marching_cubes

    from srcurvann.core.seeding import rng_for
    from srcurvann.dataset.synthetic import BOX, implicit_field, remesh_on_field
    from srcurvann.mesh import topology as topo

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shapes", type=int, default=8)
    ap.add_argument("--faces", type=int, default=8000)
    ap.add_argument("--grid", type=int, default=96)
    args = ap.parse_args()
    print(f"{'shape':>5} {'method':>9} {'s':>5} {'closed':>6} {'angle p1':>8} {'median':>6} "
          f"{'max dist':>8}  md5")
    for i in range(args.shapes):
        f, h, _ = implicit_field(rng_for(0, "synthetic", i), args.grid)
        V, F, _, _ = marching_cubes(f, level=0.0, spacing=(h, h, h), allow_degenerate=False)
        V, F = np.asarray(V, np.float64) - BOX, F.astype(np.int64)
        n_c, label = topo.face_components(F, len(V))
        if n_c > 1:
            V, F, _ = topo.remove_unreferenced(V, F[label == np.argmax(np.bincount(label))])
        for name, fn in (("libigl", lambda: remesh_on_field(V, F, args.faces, f, h)),
                         ("pymeshlab", lambda: pymeshlab_remesh(V, F, args.faces))):
            t0 = time.perf_counter()
            U, G = fn()
            secs = time.perf_counter() - t0
            closed = topo.topology_report(G, len(U)).closed_manifold
            a = smallest_angles(U, G)
            d = np.sqrt(igl.point_mesh_squared_distance(U, V, F.astype(np.int32))[0]).max()
            md5 = hashlib.md5(np.ascontiguousarray(U).tobytes()).hexdigest()[:10]
            print(f"{i:>5} {name:>9} {secs:5.2f} {str(closed):>6} {np.percentile(a, 1):8.1f} "
                  f"{np.median(a):6.1f} {d:8.4f}  {md5}")


if __name__ == "__main__":
    main()

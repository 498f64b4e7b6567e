"""The embedded default data set: procedural organic shapes with multi-scale curvature.

No data set can be downloaded where the default pipeline runs, so ``data.source: data/synthetic``
is made here, deterministically from ``data.synthetic.seed``. Each shape is the zero level set of
an implicit field on a ``grid``^3 lattice over ``[-1.4, 1.4]^3``:

- a body: the smooth union (polynomial smooth-min) of 2 to 5 randomly rotated ellipsoids;
- with probability 0.4 a handle: a torus smoothly joined to the body, so the genus is usually > 0;
- with probability 0.4 a crease: a plane cut joined with a sharp smooth-max, giving a flat facet
  bounded by a crease line, like a CAD part or a broken surface;
- band-limited detail at three scales (Gaussian-filtered white noise, unit variance per octave),
  with a ridged octave (``|noise|``) on some shapes that adds sharp valleys and ridges.

The lattice border is forced outside, so marching cubes (scikit-image, Lewiner) returns closed
surfaces; the largest component is kept and brought to ``faces`` triangles of even size by
:func:`remesh_on_field`: shortest-edge collapse (libigl), then tangential smoothing with each
vertex pulled back onto the field's zero level. A draw that is not closed, manifold and one
component is drawn again.

**Why not pymeshlab's isotropic remeshing.** It returned other meshes from the same input in
another Python environment on the same machine (same versions, same shared libraries): its
choices follow something of the process, not the input. libigl's collapse order is a heap keyed
by (edge length, edge index), and the smoothing is sparse products, so the bytes follow the input.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from scipy import ndimage

from srcurvann.core.atomic import staged_dir, write_json
from srcurvann.core.executor import map_items, report_failures
from srcurvann.core.seeding import rng_for
from srcurvann.mesh import topology as topo
from srcurvann.mesh.io import save_ply


BOX = 1.4  # the lattice spans [-BOX, BOX]^3; every ingredient stays well inside it


def _rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _smin(a, b, k):
    h = np.clip(0.5 + 0.5 * (b - a) / k, 0.0, 1.0)
    return b * (1 - h) + a * h - k * h * (1 - h)


def _noise(rng, shape, sigma):
    n = ndimage.gaussian_filter(rng.normal(size=shape), sigma, mode="wrap")
    return n / (n.std() + 1e-12)


def implicit_field(rng, grid: int):
    """A random shape's implicit field (negative inside) on ``[-1,1]^3`` and what it contains.

    Returns
    -------
    f : (grid, grid, grid) float64 array
    spacing : float
        Lattice step.
    features : dict
        Which ingredients were drawn.
    """
    t = np.linspace(-BOX, BOX, grid)
    P = np.stack(np.meshgrid(t, t, t, indexing="ij"), axis=-1)   # (g, g, g, 3)
    k_blend = rng.uniform(0.08, 0.2)
    n_blobs = int(rng.integers(2, 6))
    f = None
    for _ in range(n_blobs):
        c = rng.normal(scale=0.22, size=3)
        r = rng.uniform(0.22, 0.5, size=3)
        q = (P - c) @ _rotation(rng)
        d = (np.linalg.norm(q / r, axis=-1) - 1.0) * r.min()
        f = d if f is None else _smin(f, d, k_blend)
    features = {"blobs": n_blobs, "handle": False, "crease": False, "ridged": False}
    if rng.random() < 0.4:
        R = rng.uniform(0.32, 0.45)
        rr = rng.uniform(0.11, 0.15)    # thick enough that the detail noise never pinches it
        q = (P - rng.normal(scale=0.1, size=3)) @ _rotation(rng)
        q[..., 0] -= rng.uniform(0.45, 0.6)      # half the ring outside the body: its hole stays open
        ring = np.sqrt(np.sum(q[..., :2] ** 2, axis=-1))
        d = np.sqrt((ring - R) ** 2 + q[..., 2] ** 2) - rr
        f = _smin(f, d, 0.05)
        features["handle"] = True
    if rng.random() < 0.4:
        nrm = rng.normal(size=3)
        nrm /= np.linalg.norm(nrm)
        off = rng.uniform(0.15, 0.3)
        plane = P @ nrm - off
        f = -_smin(-f, -plane, 0.02)               # sharp smooth-max: keep the side below
        features["crease"] = True
    amp = rng.uniform(0.6, 1.4)
    disp = amp * (0.035 * _noise(rng, f.shape, grid / 12)
                  + 0.012 * _noise(rng, f.shape, grid / 26)
                  + 0.004 * _noise(rng, f.shape, grid / 52))
    if rng.random() < 0.5:
        ridge = np.abs(_noise(rng, f.shape, grid / 16))
        disp += 0.02 * amp * (ridge - ridge.mean())
        features["ridged"] = True
    f = quantize(f - disp, FIELD_QUANTUM)
    f[[0, -1], :, :] = f[:, [0, -1], :] = f[:, :, [0, -1]] = 1.0   # the border is outside
    return f, 2.0 * BOX / (grid - 1), features


def project_to_level(V, f, spacing, iters: int = 2):
    """``V`` moved onto the zero level of the lattice field ``f`` by Newton steps.

    Parameters
    ----------
    V : (n, 3) float64
        Points in lattice coordinates offset by ``-BOX`` (as marching cubes' output here).
    f : (g, g, g) float64
        Field, negative inside; trilinear interpolation of it and of its gradient.
    spacing : float
        Lattice step.

    Returns
    -------
    (n, 3) float64
    """
    grads = np.gradient(f, spacing)
    for _ in range(iters):
        c = ((V + BOX) / spacing).T
        val = ndimage.map_coordinates(f, c, order=1, mode="nearest")
        g = np.stack([ndimage.map_coordinates(gi, c, order=1, mode="nearest") for gi in grads], 1)
        V = V - (val / np.maximum(np.einsum("ij,ij->i", g, g), 1e-12))[:, None] * g
    return V


def smooth_tangentially(V, F, project, iters: int = 5, step: float = 0.5):
    """Uniform-Laplacian smoothing with the normal component removed, ``project`` after each step.

    Evens out triangle sizes and angles without shrinking the shape (the move is in the tangent
    plane and ``project`` returns the vertices to the surface). Topology is unchanged.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    project : callable, (n, 3) -> (n, 3)

    Returns
    -------
    (n, 3) float64
    """
    import igl

    A = topo.vertex_adjacency(F, len(V))
    deg = np.asarray(A.sum(1)).ravel()
    for _ in range(iters):
        N = igl.per_vertex_normals(V, F)
        d = A @ V / deg[:, None] - V
        d -= np.einsum("ij,ij->i", d, N)[:, None] * N
        V = project(V + step * d)
    return V


def remesh_on_field(V, F, faces: int, f, spacing):
    """A marching-cubes surface brought to ``faces`` triangles of even size on the field's level.

    Upsampled (1-to-4 midpoint subdivision, then projected) while it has fewer than ``faces``
    triangles, decimated by shortest-edge collapse with midpoint placement (libigl; the link
    condition keeps it manifold) to ``faces``, then smoothed tangentially on the level set.

    Parameters
    ----------
    V : (n, 3) float64, F : (m, 3) int64
        Closed manifold surface.
    faces : int
        Target face count (met within the collapse's granularity of 2).
    f : (g, g, g) float64, spacing : float
        The field and its lattice step (see :func:`implicit_field`).

    Returns
    -------
    V : (n', 3) float64, F : (m', 3) int64
    """
    import igl

    def project(X):
        return project_to_level(X, f, spacing)

    while len(F) < faces:
        V, F = igl.upsample(np.asfortranarray(V), np.asfortranarray(F))
        V, F = project(np.asarray(V, np.float64)), np.asarray(F, np.int64)
    U, G, _, _ = igl.decimate(np.asfortranarray(V, np.float64), np.asfortranarray(F, np.int32), faces)
    U, G, _ = topo.remove_unreferenced(np.asarray(U, np.float64), np.asarray(G, np.int64))
    return smooth_tangentially(U, G, project), G


def synthetic_shape(rng, *, faces: int, grid: int, max_tries: int = 8):
    """One closed, manifold, one-component procedural shape.

    Parameters
    ----------
    rng : numpy.random.Generator
    faces : int
        Target face count (met within the decimation's granularity of 2).
    grid : int
        Marching-cubes lattice size per axis.

    Returns
    -------
    V : (n,3) float64, F : (m,3) int64, info : dict (genus, features, tries)
    """
    from skimage.measure import marching_cubes

    why = ""
    for attempt in range(1, max_tries + 1):
        f, h, features = implicit_field(rng, grid)
        V, F, _, _ = marching_cubes(f, level=0.0, spacing=(h, h, h), allow_degenerate=False)
        V = V - BOX
        F = F.astype(np.int64)
        n_c, label = topo.face_components(F, len(V))
        if n_c > 1:
            V, F, _ = topo.remove_unreferenced(V, F[label == np.argmax(np.bincount(label))])
        V, F = remesh_on_field(V, F, faces, f, h)
        rep = topo.topology_report(F, len(V))
        if not (rep.closed_manifold and rep.components == 1 and rep.unreferenced_vertices == 0):
            why = f"draw {attempt}: not a closed single manifold ({rep})"
            continue
        if topo.signed_volume(V, F) < 0:
            F = F[:, ::-1].copy()
        return V, np.ascontiguousarray(F), {"genus": int(rep.genus), "features": features,
                                            "tries": attempt, "faces": len(F)}
    raise RuntimeError(f"no valid shape in {max_tries} draws; last {why}")


QUANTUM = 2.0 ** -24      # stored coordinates are multiples of this (shapes span about +-1.4)
# The implicit field is rounded to multiples of this before marching cubes. Its matrix products
# (BLAS) and means and deviations (numpy's SIMD sums) may differ by an ULP from run to run, with
# the memory alignment of their arrays or the BLAS kernel, and the remeshing's discrete choices
# (edge flips, collapses) then turn an ULP into another mesh. Rounded, the field is the same
# bytes unless a value lies within an ULP of a rounding boundary (about once in 1e10 values).
FIELD_QUANTUM = 2.0 ** -20


def quantize(V, quantum: float = QUANTUM):
    """``V`` rounded to multiples of ``quantum`` (exact in float64 below 2**53 quanta).

    Noise of a few ULPs from a machine's math libraries (a different SIMD path, FMA, a BLAS
    kernel) then changes a stored coordinate only when it straddles a rounding boundary, about
    once in 1e8 coordinates at 2**-24, instead of in every file."""
    return np.round(np.asarray(V, np.float64) / quantum) * quantum


def generate_one(i, *, out_dir, faces, seed, grid) -> dict:
    """Make shape ``i`` and write ``synth-XXXX.ply``; returns its info."""
    name = f"synth-{i:04d}"
    V, F, info = synthetic_shape(rng_for(seed, "synthetic", i), faces=faces, grid=grid)
    save_ply(Path(out_dir) / f"{name}.ply", quantize(V), F)
    return {"name": name, **info}


def generate_dataset(out, *, n: int, faces: int, seed: int, grid: int, workers: int = 1,
                     scheduler=None) -> list:
    """Write ``n`` shapes and ``shapes.json`` into ``out`` (replaced as a whole).

    Shape ``i`` depends only on ``(seed, i, faces, grid)``, not on ``n`` or the executor.
    """
    with staged_dir(out) as stage:
        res = map_items(generate_one, range(n), names=[f"synth-{i:04d}" for i in range(n)],
                        workers=workers, scheduler=scheduler, desc="generate", out_dir=stage,
                        faces=faces, seed=seed, grid=grid)
        report_failures(res, "generate")
        infos = [r.value for r in res if r.ok]
        write_json(stage / "shapes.json", {"params": {"n": n, "faces": faces, "seed": seed,
                                                      "grid": grid}, "shapes": infos})
    genus = np.bincount([s["genus"] for s in infos], minlength=1)
    print(f"generate: {len(infos)} of {n} shapes; shapes per genus: "
          + ", ".join(f"g{g}: {c}" for g, c in enumerate(genus) if c), file=sys.stderr)
    return infos

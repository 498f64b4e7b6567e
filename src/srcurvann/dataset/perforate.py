"""Perforating test meshes with realistic holes (paper, "Creating holes in 3D models for testing").

Five seeds are chosen by farthest-point sampling (squared Euclidean, max-min, the first seed drawn
at random). All seeds then grow together ring by ring over vertex adjacency until a random number
of vertices, drawn uniformly in ``[min_fraction, max_fraction)`` of all vertices, is selected; the
last ring is cut to the exact count, keeping the vertices nearest their hole's seed so holes stay
round. Every face touching a selected vertex is removed, then vertices no face uses. The result
must be one component whose holes are simple boundary loops with no non-manifold vertex; a draw
that fails this is retried with a new first seed and count, up to ``max_retries`` times.

**Planar holes** (``planar_angle`` set): the holes the prior finds hardest, a flat face taken
away where it meets the rest at sharp edges (a statue's pedestal, a cut plane, a CAD face). The
seeds are drawn by farthest-point sampling among the *flat* vertices (:func:`flat_vertices`:
every face of the vertex and of its neighbours within ``planar_angle`` degrees of the vertex's
normal), at most one per flat face, and a seed is kept only where its face is a plane, not a
gently curved cap (:func:`is_plane`). Each hole grows only over its face's vertices (normal
within the angle, offset from the plane within 0.2 % of the mesh's diagonal), so it stops at
the face's sharp edges: a hole is a flat face or part of one, its truth is flat, and a mesh
may get fewer holes than ``n_holes``. A mesh without a flat face has no such perforation (a
``PerforationError``), so the slice holds the meshes that have planar faces.

Indexing: the perforated mesh keeps the ground truth's surviving vertices in their original order,
so perforated vertex ``i`` is ground-truth vertex ``kept[i]``, where ``kept`` is the sorted
complement of ``removed_vertices``.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from srcurvann.core.atomic import staged_dir, write_csv, write_json
from srcurvann.core.executor import map_items
from srcurvann.core.seeding import rng_for
from srcurvann.dataset.select import read_manifest
from srcurvann.mesh import topology as topo
from srcurvann.mesh.grow import grow_holes
from srcurvann.mesh.io import load_mesh, save_ply


class PerforationError(ValueError):
    """No valid perforation within the retry budget; the message says why the last draw failed."""


def farthest_point_sampling(V, k: int, first: int):
    """``k`` vertex ids, each maximizing the minimum squared distance to those already chosen.

    Parameters
    ----------
    V : (n,3) float array
    k : int
    first : int
        The first sample.

    Returns
    -------
    idx : (k,) int64 array
    """
    idx = np.empty(k, dtype=np.int64)
    idx[0] = first
    d = np.sum((V - V[first]) ** 2, axis=1)
    for i in range(1, k):
        idx[i] = int(np.argmax(d))
        d = np.minimum(d, np.sum((V - V[idx[i]]) ** 2, axis=1))
    return idx


@dataclass
class Perforation:
    """A perforated mesh and the record of what was removed (ground-truth indexing)."""

    V: np.ndarray
    F: np.ndarray
    kept: np.ndarray
    removed_vertices: np.ndarray
    removed_faces: np.ndarray
    seeds: np.ndarray
    holes: list = field(default_factory=list)
    target: int = 0
    attempts: int = 0

    @property
    def fraction(self) -> float:
        return len(self.removed_vertices) / float(len(self.kept) + len(self.removed_vertices))


def _check(F2, n2):
    """Why a perforated mesh is unusable, or ``None``."""
    rep = topo.topology_report(F2, n2)
    if rep.components != 1:
        return f"{rep.components} components after removal"
    if rep.nonmanifold_vertices or rep.nonmanifold_edges:
        return f"{rep.nonmanifold_vertices} non-manifold vertices after removal"
    try:
        loops = topo.boundary_loops(F2)
    except topo.LoopError as exc:
        return str(exc)
    if not loops:
        return "no hole"
    return None


def _holes(F, removed_faces, kept, loops):
    """Group removed faces into holes and attach each boundary loop to its hole."""
    sub = F[removed_faces]
    n_h, hlabel = topo.face_components(sub)
    # the removed face on the other side of each loop's first edge, by sorted edge key
    n = int(F.max()) + 1
    H = np.sort(topo.halfedges(sub), axis=1)
    keys = H[:, 0] * n + H[:, 1]
    order = np.argsort(keys, kind="stable")
    holes = [{"faces": removed_faces[hlabel == h].tolist(), "loops": [], "loops_gt": []}
             for h in range(n_h)]
    for lp in loops:
        a, b = sorted((int(kept[lp[0]]), int(kept[lp[1]])))
        h = hlabel[order[np.searchsorted(keys[order], a * n + b)] // 3]
        holes[h]["loops"].append(lp.tolist())
        holes[h]["loops_gt"].append(kept[lp].tolist())
    return [h for h in holes if h["loops"]]


def flat_vertices(V, F, angle_deg: float) -> tuple:
    """The vertices of ``(V, F)`` that sit inside a flat face, and the unit vertex normals.

    A vertex is flat when every face around it, and around each of its neighbours, has its
    normal within ``angle_deg`` of the vertex's area-weighted normal (two rings: a single
    coplanar fan is not a face).

    Returns
    -------
    flat : (n,) bool array; N : (n,3) float array, area-weighted unit vertex normals.
    """
    V, F = np.asarray(V, np.float64), np.asarray(F, np.int64)
    n = len(V)
    cross = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    N = np.zeros((n, 3))
    for c in range(3):
        np.add.at(N, F[:, c], cross)
    N /= np.maximum(np.linalg.norm(N, axis=1, keepdims=True), 1e-300)
    Nf = cross / np.maximum(np.linalg.norm(cross, axis=1, keepdims=True), 1e-300)
    worst = np.full(n, 1.0)
    for c in range(3):                               # the least-aligned face at each vertex
        np.minimum.at(worst, F[:, c], np.einsum("ij,ij->i", Nf, N[F[:, c]]))
    cos = np.cos(np.radians(angle_deg))
    flat1 = worst >= cos
    A = topo.vertex_adjacency(F, n)
    ok_nbrs = (A @ (~flat1).astype(np.float64)) == 0
    return flat1 & ok_nbrs, N


def plane_region(V, N, flat, A, seed: int, angle_deg: float, tol: float) -> np.ndarray:
    """The vertex ids of the flat face around ``seed``: the connected flat vertices (adjacency
    ``A``) whose normal is within ``angle_deg`` of the seed's and whose distance to the seed's
    tangent plane is below ``tol``."""
    from scipy.sparse.csgraph import connected_components

    cos = np.cos(np.radians(angle_deg))
    ok = flat & (N @ N[seed] >= cos) & (np.abs((V - V[seed]) @ N[seed]) < tol)
    ok[seed] = True
    ids = np.flatnonzero(ok)
    _, comp = connected_components(A[ids][:, ids], directed=False)
    return ids[comp == comp[np.searchsorted(ids, seed)]]


def is_plane(V, N, region, seed: int, flatness: float) -> bool:
    """Whether ``region`` is a plane, not a gently curved cap: its largest distance to the
    seed's tangent plane is at most ``flatness`` times its extent (on a ball of radius R a cap
    of extent L deviates by about L^2 / 2R)."""
    d = V[region] - V[seed]
    extent = float(np.sqrt((d * d).sum(1).max()))
    return len(region) >= 4 and float(np.abs(d @ N[seed]).max()) <= flatness * extent


def planar_seeds(V, N, flat, A, n_holes: int, first: int, angle_deg: float, *, tol: float,
                 flatness: float = 0.01) -> tuple:
    """Up to ``n_holes`` seeds on distinct flat faces (farthest-point samples of the ``flat``
    vertices, :func:`flat_vertices` with its normals ``N``, starting at flat vertex ``first``,
    kept when their face :func:`is_plane`) and the vertices the holes may grow over (the union
    of their faces).

    Returns
    -------
    seeds : (k,) int array (k may be 0); allowed : (n,) bool array."""
    cand = np.flatnonzero(flat)
    allowed = np.zeros(len(V), bool)
    seeds = []
    if len(cand) == 0:
        return np.zeros(0, np.int64), allowed
    tries = cand[farthest_point_sampling(V[cand], min(len(cand), 4 * n_holes),
                                         int(first) % len(cand))]
    for s in tries:
        if allowed[s]:
            continue                                         # on a face already taken
        region = plane_region(V, N, flat, A, int(s), angle_deg, tol)
        if is_plane(V, N, region, int(s), flatness):
            seeds.append(int(s))
            allowed[region] = True
            if len(seeds) == n_holes:
                break
    return np.asarray(seeds, np.int64), allowed


def perforate(V, F, *, rng, n_holes: int, min_fraction: float, max_fraction: float,
              max_retries: int, planar_angle: float | None = None) -> Perforation:
    """Punch ``n_holes`` grown holes into a closed mesh.

    Parameters
    ----------
    V : (n,3) float array
    F : (m,3) int array
        Closed, manifold, one component (a selected mesh).
    rng : numpy.random.Generator
    n_holes : int
        Farthest-point seeds (the paper uses 5).
    min_fraction, max_fraction : float
        The removed-vertex count is drawn in ``[min_fraction, max_fraction)`` of ``n``.
    max_retries : int
        Draws to try before giving up.
    planar_angle : float, optional
        Planar holes (module notes): seeds among the flat vertices at this angle (degrees), each
        hole grown within its seed's plane.

    Returns
    -------
    Perforation

    Raises
    ------
    PerforationError
        When no draw gives one component with simple boundary loops.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    n = len(V)
    if not 0 < min_fraction < max_fraction <= 1:
        raise ValueError("perforate: need 0 < min_fraction < max_fraction <= 1")
    A = topo.vertex_adjacency(F, n)
    lo = max(n_holes, int(np.ceil(min_fraction * n)))
    hi = int(np.ceil(max_fraction * n))  # exclusive, so the count stays below max_fraction * n
    if hi <= lo:
        raise PerforationError(f"mesh too small ({n} vertices) for {n_holes} holes "
                               f"below {max_fraction:.0%} of its vertices")
    tol = 2e-3 * float(np.linalg.norm(V.max(0) - V.min(0)))
    if planar_angle is not None:
        flat, N = flat_vertices(V, F, planar_angle)
    why = "no attempt"
    for attempt in range(1, max_retries + 1):
        first = int(rng.integers(n))
        target = int(rng.integers(lo, hi))
        grow_over = A
        if planar_angle is None:
            seeds = farthest_point_sampling(V, n_holes, first)
        else:                                  # on flat faces, grown within their planes only
            seeds, allowed = planar_seeds(V, N, flat, A, n_holes, first, planar_angle, tol=tol)
            if len(seeds) == 0:
                raise PerforationError(f"no planar face at {planar_angle:g} degrees")
            keep = sp.diags(allowed.astype(np.float64))
            grow_over = keep @ A @ keep
        label = grow_holes(V, grow_over, seeds, target)
        gone = label >= 0
        removed_faces = np.flatnonzero(gone[F].any(axis=1))
        V2, F2, kept = topo.remove_unreferenced(V, F[~gone[F].any(axis=1)])
        if len(kept) <= (1 - max_fraction) * n:
            why = f"removal orphaned vertices: {n - len(kept)} removed, limit below {max_fraction:.0%}"
            continue
        why = _check(F2, len(V2))
        if why is not None:
            continue
        loops = topo.boundary_loops(F2)
        removed = np.setdiff1d(np.arange(n), kept)
        return Perforation(V=V2, F=F2, kept=kept, removed_vertices=removed,
                           removed_faces=removed_faces, seeds=seeds,
                           holes=_holes(F, removed_faces, kept, loops), target=target,
                           attempts=attempt)
    raise PerforationError(f"no valid perforation in {max_retries} draws; last: {why}")


HOLES_COLUMNS = ("name", "ok", "holes", "loops", "removed_vertices", "fraction", "attempts",
                 "reason")


def write_perforation(out_dir, name, V, F, p: Perforation, *, seed) -> None:
    """Write ``p`` (a perforation of the ground truth ``(V, F)``) as ``meshes/NAME.ply`` and its
    record ``holes/NAME.json`` under ``out_dir``, atomically."""
    out_dir = Path(out_dir)
    save_ply(out_dir / "meshes" / f"{name}.ply", p.V, p.F)
    record = {
        "name": name, "seed": seed, "attempts": p.attempts, "target_vertices": p.target,
        "n_vertices_gt": len(V), "n_faces_gt": len(F), "fraction": p.fraction,
        "seeds": p.seeds.tolist(), "removed_vertices": p.removed_vertices.tolist(),
        "removed_faces": p.removed_faces.tolist(), "holes": p.holes,
        "indexing": "perforated vertex i is ground-truth vertex kept[i], kept = sorted "
                    "complement of removed_vertices; faces and loops_gt use ground-truth ids",
    }
    write_json(out_dir / "holes" / f"{name}.json", record)


def perforate_file(item, *, out_dir, seed, n_holes, min_fraction, max_fraction,
                   max_retries, planar_angle=None) -> dict:
    """Perforate one selected mesh; write ``meshes/NAME.ply`` and ``holes/NAME.json``.

    The random stream is ``rng_for(seed, "perforate", name)``: independent of other models,
    of the executor, and of the training-mask stream.
    """
    name, path = item
    V, F = load_mesh(path)
    p = perforate(V, F, rng=rng_for(seed, "perforate", name), n_holes=n_holes,
                  min_fraction=min_fraction, max_fraction=max_fraction, max_retries=max_retries,
                  planar_angle=planar_angle)
    write_perforation(out_dir, name, V, F, p, seed=seed)
    return {"name": name, "ok": True, "holes": len(p.holes),
            "loops": sum(len(h["loops"]) for h in p.holes),
            "removed_vertices": len(p.removed_vertices), "fraction": round(p.fraction, 6),
            "attempts": p.attempts, "reason": ""}


def perforate_dataset(src, out, *, seed: int, perforate: dict, workers: int = 1,
                      scheduler=None) -> list:
    """Perforate the selected meshes of the chosen splits into ``out``.

    Parameters
    ----------
    src : path-like
        The ``select`` output (``manifest.csv``, ``meshes/``).
    out : path-like
        Written as a whole: ``meshes/``, ``holes/`` and ``holes.csv``.
    perforate : dict
        The ``perforate`` params section (``splits`` picks which models).
    """
    src = Path(src)
    kw = dict(perforate)
    splits = set(kw.pop("splits"))
    rows = [r for r in read_manifest(src / "manifest.csv") if r["accepted"] and r["split"] in splits]
    items = [(r["name"], src / "meshes" / f"{r['name']}.ply") for r in rows]
    with staged_dir(out) as stage:
        (stage / "meshes").mkdir()
        (stage / "holes").mkdir()
        res = map_items(perforate_file, items, names=[n for n, _ in items], workers=workers,
                        scheduler=scheduler, desc="perforate", out_dir=stage, seed=seed, **kw)
        table = [r.value if r.ok else dict.fromkeys(HOLES_COLUMNS, "") | {"name": r.name, "ok": False,
                                                                         "reason": r.error}
                 for r in res]
        write_csv(stage / "holes.csv", table, HOLES_COLUMNS)
    ok = sum(1 for t in table if t["ok"])
    print(f"perforate: {ok} of {len(table)} meshes perforated (splits: {sorted(splits)})",
          file=sys.stderr)
    for t in table:
        if not t["ok"]:
            print(f"  failed {t['name']}: {t['reason']}", file=sys.stderr)
    return table


@dataclass
class Case:
    """One perforated benchmark mesh and its ground truth."""
    name: str
    V: np.ndarray              # (n,3) the perforated mesh
    F: np.ndarray              # (m,3)
    Vg: np.ndarray             # (N,3) the intact (selected) mesh
    Fg: np.ndarray             # (M,3)
    record: dict               # the perforation record (write_perforation): removed ids, loops


def case_names(data, *, perforated="perforated") -> list:
    """The perforated meshes' names under ``data``, sorted."""
    return sorted(p.stem for p in (Path(data) / perforated / "meshes").glob("*.ply"))


def load_case(data, name: str, *, perforated="perforated", selected="selected") -> Case:
    """The perforated mesh ``name`` of ``data`` (a folder holding the ``selected`` and
    ``perforated`` stages' outputs; either may be given as another path) with its ground truth."""
    import json

    data = Path(data)
    pdir, sdir = data / perforated, data / selected
    V, F = load_mesh(pdir / "meshes" / f"{name}.ply")
    Vg, Fg = load_mesh(sdir / "meshes" / f"{name}.ply")
    rec = json.loads((pdir / "holes" / f"{name}.json").read_text())
    return Case(name, V, F, Vg, Fg, rec)

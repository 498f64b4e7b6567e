"""The Blender add-on's side of the engine, without ``bpy``: files, the command, the merge.

Blender's own Python has numpy but no torch, so the add-on drives ``srcurvann repair`` out of
process: it writes the object's triangles to a binary PLY (:func:`write_ply`, with the selection
as a per-vertex property), runs the command (:func:`command`, progress as lines:
``SRCURVANN_PROGRESS=lines``), reads the repaired PLY back (:func:`read_ply`) and merges it into
the Blender mesh by :func:`merge_plan`, which works out what to add and what to drop so that
the object keeps its own polygons (quads, n-gons, their data) wherever the repair kept their
triangles. Nothing here imports ``srcurvann``: the add-on ships these files alone.
"""
from __future__ import annotations

import os
import re
import shutil
from dataclasses import dataclass

import numpy as np

SELECTED = "selected"                       # the per-vertex property holding the selection
PROGRESS = re.compile(r"^srcurvann-progress (\S+) (\d+)/(\d+)$")
_TYPES = {"char": "i1", "uchar": "u1", "short": "<i2", "ushort": "<u2", "int": "<i4",
          "uint": "<u4", "float": "<f4", "double": "<f8", "int8": "i1", "uint8": "u1",
          "int16": "<i2", "uint16": "<u2", "int32": "<i4", "uint32": "<u4", "float32": "<f4",
          "float64": "<f8"}


class EngineError(RuntimeError):
    """The engine cannot be run, failed, or wrote something the add-on cannot read."""


def write_ply(path, V, T, vertex_props=None) -> None:
    """Write the triangles ``T`` ``(m,3)`` over ``V`` ``(n,3)`` as binary little-endian PLY
    (float64 coordinates, so Blender's float32 values arrive exactly), with per-vertex
    ``vertex_props`` (name -> (n,) uint8) after the coordinates; atomically."""
    V = np.ascontiguousarray(V, "<f8").reshape(-1, 3)
    T = np.asarray(T, np.int64).reshape(-1, 3)
    props = dict(vertex_props or {})
    dt = [("x", "<f8"), ("y", "<f8"), ("z", "<f8")] + [(k, "u1") for k in props]
    verts = np.zeros(len(V), dt)
    verts["x"], verts["y"], verts["z"] = V.T
    for k, v in props.items():
        verts[k] = np.asarray(v).astype(np.uint8)
    faces = np.zeros(len(T), [("n", "u1"), ("i", "<i4", (3,))])
    faces["n"], faces["i"] = 3, T
    head = ("ply\nformat binary_little_endian 1.0\n"
            f"element vertex {len(V)}\nproperty double x\nproperty double y\nproperty double z\n"
            + "".join(f"property uchar {k}\n" for k in props)
            + f"element face {len(T)}\nproperty list uchar int vertex_indices\nend_header\n")
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "wb") as f:
        f.write(head.encode("ascii") + verts.tobytes() + faces.tobytes())
    os.replace(tmp, path)


def read_ply(path):
    """A binary little-endian PLY of triangles, as ``srcurvann repair`` writes it: ``(V (n,3)
    float64, F (m,3) int64, vertex properties dict, face properties dict)``. Raises
    :class:`EngineError` for anything else."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply\n") or end < 0:
        raise EngineError(f"{path}: not a PLY file")
    lines = data[:end].decode("ascii", "replace").splitlines()
    if "format binary_little_endian 1.0" not in lines:
        raise EngineError(f"{path}: not a binary little-endian PLY")
    elements, cur = [], None
    for ln in lines:
        w = ln.split()
        if not w:
            continue
        if w[0] == "element":
            cur = (w[1], int(w[2]), [])
            elements.append(cur)
        elif w[0] == "property" and cur is not None:
            cur[2].append(w[1:])
    pos = end + len(b"end_header\n")
    out = {}
    for name, count, props in elements:
        dt = []
        for p in props:
            if p[0] == "list":                   # a face list: uchar count, three indices
                if p[1] not in ("uchar", "uint8"):
                    raise EngineError(f"{path}: face lists counted by {p[1]}")
                dt += [("_n", "u1"), (p[3], _TYPES[p[2]], (3,))]
            else:
                dt.append((p[1], _TYPES[p[0]]))
        arr = np.frombuffer(data, np.dtype(dt), count=count, offset=pos)
        pos += arr.nbytes
        out[name] = arr
    if "vertex" not in out or "face" not in out:
        raise EngineError(f"{path}: no vertex or face element")
    v, f = out["vertex"], out["face"]
    if (f["_n"] != 3).any():
        raise EngineError(f"{path}: faces that are not triangles")
    V = np.stack([v["x"], v["y"], v["z"]], 1).astype(np.float64)
    F = np.asarray(f["vertex_indices"], np.int64)
    vprops = {k: np.array(v[k]) for k in v.dtype.names if k not in ("x", "y", "z")}
    fprops = {k: np.array(f[k]) for k in f.dtype.names if k not in ("_n", "vertex_indices")}
    return V, F, vprops, fprops


def find_engine(path: str = "") -> str:
    """The ``srcurvann`` executable: ``path`` when set (a file, or a folder holding it), else
    the one on ``PATH``. Raises :class:`EngineError` saying where it looked."""
    if path:
        p = os.path.expanduser(path)
        if os.path.isdir(p):
            p = os.path.join(p, "srcurvann")
        if os.path.isfile(p) and os.access(p, os.X_OK):
            return p
        raise EngineError(f"srcurvann engine not found at '{path}': set the path of the "
                          f"'srcurvann' command (pip install srcurvann) in the add-on's "
                          f"preferences")
    found = shutil.which("srcurvann")
    if found is None:
        raise EngineError("srcurvann engine not found on PATH: install it (pip install "
                          "srcurvann) and set its path in the add-on's preferences")
    return found


@dataclass
class Options:
    """The operator's options, as the command's flags."""
    max_hole_edges: int = 0          # 0: no limit
    max_hole_diameter: float = 0.0   # a fraction of the bounding-box diagonal; 0: no limit
    keep_border: bool = False
    inpainter: str = "curvunet"
    strict: bool = False
    selected_only: bool = False


def command(engine: str, src: str, dst: str, opt: Options) -> list:
    """The ``srcurvann repair`` command line for ``opt``."""
    cmd = [engine, "repair", src, "-o", dst, "--inpainter", opt.inpainter]
    if opt.max_hole_edges > 0:
        cmd += ["--max-hole-edges", str(int(opt.max_hole_edges))]
    if opt.max_hole_diameter > 0:
        cmd += ["--max-hole-diameter", repr(float(opt.max_hole_diameter))]
    if opt.keep_border:
        cmd.append("--keep-border")
    if opt.strict:
        cmd.append("--strict")
    if opt.selected_only:
        cmd += ["--holes-touching", SELECTED]
    return cmd


def environment() -> dict:
    """The engine's environment: progress as lines (:data:`PROGRESS`)."""
    return dict(os.environ, SRCURVANN_PROGRESS="lines")


def progress(line: str):
    """``(what, done, total)`` of an engine progress line, or None."""
    m = PROGRESS.match(line.strip())
    return (m.group(1), int(m.group(2)), int(m.group(3))) if m else None


def last_error(stderr: str) -> str:
    """The engine's reason, its last non-progress line of stderr."""
    lines = [ln for ln in stderr.splitlines() if ln.strip() and not PROGRESS.match(ln.strip())]
    return lines[-1].strip() if lines else "no message"


@dataclass
class Plan:
    """How to merge a repair into the Blender mesh (:func:`merge_plan`)."""
    vmap: np.ndarray          # (n_out,) the Blender vertex of each output vertex, -1 for new
    new_coords: np.ndarray    # (k,3) the new vertices, in output order
    new_ids: np.ndarray       # (k,) their output indices
    drop_polygons: np.ndarray  # Blender polygons to delete (the repair changed a triangle)
    flip_polygons: np.ndarray  # Blender polygons kept whose winding the repair reversed
    add_faces: np.ndarray     # (a,3) output vertex indices of the triangles to add
    add_filled: np.ndarray    # (a,) bool, True for the fill's triangles


def _keys(T):
    """A void view of the sorted rows of ``T`` ``(m,3)``: one comparable key per triangle."""
    S = np.ascontiguousarray(np.sort(np.asarray(T, np.int64), 1))
    return S.view(np.dtype((np.void, S.dtype.itemsize * 3))).ravel()


def _same_winding(A, B):
    """Row-wise: whether triangles ``A`` and ``B`` (the same vertices) wind the same way."""
    ra = np.argmin(A, 1)
    rb = np.argmin(B, 1)
    i = np.arange(len(A))
    return A[i, (ra + 1) % 3] == B[i, (rb + 1) % 3]


def merge_plan(V, tris, tri_poly, V2, F2, new, filled) -> Plan:
    """What to change in a Blender mesh so that it becomes the repair ``(V2, F2)``.

    Parameters
    ----------
    V : (n,3) the Blender vertices, as sent
    tris : (t,3) int, the Blender loop triangles sent; ``tri_poly`` (t,) their polygons
    V2, F2 : the repaired mesh; ``new`` (n2,) bool its new vertices, ``filled`` (m2,) bool its
        fill's faces

    Returns
    -------
    Plan. The output's original vertices are found by their exact coordinates (the engine never
    moves one; duplicates it welded map to the first Blender vertex there). A polygon stays when
    the repair kept every one of its triangles; otherwise it goes, and the triangles the repair
    kept of it come back as triangles.
    """
    V = np.asarray(V, np.float64)
    V2 = np.asarray(V2, np.float64)
    F2 = np.asarray(F2, np.int64)
    new = np.asarray(new, bool)
    filled = np.asarray(filled, bool)
    tris = np.asarray(tris, np.int64)
    tri_poly = np.asarray(tri_poly, np.int64)
    orig = np.flatnonzero(~new)
    both = np.ascontiguousarray(np.vstack([V, V2[orig]]))
    key = both.view(np.dtype((np.void, 24))).ravel()
    _, first, inv = np.unique(key, return_index=True, return_inverse=True)
    at = first[inv.ravel()][len(V):]
    if (at >= len(V)).any():
        bad = orig[at >= len(V)][0]
        raise EngineError(f"the repair moved vertex {bad} ({V2[bad]}): refusing to merge")
    vmap = np.full(len(V2), -1, np.int64)
    vmap[orig] = at
    kept = np.flatnonzero(~filled)
    if (vmap[F2[kept]] < 0).any():
        raise EngineError("a face the repair kept uses a new vertex: refusing to merge")
    K = vmap[F2[kept]]                            # the kept triangles in Blender ids
    kk, tk = _keys(K), _keys(tris)
    order = np.argsort(tk, kind="stable")
    pos = np.searchsorted(tk[order], kk)
    pos = np.minimum(pos, len(tk) - 1) if len(tk) else pos
    hit = (len(tk) > 0) & (tk[order][pos] == kk) if len(tk) else np.zeros(len(kk), bool)
    match = np.full(len(kk), -1, np.int64)
    match[hit] = order[pos[hit]]
    present = np.zeros(len(tris), bool)
    present[match[hit]] = True
    n_poly = int(tri_poly.max()) + 1 if len(tri_poly) else 0
    whole = np.ones(n_poly, bool)
    np.logical_and.at(whole, tri_poly, present)
    drop = np.flatnonzero(~whole & np.isin(np.arange(n_poly), tri_poly))
    same = np.ones(len(kk), bool)
    same[hit] = _same_winding(K[hit], tris[match[hit]])
    rev = np.zeros(len(tris), bool)                   # per Blender triangle: reversed
    rev[match[hit & ~same]] = True
    any_rev = np.zeros(n_poly, bool)
    all_rev = np.ones(n_poly, bool)
    np.logical_or.at(any_rev, tri_poly, rev)
    np.logical_and.at(all_rev, tri_poly, rev)
    mixed = any_rev & ~all_rev & whole                # some triangles turned, others not
    drop = np.union1d(drop, np.flatnonzero(mixed))
    flip = np.flatnonzero(all_rev & any_rev & whole)
    back = ~hit | (np.isin(tri_poly[np.maximum(match, 0)], drop) & hit)
    add = np.concatenate([kept[back], np.flatnonzero(filled)])
    add_filled = np.concatenate([np.zeros(int(back.sum()), bool), np.ones(int(filled.sum()), bool)])
    new_ids = np.flatnonzero(new)
    return Plan(vmap, V2[new_ids], new_ids, drop, flip, F2[add], add_filled)

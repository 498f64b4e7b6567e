"""The ``select`` stage: find every mesh under a folder, keep the usable ones, normalize, split.

Paper, "Selection of 3D models". Any folder works: a flat folder of OBJ/OFF/PLY/STL/GLB files, or a
Google Scanned Objects download, whose models sit at ``NAME/meshes/model.obj`` and are named
``NAME`` here. Accepted meshes are normalized (bounding-box center at the origin, diagonal 1) and
written as ``meshes/NAME.ply``; ``manifest.csv`` holds one row per file found, accepted or not,
with the reason and the normalization (``V_original = V / scale + center``).
"""
from __future__ import annotations

import csv
import os
import re
import sys
from pathlib import Path

import numpy as np

from srcurvann.core.atomic import csv_text, staged_dir, write_text
from srcurvann.core.executor import map_items
from srcurvann.dataset.clean import Rejected, clean_mesh
from srcurvann.mesh.normalize import normalize
from srcurvann.dataset.split import assign_splits
from srcurvann.mesh.io import MeshError, load_mesh, save_ply
from srcurvann.viz import save_png

MANIFEST_COLUMNS = ("name", "source", "V", "F", "genus", "scale", "center_x", "center_y",
                    "center_z", "accepted", "split", "reason", "notes")

# the bins of the paper's polygon-count figure
HIST_EDGES = (0, 4000, 8000, 12000, 16000, 20000, 30000, 40000, 1_000_000)


def _safe(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", s).strip("_") or "mesh"


def model_name(path: Path, root: Path) -> str:
    """``NAME`` for ``NAME/meshes/model.obj`` (GSO layout), else the relative path joined by ``__``."""
    rel = path.relative_to(root) if path != root else Path(path.name)
    parts = rel.with_suffix("").parts
    if len(parts) >= 3 and parts[-2] == "meshes" and parts[-1] == "model":
        parts = parts[:-2]
    return "__".join(_safe(p) for p in parts)


def walk_files(src) -> list:
    """Every file under the folder ``src``, recursively, hidden files and folders skipped,
    following symbolic links to folders (a data folder of links to collections reads as the
    collections) and visiting each real folder once (a link loop ends)."""
    out, seen = [], set()
    for top, dirs, files in os.walk(src, followlinks=True):
        real = os.path.realpath(top)
        if real in seen:
            dirs[:] = []
            continue
        seen.add(real)
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        out += [Path(top) / f for f in files if not f.startswith(".")]
    return sorted(out)


def find_meshes(src, extensions) -> list:
    """All mesh files under ``src`` (:func:`walk_files`) as ``(name, path)`` pairs.

    Names are unique: files that would share a name (``bunny.obj`` beside ``bunny.off``) get
    their extension appended.
    """
    src = Path(src)
    exts = {e.lower().lstrip(".") for e in extensions}
    if src.is_file():
        files = [src]
        root = src.parent
    elif src.is_dir():
        root = src
        files = [p for p in walk_files(src) if p.is_file() and p.suffix.lower().lstrip(".") in exts]
    else:
        raise FileNotFoundError(f"data source '{src}' does not exist")
    names = [model_name(p, root) for p in files]
    clash = {n for n in names if names.count(n) > 1}
    names = [f"{n}_{p.suffix.lower().lstrip('.')}" if n in clash else n for n, p in zip(names, files)]
    return sorted(zip(names, files), key=lambda t: t[0])


def select_file(item, *, root, out_dir, min_faces, max_faces, keep_largest_component,
                repair_winding, merge_tolerance, min_face_area) -> dict:
    """Load, clean, normalize and write one mesh; returns its manifest row (never raises on bad input)."""
    name, path = item
    row = dict.fromkeys(MANIFEST_COLUMNS, "")
    row.update(name=name, source=_source(path, root), accepted=False)
    try:
        V, F = load_mesh(path)
        row.update(V=len(V), F=len(F))
        res = clean_mesh(V, F, min_faces=min_faces, max_faces=max_faces,
                         keep_largest_component=keep_largest_component,
                         repair_winding=repair_winding, merge_tolerance=merge_tolerance,
                         min_face_area=min_face_area)
    except MeshError as exc:
        row["reason"] = f"unreadable: {exc.reason}"
        return row
    except Rejected as exc:
        row["reason"] = str(exc)
        return row
    Vn, center, scale = normalize(res.V)
    save_ply(Path(out_dir) / f"{name}.ply", Vn, res.F)
    row.update(V=len(Vn), F=len(res.F), genus=res.genus, scale=repr(scale),
               center_x=repr(float(center[0])), center_y=repr(float(center[1])),
               center_z=repr(float(center[2])), accepted=True, notes="; ".join(res.notes))
    return row


def _source(path: Path, root: Path) -> str:
    try:
        return Path(path).relative_to(root).as_posix()
    except ValueError:
        return Path(path).name


def manifest_text(rows) -> str:
    """CSV text of manifest rows, columns in :data:`MANIFEST_COLUMNS` order."""
    return csv_text(rows, MANIFEST_COLUMNS)


def read_manifest(path) -> list:
    """Rows of a ``manifest.csv`` as dicts, with ``accepted`` as bool and counts as int."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        r["accepted"] = r["accepted"] == "True"
        for k in ("V", "F"):
            r[k] = int(r[k]) if r[k] else 0
    return rows


def polygon_histogram(faces, png_path, csv_path) -> None:
    """The paper's polygon-count figure (bars over fixed bins, with mean, max and min)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    faces = np.asarray(faces, dtype=np.int64)
    edges = np.array(HIST_EDGES, dtype=np.int64)
    top = max(int(edges[-1]), int(faces.max()) if len(faces) else 0)
    # the paper's bins include their upper end (0-4000, 4001-8000, ...); larger counts go last
    idx = np.searchsorted(edges[1:-1], faces, side="left")
    counts = np.bincount(idx, minlength=len(edges) - 1)
    labels = [f"{lo + (lo > 0)}-{hi}" for lo, hi in zip(edges[:-1], edges[1:])]
    labels[-1] = f"{edges[-2] + 1}-{'1M' if top <= 1_000_000 else top}"
    write_text(csv_path, "bin,models\n" + "".join(f"{b},{c}\n" for b, c in zip(labels, counts)))
    fig, ax = plt.subplots(figsize=(7, 4), dpi=100)
    bars = ax.bar(labels, counts, color="#4c72b0")
    ax.bar_label(bars)
    ax.set_xlabel("Number of polygons")
    ax.set_ylabel("Number of models")
    ax.tick_params(axis="x", rotation=45)
    if len(faces):
        ax.text(0.97, 0.95, f"Mean: {faces.mean():.0f}\nMax: {faces.max()}\nMin: {faces.min()}",
                transform=ax.transAxes, ha="right", va="top")
    ax.set_title(f"{len(faces)} selected models")
    fig.tight_layout()
    save_png(fig, png_path)


def select_dataset(src, out, reports, *, select: dict, split: dict, seed: int, workers: int = 1,
                   scheduler=None) -> list:
    """Run selection over ``src`` into ``out`` (``meshes/``, ``manifest.csv``) and ``reports``.

    Parameters
    ----------
    src : path-like
        Folder (or single file) to scan.
    out : path-like
        The stage output folder, replaced as a whole when the stage succeeds.
    reports : path-like
        Folder for ``polygons.png`` and ``polygons.csv``.
    select, split : dict
        The ``select`` and ``split`` params sections.
    seed : int
    workers, scheduler
        Executor settings (``run`` section).

    Returns
    -------
    rows : list of dict, the manifest rows.
    """
    src = Path(src)
    items = find_meshes(src, select["extensions"])
    root = src if src.is_dir() else src.parent
    kw = {k: v for k, v in select.items() if k != "extensions"}
    with staged_dir(out) as stage:
        results = map_items(select_file, items, names=[n for n, _ in items], workers=workers,
                            scheduler=scheduler, desc="select", root=root,
                            out_dir=stage / "meshes", **kw)
        rows = []
        for (name, path), res in zip(items, results):
            if res.ok:
                rows.append(res.value)
            else:  # an unexpected error inside the worker: record it, never abort
                rows.append(dict(name=name, source=_source(path, root), accepted=False,
                                 reason=f"error: {res.error}"))
        splits = assign_splits([r["name"] for r in rows if r["accepted"]], seed=seed, **split)
        for r in rows:
            r["split"] = splits.get(r["name"], "")
        (stage / "meshes").mkdir(exist_ok=True)
        write_text(stage / "manifest.csv", manifest_text(rows))
    reports = Path(reports)
    polygon_histogram([r["F"] for r in rows if r["accepted"]], reports / "polygons.png",
                      reports / "polygons.csv")
    n_ok = sum(r["accepted"] for r in rows)
    print(f"select: {n_ok} of {len(rows)} meshes accepted from {src}", file=sys.stderr)
    for r in rows:
        if not r["accepted"]:
            print(f"  rejected {r['name']} ({r['source']}): {r['reason']}", file=sys.stderr)
    return rows

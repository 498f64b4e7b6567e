"""The ``patches`` stage: selected models -> curvature images, validity masks and hole masks.

Per model (paper, "Curvature images for training"):

1. mean curvature of the whole normalized mesh (:mod:`srcurvann.images.curvature`), so patch
   borders see their true neighbourhood;
2. segmentations: geodesic farthest-point Voronoi cells for each ``k`` in ``patches.fps_seeds``
   (2, 5, 10: 17 cells, the first seed drawn from ``rng_for(seed, "patches", name)``), and the
   shape-diameter-function segmentation (``patches.sdf``);
3. each labelling: slivers merged into their neighbours, regions split into edge-connected
   pieces, every piece cut into topological disks (:func:`segment.disk_pieces`), pieces too small
   or still not disks dropped with the reason in ``dropped.csv``;
4. each disk: parametrized (``patches.param``), rendered at ``patches.image_size``, and given one
   hole mask from ``rng_for(seed, "masks", name, method, k, patch)`` (augmentation adds more).

Outputs (one folder, swapped in whole): ``curv/KEY.png`` (RGB), ``mask/KEY.png`` (255 = hole),
``valid/KEY.png`` (255 = inside the patch), ``index.parquet`` (one row per image, see
``INDEX_COLUMNS``) and ``dropped.csv``. ``KEY`` is ``MODEL__METHODK_PATCH``, e.g.
``synth-0003__fps05_002``. Every split listed in ``patches.splits`` is rendered and tagged with its
split: training reads train and val only; test-model images exist for the image evaluation.
"""
from __future__ import annotations

import io
import sys
from pathlib import Path

import numpy as np

from srcurvann.core.atomic import staged_dir, write_bytes, write_csv
from srcurvann.core.executor import map_items
from srcurvann.core.seeding import rng_for
from srcurvann.dataset.select import read_manifest
from srcurvann.images import segment
from srcurvann.images.curvature import mean_curvature
from srcurvann.images.masks import hole_mask
from srcurvann.images.parametrize import parametrize
from srcurvann.images.render import png_bytes, render_curvature
from srcurvann.mesh import topology as topo
from srcurvann.mesh.io import load_mesh

INDEX_COLUMNS = ("key", "model", "split", "method", "k", "patch", "depth", "vertices", "faces",
                 "flipped", "uv_scale", "valid_fraction", "mask_fraction", "mask_pixel_fraction",
                 "transform", "curv_scale", "param", "image_size")
DROPPED_COLUMNS = ("model", "method", "k", "faces", "reason")


def segmentations(V, F, *, name: str, seed: int, fps_seeds, sdf: dict):
    """The labellings of one mesh: ``[(method, k, face_label), ...]``."""
    out = []
    if fps_seeds:
        solver = segment.HeatGeodesics(V, F)
        first = int(rng_for(seed, "patches", name).integers(len(V)))
        for k in fps_seeds:
            _, label = segment.fps_patches(V, F, int(k), first=first, solver=solver)
            out.append(("fps", int(k), label))
    if sdf["enabled"]:
        from srcurvann.images.sdf import sdf_segment

        s = sdf_segment(V, F, n_rays=sdf["rays"], cone_angle=sdf["cone_angle"],
                        max_clusters=sdf["max_clusters"], smoothing=sdf["smoothing"],
                        seed=int(rng_for(seed, "sdf", name).integers(2 ** 31)))
        out.append(("sdf", s.k, s.label))
    return out


def mesh_patches(V, F, *, name: str, seed: int, image_size: int, margin: int, param: str,
                 fps_seeds, sdf: dict, min_faces: int, min_faces_fraction: float,
                 max_split_depth: int, curvature: dict, masks: dict):
    """All images of one mesh, in memory.

    Returns
    -------
    images : list of (row dict, rgb, mask, valid)
    dropped : list of dropped-piece dicts (``DROPPED_COLUMNS``)
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    H = mean_curvature(V, F)
    floor = max(int(min_faces), int(np.ceil(min_faces_fraction * len(F))))
    images, dropped = [], []
    for method, k, label in segmentations(V, F, name=name, seed=seed, fps_seeds=fps_seeds, sdf=sdf):
        label = segment.merge_small(F, label, floor)
        pid = 0
        for piece in segment.region_pieces(F, label):
            disks, lost = segment.disk_pieces(V, F, piece, min_faces=floor, max_depth=max_split_depth)
            dropped += [{"model": name, "method": method, "k": k, "faces": len(f), "reason": why}
                        for f, why in lost]
            for faces, depth in disks:
                Vs, Fs, vid = topo.remove_unreferenced(V, F[faces])
                p = parametrize(Vs, Fs, method=param, size=image_size, margin=margin)
                r = render_curvature(p.uv, Fs, H[vid], image_size, **curvature)
                hm = hole_mask(p.uv, Fs, r.face, rng=rng_for(seed, "masks", name, method, k, pid),
                               **masks)
                inside = max(int((r.valid > 0).sum()), 1)
                row = {"key": f"{name}__{method}{k:02d}_{pid:03d}", "model": name, "method": method,
                       "k": k, "patch": pid, "depth": depth, "vertices": len(Vs), "faces": len(Fs),
                       "flipped": p.flipped, "uv_scale": p.scale, "valid_fraction": inside / image_size ** 2,
                       "mask_fraction": hm.fraction,
                       "mask_pixel_fraction": float((hm.mask > 0).sum()) / inside,
                       "transform": curvature["transform"], "curv_scale": float(curvature["scale"]),
                       "param": param, "image_size": image_size}
                images.append((row, r.rgb, hm.mask, r.valid))
                pid += 1
    return images, dropped


def patches_file(item, *, out_dir, **kw):
    """Render one selected model into ``out_dir``; returns ``(rows, dropped)``."""
    name, path, split = item
    V, F = load_mesh(path)
    images, dropped = mesh_patches(V, F, name=name, **kw)
    out_dir = Path(out_dir)
    rows = []
    for row, rgb, mask, valid in images:
        for sub, arr in (("curv", rgb), ("mask", mask), ("valid", valid)):
            write_bytes(out_dir / sub / f"{row['key']}.png", png_bytes(arr))
        rows.append(row | {"split": split})
    return rows, dropped


def index_bytes(rows) -> bytes:
    """``index.parquet`` content: columns ``INDEX_COLUMNS``, rows in the given order."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist([{c: r[c] for c in INDEX_COLUMNS} for r in rows]) if rows else \
        pa.table({c: pa.array([], pa.string()) for c in INDEX_COLUMNS})
    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd")
    return buf.getvalue()


def read_index(path):
    """``index.parquet`` as a pandas DataFrame."""
    import pandas as pd

    return pd.read_parquet(path)


def contact_sheet(out_dir, rows, path, *, n: int, seed: int) -> None:
    """A grid of ``n`` random (curvature image, same image with the hole in white) pairs."""
    from srcurvann.images.render import load_image, save_image

    if not rows:
        return
    rng = rng_for(seed, "contact-sheet")
    pick = np.sort(rng.choice(len(rows), size=min(n, len(rows)), replace=False))
    tiles = []
    for i in pick:
        key = rows[i]["key"]
        rgb = load_image(Path(out_dir) / "curv" / f"{key}.png")
        mask = load_image(Path(out_dir) / "mask" / f"{key}.png")
        holed = np.where(mask[..., None] > 0, 255, rgb).astype(np.uint8)
        pad = np.full((rgb.shape[0], 2, 3), 128, np.uint8)
        tiles.append(np.concatenate([rgb, pad, holed, np.full((rgb.shape[0], 6, 3), 128, np.uint8)], 1))
    cols = 4
    while len(tiles) % cols:
        tiles.append(np.full_like(tiles[0], 128))
    grid = [np.concatenate(tiles[r * cols:(r + 1) * cols], 1) for r in range(len(tiles) // cols)]
    gap = np.full((6, grid[0].shape[1], 3), 128, np.uint8)
    save_image(path, np.concatenate([x for g in grid for x in (g, gap)], 0))


def patches_dataset(src, out, reports, *, seed: int, patches: dict, curvature: dict, masks: dict,
                    workers: int = 1, scheduler=None) -> list:
    """Render every selected model of ``patches.splits`` into ``out`` (see module notes).

    Returns
    -------
    rows : list of index rows (dicts), in model order.
    """
    src = Path(src)
    kw = dict(patches)
    splits = set(kw.pop("splits"))
    n_sheet = kw.pop("contact_sheet")
    rows = [r for r in read_manifest(src / "manifest.csv") if r["accepted"] and r["split"] in splits]
    items = [(r["name"], src / "meshes" / f"{r['name']}.ply", r["split"]) for r in rows]
    with staged_dir(out) as stage:
        for sub in ("curv", "mask", "valid"):
            (stage / sub).mkdir()
        res = map_items(patches_file, items, names=[n for n, _, _ in items], workers=workers,
                        scheduler=scheduler, desc="patches", out_dir=stage, seed=seed,
                        curvature=curvature, masks=masks, **kw)
        index, dropped = [], []
        for r in res:
            if r.ok:
                index += r.value[0]
                dropped += r.value[1]
            else:
                dropped.append({"model": r.name, "method": "", "k": "", "faces": "",
                                "reason": f"model failed: {r.error}"})
        write_bytes(stage / "index.parquet", index_bytes(index))
        write_csv(stage / "dropped.csv", dropped, DROPPED_COLUMNS)
        contact_sheet(stage, index, Path(reports) / "contact.png", n=n_sheet, seed=seed)
    n_models = sum(1 for r in res if r.ok)
    print(f"patches: {len(index)} images from {n_models} of {len(items)} models "
          f"(splits: {sorted(splits)}), {len(dropped)} pieces dropped (see dropped.csv)",
          file=sys.stderr)
    for r in res:
        if not r.ok:
            print(f"  failed {r.name}: {r.error}", file=sys.stderr)
    return index

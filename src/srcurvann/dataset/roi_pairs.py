"""The ``roi_pairs`` stage: repair-time training pairs, (what the repair shows the image source,
what the oracle would answer), from intact training meshes.

The paper trains its networks on random masks over patches of intact meshes, but at repair time
the network sees something else: a region of interest around a Liepa fill, parametrized with the
fill inside, the loop ring masked too. This stage makes exactly that input and its ideal answer:

1. every selected model of ``roi_pairs.splits`` (by model, from ``select``'s manifest, so the
   split is the pipeline's) is perforated ``roi_pairs.perforations`` times, each draw with its own
   stream ``rng_for(seed, "roi_pairs", model, k)`` and the ``perforate`` params. Variety, as
   scans have it: perforation ``k`` uses hole set ``hole_sets[k % S]`` and resolution
   ``resolutions[(k // S) % R]`` of the model (:func:`srcurvann.mesh.resample.resample`:
   decimated to that share of its faces, or Loop-subdivided for 4), so every resolution gets
   every hole set (``n_holes``,
   ``min_fraction``, ``max_fraction`` over the ``perforate`` params: the benchmark's 5 large
   holes, or dozens of small ones of 8 to 40 boundary edges); a resolution that cannot be made
   (the mesh would break, or exceed ``max_faces``) falls back to the model as it is;
2. each perforation is Liepa-filled at every density of ``roi_pairs.densities`` (the coarse and
   the fine pass of the coarse-to-fine repair; ``null`` is CGAL's default, the fine pass);
3. every hole whose region of interest the repair would deform is rendered by the repair's own
   code (:func:`srcurvann.roi.context.hole_rois` and :func:`srcurvann.roi.image.roi_image`,
   with the ``repair``, ``patches`` and ``curvature`` params), and the ground truth's curvature is
   rendered over it by the :class:`srcurvann.roi.source.Oracle`. A hole whose oracle has nothing
   to offer (its ground-truth region is no disk) gives no pair.

``roi_pairs.target: offset`` makes the second target's pairs instead (``stats.json`` format
``offsets``): the input is the scale-free curvature (:func:`srcurvann.roi.image.scale_free_t`), the
target the truth's offset along the fill's normals (:class:`srcurvann.roi.source.OffsetOracle`)
over the ROI's length (:func:`srcurvann.roi.image.roi_radius`), ``KEY.offset.npy`` float32 in place
of ``target.png``, the length in the JSON's ``radius``.

Shards (one per model, ``SPLIT-NAME.tar``, byte-reproducible like ``augment``'s): sample ``KEY``
(``MODEL_pK_PASS_hI``) has ``KEY.input.png`` and ``KEY.target.png`` (the colormap parameter ``t``
of the rendering and of the oracle, 16-bit gray, ``t = value / 65535``), ``KEY.mask.png`` (255 =
to inpaint), ``KEY.valid.png`` (255 = inside the patch) and ``KEY.json`` (``model``, ``split``,
``perforation``, ``pass``, ``density``, ``hole``, ``mask_fraction``, ``transform``,
``curv_scale``, ``resolution``, ``hole_set``, ``edges``). ``stats.json`` has ``format: pairs`` and per split the models, samples and
shards with their counts, the form :class:`srcurvann.data.ShardDataset` reads.
"""
from __future__ import annotations

import io
import json
import sys
import tarfile
import time
from pathlib import Path

import numpy as np

from srcurvann.core.atomic import staged_dir, write_bytes, write_json
from srcurvann.core.executor import map_items
from srcurvann.core.seeding import rng_for

TARGETS = ("curvature", "offset")


def mesh_pairs(V, F, *, rng, perforations: int, densities, perforate: dict, render, rois,
               hole_sets=None, resolutions=(1.0,), max_faces: int | None = None,
               target: str = "curvature"):
    """The pairs of one intact mesh ``(V, F)`` (module notes, steps 1 to 3).

    Parameters
    ----------
    perforate : keywords of :func:`srcurvann.dataset.perforate.perforate` (not ``rng``)
    render : :class:`srcurvann.roi.image.RenderSettings`, how the repair renders
    rois : :class:`srcurvann.roi.context.RoiSettings`, how it cuts its regions of interest
    hole_sets : list of dicts, optional
        Overrides of ``perforate`` per perforation (module notes); None: ``perforate`` alone.
    resolutions : sequence of float
        Face-count ratios of the model's variants, cycled over the perforations.
    target : {"curvature", "offset"}
        What the pairs teach (module notes).

    Returns
    -------
    list of ``(perforation, density, hole, input_t, target, mask, valid, info)`` (``info``:
    resolution, hole set, boundary edges, and for offsets the ROI's ``radius``; ``target`` the
    oracle's ``t`` image, or the offset over the radius, ``(H, W)`` float32), plus the number of
    perforations that failed.
    """
    from srcurvann.mesh.resample import ResampleError, resample

    from srcurvann.mesh.normalize import normalize
    from srcurvann.dataset.perforate import PerforationError, perforate as perf
    from srcurvann.images.curvature import mean_curvature
    from srcurvann.roi.context import hole_rois
    from srcurvann.roi.fill import liepa_fill
    from srcurvann.roi.image import roi_image, roi_radius, scale_free_t
    from srcurvann.roi.source import OffsetOracle, Oracle

    if target not in TARGETS:
        raise ValueError(f"roi_pairs: unknown target '{target}' (expected one of {TARGETS})")
    offset = target == "offset"
    out, failed = [], 0
    sets = list(hole_sets) if hole_sets else [{}]
    resolutions = list(resolutions) or [1.0]
    variants = {}
    V0, F0 = V, F
    for k in range(perforations):
        hs = k % len(sets)
        ratio = float(resolutions[(k // len(sets)) % len(resolutions)])
        if ratio not in variants:
            try:
                variants[ratio] = resample(V0, F0, ratio, max_faces=max_faces)
            except ResampleError:
                variants[ratio] = (V0, F0)
        V, F = variants[ratio]
        try:
            p = perf(V, F, rng=rng_for(*rng, k), **(perforate | dict(sets[hs])))
        except PerforationError:
            failed += 1
            continue
        Vn, center, s = normalize(p.V)
        oracle = (OffsetOracle if offset else Oracle)(V, F, p.kept, p.removed_faces, render)
        oracle.set_frame(center, s)
        for density in densities:
            try:
                fill = liepa_fill(Vn, p.F, **({} if density is None else {"density": density}))
            except (ValueError, RuntimeError):
                continue
            H = mean_curvature(fill.V, fill.F)            # the fill does not move here
            for rec, roi in hole_rois(fill, fill.V, len(p.V), rois):
                if roi is None:
                    continue
                try:
                    img = roi_image(roi, fill.V, render, H=H)
                    truth = oracle(img)
                except (ValueError, np.linalg.LinAlgError, RuntimeError):
                    continue
                if truth is img.t or not img.mask.any():
                    continue
                info = {"resolution": ratio if variants[ratio][0] is not V0 or ratio == 1 else 1.0,
                        "hole_set": hs, "edges": rec["edges"]}
                t_in = img.t
                if offset:
                    R = roi_radius(roi)
                    if not (np.isfinite(truth).all() and R > 0):
                        continue
                    t_in = scale_free_t(img.t, R, render)
                    truth = (np.asarray(truth, np.float64) / R).astype(np.float32)
                    info["radius"] = round(R, 9)
                out.append((k, density, rec["hole"], t_in, truth, img.mask, img.valid, info))
    return out, failed


def pairs_shard(samples, target: str = "curvature") -> bytes:
    """A WebDataset tar of ``(key, input_t, target, mask, valid, meta)``, byte-reproducible
    (``target``: what the samples' targets are, module notes)."""
    from srcurvann.dataset.augment import tar_member
    from srcurvann.images.render import png_bytes, t_png_bytes

    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w", format=tarfile.USTAR_FORMAT) as tar:
        for key, t_in, t_out, mask, valid, meta in samples:
            tar_member(tar, f"{key}.input.png", t_png_bytes(t_in))
            if target == "offset":
                npy = io.BytesIO()
                np.save(npy, np.asarray(t_out, np.float32), allow_pickle=False)
                tar_member(tar, f"{key}.offset.npy", npy.getvalue())
            else:
                tar_member(tar, f"{key}.target.png", t_png_bytes(t_out))
            tar_member(tar, f"{key}.mask.png", png_bytes(np.where(mask, 255, 0)))
            tar_member(tar, f"{key}.valid.png", png_bytes(np.where(valid, 255, 0)))
            tar_member(tar, f"{key}.json", json.dumps(meta, sort_keys=True).encode())
    return buf.getvalue()


def pairs_item(item, *, selected, out_dir, seed, perforations, densities, perforate, render,
               rois, hole_sets=None, resolutions=(1.0,), max_faces=None, target="curvature"):
    """One model's shard; returns ``(shard name, samples, failed perforations, seconds)``."""
    from srcurvann.mesh.io import load_mesh

    name, split = item
    t0 = time.perf_counter()
    V, F = load_mesh(Path(selected) / "meshes" / f"{name}.ply")
    pairs, failed = mesh_pairs(V, F, rng=(seed, "roi_pairs", name), perforations=perforations,
                               densities=densities, perforate=perforate, render=render,
                               rois=rois,
                               hole_sets=hole_sets, resolutions=resolutions, max_faces=max_faces,
                               target=target)
    samples = []
    for k, density, hole, t_in, t_out, mask, valid, info in pairs:
        pas = "fine" if density is None else "coarse"
        meta = {"model": name, "split": split, "perforation": k, "pass": pas, "density": density,
                "hole": hole, "mask_fraction": round(float(mask.sum()) / max(int(valid.sum()), 1), 6),
                "transform": render.transform, "curv_scale": float(render.scale), **info}
        if target == "offset":
            meta["target"] = "offset"
        samples.append((f"{name}_p{k}_{pas}_h{hole}", t_in, t_out, mask, valid, meta))
    shard = f"{split}-{name}.tar"
    if samples:
        write_bytes(Path(out_dir) / shard, pairs_shard(samples, target))
    return shard, len(samples), failed, time.perf_counter() - t0


def roi_pairs_dataset(selected, out, *, seed: int, cfg, workers: int = 1, scheduler=None) -> dict:
    """Write the pairs of every selected model of ``cfg.roi_pairs.splits`` into ``out``."""
    from srcurvann.core.config import to_kwargs
    from srcurvann.dataset.select import read_manifest
    from srcurvann.roi.context import RoiSettings
    from srcurvann.roi.image import RenderSettings

    selected = Path(selected)
    rp = cfg.roi_pairs
    perf = to_kwargs(cfg.perforate)
    perf.pop("splits")
    rows = [r for r in read_manifest(selected / "manifest.csv")
            if r["accepted"] and r["split"] in set(rp.splits)]
    items = [(r["name"], r["split"]) for r in rows]
    densities = [None if d is None else float(d) for d in rp.densities]
    hole_sets = [dict(h) for h in to_kwargs(rp)["hole_sets"] or []] or None
    resolutions = [float(r) for r in rp.resolutions]
    target = str(rp.target)
    stats = {"format": "offsets" if target == "offset" else "pairs", "seed": seed, "perforations": rp.perforations,
             "densities": densities, "hole_sets": hole_sets, "resolutions": resolutions,
             "splits": {}}
    t0 = time.perf_counter()
    with staged_dir(out) as stage:
        res = map_items(pairs_item, items, names=[n for n, _ in items], workers=workers,
                        scheduler=scheduler, desc="roi_pairs", selected=str(selected),
                        out_dir=str(stage), seed=seed, perforations=rp.perforations,
                        densities=densities, perforate=perf,
                        render=RenderSettings.from_config(cfg), rois=RoiSettings.from_config(cfg),
                        hole_sets=hole_sets, resolutions=resolutions, max_faces=rp.max_faces,
                        target=target)
        for (name, split), r in zip(items, res):
            s = stats["splits"].setdefault(split, {"models": 0, "model_names": [], "samples": 0,
                                                   "failed_perforations": 0, "shards": {}})
            if not r.ok:
                print(f"roi_pairs: {name}: {r.error}", file=sys.stderr)
                continue
            shard, n, failed, _ = r.value
            s["failed_perforations"] += failed
            if n:
                s["models"] += 1
                s["model_names"].append(name)
                s["samples"] += n
                s["shards"][shard] = n
        write_json(stage / "stats.json", stats)
    wall = time.perf_counter() - t0
    total = sum(s["samples"] for s in stats["splits"].values())
    for split, s in stats["splits"].items():
        print(f"roi_pairs: {split}: {s['models']} models -> {s['samples']} pairs", file=sys.stderr)
    print(f"roi_pairs: {total} pairs in {wall:.1f} s ({total / max(wall, 1e-9):.2f} pairs/s, "
          f"{workers} workers)", file=sys.stderr)
    return stats

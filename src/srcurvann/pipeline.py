"""The pipeline's stages as one table: what paths each takes and which library call it makes.

``stages/NAME.py`` (what ``dvc.yaml`` runs) and ``srcurvann NAME`` (the console script) both go
through :func:`stage_main`, so a stage run by DVC and an ad-hoc run read the same ``params.yaml``,
take the same ``key=value`` overrides and call the same library function.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from srcurvann.core.config import ConfigError, load_params, to_kwargs
from srcurvann.core.timings import timings_dir, write_timings


@dataclass(frozen=True)
class Stage:
    help: str
    paths: dict            # option name -> default path (None: taken from params)
    run: Callable          # run(paths: dict[str, Path], cfg) -> int exit code
    options: dict = field(default_factory=dict)   # other string options -> default
    wants_args: bool = False   # run(paths, cfg, args): a stage that re-loads params per variant


def _generate(p, cfg):
    from srcurvann.dataset.synthetic import generate_dataset

    s = cfg.data.synthetic
    infos = generate_dataset(p["out"], n=s.n, faces=s.faces, seed=s.seed, grid=s.grid,
                             workers=cfg.run.workers, scheduler=cfg.run.scheduler)
    return 0 if len(infos) == s.n else 1


def _select(p, cfg):
    from srcurvann.dataset.select import select_dataset

    src = p["src"] if p["src"] is not None else Path(cfg.data.source)
    rows = select_dataset(src, p["out"], p["reports"], select=to_kwargs(cfg.select),
                          split=to_kwargs(cfg.split), seed=cfg.seed, workers=cfg.run.workers,
                          scheduler=cfg.run.scheduler)
    if not any(r["accepted"] for r in rows):
        print(f"select: no usable mesh under {src}; see {p['out']}/manifest.csv", file=sys.stderr)
        return 1
    return 0


def _perforate(p, cfg):
    from srcurvann.dataset.perforate import perforate_dataset

    perforate_dataset(p["src"], p["out"], seed=cfg.seed, perforate=to_kwargs(cfg.perforate),
                      workers=cfg.run.workers, scheduler=cfg.run.scheduler)
    return 0


def _patches(p, cfg):
    from srcurvann.dataset.patches import patches_dataset

    rows = patches_dataset(p["src"], p["out"], p["reports"], seed=cfg.seed,
                           patches=to_kwargs(cfg.patches), curvature=to_kwargs(cfg.curvature),
                           masks=to_kwargs(cfg.masks), workers=cfg.run.workers,
                           scheduler=cfg.run.scheduler)
    return 0 if rows else 1


def _augment(p, cfg):
    from srcurvann.dataset.augment import augment_dataset

    stats = augment_dataset(p["src"], p["out"], seed=cfg.seed, augment=to_kwargs(cfg.augment),
                            workers=cfg.run.workers, scheduler=cfg.run.scheduler)
    return 0 if stats["splits"] else 1


def _roi_pairs(p, cfg):
    from srcurvann.dataset.roi_pairs import roi_pairs_dataset

    stats = roi_pairs_dataset(p["src"], p["out"], seed=cfg.seed, cfg=cfg, workers=cfg.run.workers,
                              scheduler=cfg.run.scheduler)
    return 0 if any(s["samples"] for s in stats["splits"].values()) else 1


def _train(p, cfg):
    return _run_training(p, cfg, None)


def _fairing(p, cfg):
    from srcurvann.prior.fairing import FairingObjective

    try:
        objective = FairingObjective(p["shards"], cfg, seed=cfg.seed)
    except (FileNotFoundError, ValueError) as exc:
        print(f"fairing: {exc}", file=sys.stderr)
        return 2
    return _run_training(p, cfg, objective)


def _run_training(p, cfg, objective):
    """The train and fairing stages: one architecture's run of :func:`srcurvann.inpaint.train.train`
    on the shards' pixel losses, or on ``objective``'s."""
    from srcurvann.inpaint.nets import ARCHS
    from srcurvann.inpaint.train import CheckpointError, train

    arch = p["arch"]
    if arch not in ARCHS:
        print(f"train: unknown architecture '{arch}' (expected one of {tuple(ARCHS)})",
              file=sys.stderr)
        return 2
    out = p["out"] or Path("models") / arch                 # defaults follow the architecture
    logs = p["logs"] or Path("metrics") / "train" / arch
    try:
        exclude = _held_out(p.get("folds"), cfg, training=True)
        render = {**{k: cfg.patches[k] for k in ("image_size", "margin", "param")},
                  "transform": cfg.curvature.transform, "scale": float(cfg.curvature.scale)}
        s = train(arch, p["shards"], out, cfg=to_kwargs(cfg.train), seed=cfg.seed, log_dir=logs,
                  skip_corrupt=cfg.data.skip_corrupt, render=render, objective=objective,
                  exclude=exclude)
    except (CheckpointError, ValueError) as exc:
        print(f"train: {exc}", file=sys.stderr)
        return 2
    if int(os.environ.get("RANK", "0")) == 0:           # one line per run, not per DDP rank
        speed = f", {s['images_per_s']:.1f} images/s on {s['device']}" if "images_per_s" in s else ""
        extra = f", val fairing ratio {s['val_fairing_median']:.4f}" if "val_fairing_median" in s else ""
        print(f"train {arch}: {s['step']} steps{speed}, val L1 (hole) "
              f"{s.get('val_l1_hole', float('nan')):.4f}{extra}", file=sys.stderr)
    return 0


def _held_out(folds, cfg, *, training: bool = False) -> frozenset:
    """The models of fold ``folds.hold_out`` of the folds table ``folds`` (none without both);
    for a ``training`` run, the models it must not read
    (:func:`srcurvann.data.training_exclusion`: also those ``folds.train_fraction`` drops).

    Raises
    ------
    ValueError
        When only one of the two is given, a fraction below 1 comes without them, or the fold
        has no model.
    """
    from srcurvann.data import fold_models, training_exclusion

    if (folds is None) != (cfg.folds.hold_out is None):
        raise ValueError("a cross-validation run needs both --folds FILE and folds.hold_out "
                         f"(got --folds {folds}, folds.hold_out {cfg.folds.hold_out})")
    if folds is None:
        if training and float(cfg.folds.train_fraction) != 1.0:
            raise ValueError(f"folds.train_fraction {cfg.folds.train_fraction} needs --folds FILE "
                             "and folds.hold_out (the share is of the other folds' models)")
        return frozenset()
    if training:
        return training_exclusion(folds, cfg.folds.hold_out, cfg.folds.train_fraction, cfg.seed)
    return fold_models(folds, cfg.folds.hold_out)


def _cv_repair(p, cfg, args):
    from srcurvann.core.atomic import write_json
    from srcurvann.prior.cv import fold_errors

    try:
        names = _held_out(p["folds"], cfg)
        if not names:
            raise ValueError("cv_repair: set folds.hold_out")
        res = fold_errors(p["data"], names, p["model"], cfg=cfg, params=args.params,
                          presets=args.preset, overrides=args.overrides)
    except (FileNotFoundError, ValueError) as exc:
        print(f"cv_repair: {exc}", file=sys.stderr)
        return 2
    write_json(p["out"], {"fold": cfg.folds.hold_out, **res})
    n = len(next(iter(res["variants"].values()))["per_mesh"]) if res["variants"] else 0
    print(f"cv_repair: fold {cfg.folds.hold_out}: {n} of {len(names)} meshes scored",
          file=sys.stderr)
    return 0 if n else 1


def _cv_table(p, cfg):
    from srcurvann.core.atomic import write_json, write_text
    from srcurvann.prior.cv import cv_summary, format_markdown, read_folds

    files = sorted(Path(p["src"]).glob("fold-*.json"))
    try:
        summary = cv_summary(read_folds(files), cfg.cv.reference)
    except ValueError as exc:
        print(f"cv_table: {exc}", file=sys.stderr)
        return 2
    write_json(p["out"], summary)
    text = format_markdown(summary)
    write_text(p["report"], text)
    print(text, file=sys.stderr)
    return 0


def provenance(cfg) -> dict:
    """What made a shipped file: the git commit of the working tree (``+dirty`` when it has
    uncommitted changes other than to a ``dvc.lock``, which DVC rewrites after every stage of
    the run itself; ``unknown`` outside a checkout) and a digest of the resolved params
    (``params.yaml`` with its presets and overrides)."""
    import hashlib
    import subprocess

    from omegaconf import OmegaConf

    def git(*a):
        try:
            return subprocess.run(["git", *a], capture_output=True, text=True, check=True,
                                  timeout=30).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return None

    commit = git("rev-parse", "HEAD") or "unknown"
    changed = (git("status", "--porcelain", "--untracked-files=no") or "").splitlines()
    if commit != "unknown" and any(not ln.rstrip().endswith("dvc.lock") for ln in changed):
        commit += "+dirty"
    digest = hashlib.sha256(OmegaConf.to_yaml(cfg, resolve=True).encode()).hexdigest()[:16]
    return {"commit": commit, "params": digest}


def _folds(p, cfg):
    from srcurvann.core.atomic import write_csv
    from srcurvann.dataset.select import read_manifest
    from srcurvann.dataset.split import source_folds

    rows = [r for r in read_manifest(Path(p["src"]) / "manifest.csv") if r["accepted"]]
    try:
        folds = source_folds([r["name"] for r in rows], k=cfg.folds.k, pattern=cfg.folds.pattern,
                             seed=cfg.seed)
    except ValueError as exc:
        print(f"folds: {exc}", file=sys.stderr)
        return 2
    table = [{"name": r["name"], "group": folds[r["name"]][0], "fold": folds[r["name"]][1],
              "split": r["split"]} for r in sorted(rows, key=lambda r: r["name"])]
    write_csv(p["out"], table, ["name", "group", "fold", "split"])
    for f in range(cfg.folds.k):
        members = [t for t in table if t["fold"] == f]
        groups = sorted({t["group"] for t in members})
        print(f"folds: fold {f}: {len(members)} models, {len(groups)} groups "
              f"({', '.join(groups[:6])}{', ...' if len(groups) > 6 else ''})", file=sys.stderr)
    return 0


def _rois(p, cfg):
    from srcurvann.prior.fairing import collect_rois

    coarse = p.get("coarse")
    try:
        exclude = _held_out(p.get("folds"), cfg)
    except ValueError as exc:
        print(f"rois: {exc}", file=sys.stderr)
        return 2
    stats = collect_rois(p["src"], p["out"], cfg=cfg, coarse_model=coarse or None,
                         workers=cfg.run.workers, scheduler=cfg.run.scheduler, exclude=exclude)
    return 0 if any(v["rois"] for k, v in stats.items() if k.startswith("train/")) else 1


def _pack(p, cfg):
    from srcurvann.inpaint.modelfile import CheckpointError, pack

    large = [Path(x) for x in str(p["large"]).split(",") if x]
    small = [Path(x) for x in str(p["small"] or "").split(",") if x]
    try:
        pack(large, p["out"], small=small or None, small_edges=cfg.pack.small_edges,
             small_diameter=cfg.pack.small_diameter, gain=cfg.pack.gain,
             small_gain=cfg.pack.small_gain, provenance=provenance(cfg),
             views=int(cfg.pack.views))
    except (CheckpointError, ValueError) as exc:
        print(f"pack: {exc}", file=sys.stderr)
        return 2
    return 0


def _evaluate_images(p, cfg):
    from srcurvann.core.atomic import write_json, write_text
    from srcurvann.inpaint import get_inpainter
    from srcurvann.inpaint.base import model_file
    from srcurvann.inpaint.evaluate import (evaluate_methods, inpainting_grid, load_test_samples,
                                            markdown_table)

    import torch

    # one thread: multithreaded CPU inference of the default-size networks summed in another
    # order from run to run, and a forced re-run changed the metrics' bytes
    torch.set_num_threads(1)
    samples = load_test_samples(p["shards"])
    if not samples:
        print(f"evaluate_images: no test samples in {p['shards']}", file=sys.stderr)
        return 1
    methods = {}
    for arch in cfg.train.archs:
        methods[arch] = get_inpainter(arch, checkpoint=model_file(p["models"], arch))
    for name in cfg.evaluate_images.classical:
        methods[name] = get_inpainter(name)
    res, preds = evaluate_methods(samples, methods, keep=6)
    res = {m: {k: (round(v, 7) if isinstance(v, float) else v) for k, v in r.items()}
           for m, r in res.items()}
    write_json(p["out"], {"test_samples": len(samples), "methods": res})
    write_text(p["report"], markdown_table(res) + "\nColumns of `inpainting_grid.png`: input "
               "(hole white), mask, " + ", ".join(methods) + ", ground truth.\n")
    inpainting_grid(samples, preds, Path(p["report"]).with_name("inpainting_grid.png"))
    print(markdown_table(res), file=sys.stderr)
    return 0


def _repair(p, cfg):
    from srcurvann.repair.stage import repair_dataset

    rows = repair_dataset(p["src"], p["gt"], p["out"], cfg=cfg, models=p["models"],
                          workers=cfg.run.workers, scheduler=cfg.run.scheduler)
    return 0 if any(r["ok"] is True for r in rows) else 1


def _evaluate(p, cfg):
    from srcurvann.evaluate.stage import evaluate_dataset

    summary = evaluate_dataset(p["src"], p["gt"], p["repaired"], p["out"], p["reports"],
                               evaluate=to_kwargs(cfg.evaluate), seed=cfg.seed,
                               workers=cfg.run.workers, scheduler=cfg.run.scheduler)
    return 0 if any(s["models"] for s in summary.values()) else 1


STAGES = {
    "generate": Stage("write the procedural default data set (data.synthetic)",
                      {"out": "data/synthetic"}, _generate),
    "select": Stage("keep closed, manifold, one-component meshes from data.source; normalize; split",
                    {"src": None, "out": "data/selected", "reports": "reports/select"}, _select),
    "perforate": Stage("punch farthest-point-seeded holes into the test meshes",
                       {"src": "data/selected", "out": "data/perforated"}, _perforate),
    "patches": Stage("segment, parametrize and render curvature images with hole masks",
                     {"src": "data/selected", "out": "data/patches", "reports": "reports/patches"},
                     _patches),
    "augment": Stage("augment patch images into WebDataset shards split by model",
                     {"src": "data/patches", "out": "data/shards"}, _augment),
    "roi_pairs": Stage("repair-time training pairs: perforated, Liepa-filled ROIs and the oracle's image",
                       {"src": "data/selected", "out": "data/roi_pairs"}, _roi_pairs),
    "train": Stage("train (or fine-tune) one inpainting architecture on the shards",
                   {"shards": "data/shards", "out": None, "logs": None, "folds": None}, _train,
                   {"arch": "lama"}),
    "folds": Stage("cross-validation folds of the selected models by source group (folds.*)",
                   {"src": "data/selected", "out": "data/folds.csv"}, _folds),
    "cv_repair": Stage("repair the meshes of fold folds.hold_out with its model, every cv.variants",
                       {"data": "data", "folds": "data/folds.csv", "model": None,
                        "out": "metrics/cv/fold.json"}, _cv_repair, wants_args=True),
    "cv_table": Stage("pool the cv_repair folds: per-fold and overall ratios, sign tests",
                      {"src": "metrics/cv", "out": "metrics/cv.json", "report": "reports/cv.md"},
                      _cv_table),
    "fairing": Stage("fine-tune one architecture on the fitted fairing loss of the rois stage's ROIs",
                     {"shards": "data/rois", "out": None, "logs": None}, _fairing,
                     {"arch": "curvunet"}),
    "rois": Stage("fairing ROIs of perforated, repaired meshes (the fairing stage's data)",
                  {"src": "data/selected", "out": "data/rois", "folds": None}, _rois,
                  {"coarse": ""}),
    "pack": Stage("pack model files into one ensemble file routed by hole size (pack.*); --large and "
                  "--small take comma-separated files, whose predictions are averaged",
                  {"large": None, "out": None}, _pack, {"small": ""}),
    "evaluate_images": Stage("image metrics of the trained and classical inpainters on the test shards",
                             {"shards": "data/shards", "models": "models",
                              "out": "metrics/inpainting.json", "report": "reports/inpainting.md"},
                             _evaluate_images),
    "repair": Stage("repair every perforated test mesh with every method in repair.methods",
                    {"src": "data/perforated", "gt": "data/selected", "models": "models",
                     "out": "data/repaired"}, _repair),
    "evaluate": Stage("Hausdorff metrics, tables and figures of every repair",
                      {"src": "data/perforated", "gt": "data/selected", "repaired": "data/repaired",
                       "out": "metrics/hausdorff.json", "reports": "reports"}, _evaluate),
}


def add_stage_arguments(parser: argparse.ArgumentParser, name: str) -> None:
    """The options every run of stage ``name`` takes: its paths, ``--params`` and overrides."""
    for opt, default in STAGES[name].paths.items():
        parser.add_argument(f"--{opt}", type=Path, default=None if default is None else Path(default),
                            help=f"default: {default if default is not None else 'from params or the architecture'}")
    for opt, default in STAGES[name].options.items():
        parser.add_argument(f"--{opt}", default=default, help=f"default: {default}")
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    parser.add_argument("--preset", action="append", default=[], metavar="FILE:SECTION",
                        help="merge this section of a params file onto --params (repeatable; "
                             "before the overrides)")
    parser.add_argument("overrides", nargs="*", metavar="key=value",
                        help="params overrides, e.g. perforate.max_fraction=0.05")


def run_stage(name: str, args: argparse.Namespace) -> int:
    """Load params with overrides and run stage ``name``; a config error, or an install without
    the pipeline extra (:mod:`srcurvann.core.extras`), exits with code 2."""
    from srcurvann.core.extras import MissingExtra, require

    try:
        require(f"the {name} stage")
    except MissingExtra as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        return 2
    try:
        cfg = load_params(args.params, args.overrides, getattr(args, "preset", ()))
    except ConfigError as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        return 2
    paths = {opt: getattr(args, opt) for opt in (*STAGES[name].paths, *STAGES[name].options)}
    t0 = time.time()
    st = STAGES[name]
    try:
        rc = st.run(paths, cfg, args) if st.wants_args else st.run(paths, cfg)
    except RuntimeError as exc:
        from srcurvann.core.executor import SchedulerError    # (only the stages that map import it)

        if not isinstance(exc, SchedulerError):
            raise
        print(f"{name}: {exc}", file=sys.stderr)              # run.scheduler names no scheduler
        rc = 2
    run = name + (f"-{paths['arch']}" if paths.get("arch") else "")
    write_timings(f"stage-{run}", {"stage": run, "seconds": round(time.time() - t0, 3),
                                   "started": round(t0, 3), "rc": rc})
    return rc


def stage_main(name: str, argv=None) -> int:
    """Entry point of ``python -m stages.NAME``."""
    parser = argparse.ArgumentParser(prog=f"python -m stages.{name}", description=STAGES[name].help)
    add_stage_arguments(parser, name)
    return run_stage(name, parser.parse_args(argv))


def stage_times(since: float | None = None) -> list[dict]:
    """The last recorded run of every stage (``timings/stage-*.json``), oldest first; with
    ``since`` (a Unix time), only the runs that started after it."""
    import json

    rows = [json.loads(p.read_text()) for p in sorted(timings_dir().glob("stage-*.json"))]
    rows = [r for r in rows if since is None or r["started"] >= since]
    return sorted(rows, key=lambda r: r["started"])


def format_stage_times(rows: list[dict], total: float | None = None) -> str:
    """A plain-text table of :func:`stage_times` rows, with their sum (and ``total``, the
    command's own wall time, which also holds DVC's hashing and start-up)."""
    lines = [f"{'stage':<24}{'wall s':>9}{'min':>7}  rc"]
    for r in rows:
        lines.append(f"{r['stage']:<24}{r['seconds']:>9.1f}{r['seconds'] / 60:>7.1f}  {r['rc']}")
    s = sum(r["seconds"] for r in rows)
    lines.append(f"{'stages (sum)':<24}{s:>9.1f}{s / 60:>7.1f}")
    if total is not None:
        lines.append(f"{'whole command':<24}{total:>9.1f}{total / 60:>7.1f}")
    return "\n".join(lines)

"""A loss on what the fairing makes of a predicted curvature image: the repair's fairing of each
hole's region of interest (or its first linearized step), scored against the ground truth, and a
fine-tuning loop on it.

The repair deforms a hole's new vertices with a damped least-squares fit of the cotangent
Laplacian to the target mean-curvature normals (:func:`srcurvann.repair.deform.fair_to_curvature`,
``normal_only``, ``absolute`` target). Linearized at Liepa's fill ``x0`` (operators, normals and
Voronoi areas fixed there), its first Gauss-Newton step is *linear in the target*:

    delta = delta0 + M H*          (normal offsets of the k new vertices)

with ``H*`` the target curvature at the fitted rows (new vertices and the hole's loop),
``delta0 = -K^-1 J^T (L x0)`` and ``M = -K^-1 J^T B``, ``K = J^T J + mu I`` the damped normal
matrix (``mu = damping`` times its mean diagonal, as the repair's first step), ``J`` the fitted
rows' Laplacian times the new vertices' normals, ``B`` the map ``H -> 2 H A n``. ``d``, the
signed distance along each new vertex's normal to the closest point of the ground truth, is
the offset that would put the vertex on the truth. The proxy error of a target is the
area-weighted mean ``|delta - d|`` over the new vertices; Liepa's own (``delta = 0``) is
``|d|``. A predicted ``t`` image reaches ``H*`` exactly as in the repair: the composite inside
the hole, bilinear at the rows' image positions, the colormap's inverse. Every step is a torch
operation, so the proxy is a training loss.

In the prior's pipeline (``prior/dvc.yaml``) the ``rois`` stage collects the ROIs
(:func:`collect_rois`) and the ``fairing`` stage trains on them through the train stage's own
loop (``train.objective: fairing``, :class:`FairingObjective`), with its resume, fingerprint,
snapshots and dvclive logs. By hand, for a study:

    python -m srcurvann.prior.fairing collect --data DATA [...] --out ROIS.pt [--coarse-model F.pt]
    python -m srcurvann.prior.fairing score --rois ROIS.pt --models PRIOR.pt S1.pt [--exact]

``collect`` repairs each perforated mesh of each ``DATA`` folder (``selected/``,
``perforated/``) fine only with the params' settings and records each hole's ROI as the repair
renders it (the network's input), the oracle's image, the linear operator and ``d``. With a
coarse model it runs the params' coarse-to-fine repair instead, that model on the coarse pass,
and records the fine pass as the network sees it there (on-policy; the start, and so ``d`` and
the reference error, are the carried coarse result's rather than Liepa's). ``score`` prints, per
source, the per-mesh proxy ratio to Liepa (each mesh's holes pooled by their summed error, as
the benchmark pools them): median, better, worst, geometric mean, and with ``--exact`` the same
for the repair's own nonlinear fairing run on each ROI with that target (the check of the
linearization). Collect from train-real's train split to train and its val split to choose,
never from dev.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np


class Recorder:
    """An image source that records every ROI image it is shown (with the oracle's image) and
    returns the rendering unchanged (the identity)."""

    probe_ok = False
    last = render = None

    def __init__(self, oracle):
        self.oracle, self.images = oracle, []
        self.name = "recorder"

    def set_frame(self, center, s):
        self.oracle.set_frame(center, s)

    def __call__(self, img):
        self.images.append((img, np.asarray(self.oracle(img), np.float64)))
        return img.t


class ByPass:
    """An image source that sends the coarse pass's ROIs to ``coarse`` and the fine pass's to
    ``fine``, by the pass each image says it comes from (``RoiImage.stage``): with a model as
    ``coarse`` and a :class:`Recorder` as ``fine``, the fine ROIs are recorded as a
    coarse-to-fine repair with that model shows them to the network (on-policy)."""

    probe_ok = False

    def __init__(self, coarse, fine):
        self.coarse, self.fine = coarse, fine
        self.name, self.last = "bypass", None
        self.render = getattr(coarse, "render", None)

    def set_frame(self, center, s):
        for src in (self.coarse, self.fine):
            src.set_frame(center, s)

    def __call__(self, img):
        return (self.coarse if img.stage == "coarse" else self.fine)(img)


def linear_step(V, F, free, rows, *, damping: float):
    """``(delta0, M, N)`` of the first linearized fairing step at ``V`` (module notes)."""
    import scipy.sparse as sp

    from srcurvann.repair.deform import _operators

    L, A, N = _operators(V, F)
    LR = L[rows]
    Nf = N[free]
    LRf = LR[:, free]
    J = sp.vstack([LRf @ sp.diags(Nf[:, c]) for c in range(3)]).tocsr()      # (3r, k)
    r0 = (LR @ V).T.reshape(-1)                                              # (3r,)
    B = sp.vstack([sp.diags(2.0 * A[rows] * N[rows, c]) for c in range(3)]).tocsr()   # (3r, r)
    JtJ = (J.T @ J).toarray()
    mu = damping * float(np.diag(JtJ).mean() or 1.0)
    K = JtJ + mu * np.eye(len(free))
    rhs = np.concatenate([(J.T @ r0)[:, None], (J.T @ B).toarray()], 1)      # (k, 1 + r)
    X = np.linalg.solve(K, rhs)
    return -X[:, 0], -X[:, 1:], N


def roi_record(img, oracle_t, Vg_mesh, *, damping: float) -> dict:
    """What the proxy needs of one rendered ROI (module notes), as tensors."""
    import torch
    import trimesh

    roi = img.roi
    rows = np.concatenate([roi.free, roi.ring])
    delta0, M, N = linear_step(roi.V, roi.F, roi.free, rows, damping=damping)
    x = roi.V[roi.free]
    q, _, _ = trimesh.proximity.closest_point(Vg_mesh, x)
    d = ((q - x) * N[roi.free]).sum(1)
    from srcurvann.mesh import topology as topo

    area = np.zeros(len(roi.V))
    np.add.at(area, roi.F.ravel(), np.repeat(topo.face_areas(roi.V, roi.F) / 3.0, 3))
    f32 = lambda a: torch.from_numpy(np.ascontiguousarray(a, np.float32))  # noqa: E731
    return {"t": f32(img.t), "hole": torch.from_numpy(img.mask & img.valid),
            "valid": torch.from_numpy(np.asarray(img.valid, bool)), "oracle": f32(oracle_t),
            "uv": f32(img.uv[rows]), "delta0": f32(delta0), "M": f32(M), "d": f32(d),
            "w": f32(area[roi.free]), "V": f32(roi.V), "F": torch.from_numpy(roi.F.astype(np.int64)),
            "free": torch.from_numpy(roi.free.astype(np.int64)),
            "ring": torch.from_numpy(roi.ring.astype(np.int64))}


def collect_mesh(item, *, cfg, coarse_model=None):
    """The ROI records of one perforated mesh ``(perforated, selected, name)`` (the perforate and
    select stages' folders): its fine pass from Liepa's fill; with ``coarse_model`` (a CurvUNet
    model file), the fine pass of the params' coarse-to-fine repair after that model's coarse
    pass (on-policy: the fine pass starts from the carried coarse result, so ``d`` and the
    reference error are the start's, not Liepa's)."""
    import trimesh

    from srcurvann.dataset.perforate import load_case
    from srcurvann.repair.core import repair_mesh
    from srcurvann.repair.run import make_source
    from srcurvann.repair.settings import RepairSettings

    perforated, selected, name = Path(item[0]).resolve(), Path(item[1]).resolve(), item[2]
    c = load_case(perforated.parent, name, perforated=perforated.name, selected=selected)
    s = RepairSettings.from_config(cfg).replace(probe=0, fair_iters=0)
    oracle = make_source("oracle", s.render, gt=(c.Vg, c.Fg, c.record))
    src = rec_src = Recorder(oracle)
    if coarse_model is None:
        s = dataclasses.replace(s, coarse_density=None)
    else:
        if s.coarse_density is None:
            raise ValueError("collect with a coarse model: the params' repair.coarse_density is null")
        src = ByPass(make_source("curvunet", s.render, checkpoint=coarse_model), rec_src)
    repair_mesh(c.V, c.F, src, s)
    gt = trimesh.Trimesh(oracle.Vg, oracle.Fg, process=False)
    out = []
    for img, ot in rec_src.images:
        r = roi_record(img, ot, gt, damping=float(s.damping))
        r["density"] = 0.0
        r["on_policy"] = coarse_model is not None
        r["edges"] = int(sum(len(lp) for lp in img.roi.loops))
        out.append(r)
    return out


def collect_cases(perforated, selected, *, cfg, coarse_model=None, workers: int = 1,
                  scheduler=None, label: str = "", exclude=frozenset()) -> tuple[list, dict]:
    """The ROI records (:func:`collect_mesh`) of every mesh of one perforate output but those
    named in ``exclude``, each named ``label/mesh``; a mesh that fails is reported and skipped.
    Returns ``(records, {"rois", "meshes", "failed"})``."""
    from srcurvann.core.executor import map_items

    perforated, selected = Path(perforated), Path(selected)
    names = sorted(p.stem for p in (perforated / "meshes").glob("*.ply") if p.stem not in exclude)
    items = [(str(perforated), str(selected), n) for n in names]
    res = map_items(collect_mesh, items, names=names, workers=workers, scheduler=scheduler,
                    desc=f"rois {label}".strip(), cfg=cfg,
                    coarse_model=None if coarse_model is None else str(coarse_model))
    recs, failed = [], []
    for n, r in zip(names, res):
        if r.ok:
            for rec in r.value:
                rec["mesh"] = f"{label}/{n}" if label else n
            recs += r.value
        else:
            failed.append(n)
            print(f"rois {label}: {n}: {r.error}", file=sys.stderr)
    return recs, {"rois": len(recs), "meshes": len(names) - len(failed), "failed": failed}


def rois_fingerprint(selected, cfg, coarse_model=None, exclude=frozenset()) -> str:
    """A digest of what the ``rois`` stage's records depend on: the resolved params without
    ``run`` (workers and scheduler do not change a record), every file under ``selected``, the
    coarse model's bytes and the excluded models. A finished unit of an interrupted run is
    reused only under the same digest."""
    from omegaconf import OmegaConf

    from srcurvann.inpaint.train import data_fingerprint, file_digest, fingerprint

    params = {k: v for k, v in OmegaConf.to_container(cfg, resolve=True).items() if k != "run"}
    fp = {"params": params, "selected": data_fingerprint(selected),
          "coarse": None if coarse_model is None else file_digest(coarse_model)}
    if exclude:                       # absent when empty: the recipe's digests stay as they were
        fp["exclude"] = sorted(exclude)
    return fingerprint(fp)


def collect_rois(selected, out, *, cfg, coarse_model=None, workers: int = 1,
                 scheduler=None, exclude=frozenset()) -> dict:
    """The ``rois`` stage: fairing ROIs of the selected meshes for :class:`FairingObjective`.

    For each split ``sp`` in ``train``/``val`` and each seed of ``rois.{sp}_seeds``, the split's
    meshes are perforated with that seed (the ``perforate`` params), each hole repaired fine
    only from Liepa's fill and its ROI recorded (``out/sp/seed-S.pt``); with ``coarse_model``
    (and ``rois.on_policy``), also the fine pass after that model's coarse pass
    (``out/sp/seed-S-onpolicy.pt``). ``out/stats.json`` counts ROIs and meshes per file.

    The stage takes over an hour on 2 cores, so it resumes: each finished file and its counts
    are kept in ``.{out}.resume/`` beside ``out`` under :func:`rois_fingerprint`, and a re-run
    with the same digest copies them instead of collecting again (same bytes: the records are
    serialized in memory, so the file's name does not enter them). The folder is removed when
    ``out`` is in place; a different digest clears it.

    Parameters
    ----------
    selected : path
        The select stage's output (``manifest.csv``, ``meshes/``).
    out : path
        Written as a whole (a staged folder, renamed into place).
    cfg : DictConfig
        The params; ``rois``, ``perforate`` (its ``splits`` is replaced per split), ``repair``.
    coarse_model : path, optional
        A CurvUNet model or ensemble file for the on-policy coarse pass.
    exclude : set of str, optional
        Models whose ROIs are not collected (a cross-validation fold's: the fold's meshes are
        perforated with the rest, so the others' holes are those of the full run, but none of
        their ROIs is recorded).
    """
    import io
    import json
    import shutil
    import tempfile

    import torch
    from omegaconf import OmegaConf

    from srcurvann.core.atomic import staged_dir, write_bytes, write_json, write_text
    from srcurvann.dataset.perforate import perforate_dataset

    selected, out = Path(selected), Path(out)
    resume = out.with_name(f".{out.name}.resume")
    fp = rois_fingerprint(selected, cfg, coarse_model, exclude)
    if (resume / "fingerprint").exists() and (resume / "fingerprint").read_text() != fp:
        shutil.rmtree(resume)
    if not resume.exists():
        resume.mkdir(parents=True)
        write_text(resume / "fingerprint", fp)
    stats = {}
    perf = OmegaConf.to_container(cfg.perforate, resolve=True)
    with staged_dir(out) as stage, tempfile.TemporaryDirectory() as tmp:
        for sp in ("train", "val"):
            (stage / sp).mkdir()
            for seed in cfg.rois[f"{sp}_seeds"]:
                runs = [("", None)]
                if coarse_model is not None and cfg.rois.on_policy:
                    runs.append(("-onpolicy", coarse_model))
                pdir = Path(tmp) / f"{sp}-{seed}" / "perforated"
                for suffix, model in runs:
                    name = f"seed-{seed}{suffix}"
                    kept, counts = resume / sp / f"{name}.pt", resume / sp / f"{name}.json"
                    if not (kept.exists() and counts.exists()):
                        if not pdir.exists():
                            perforate_dataset(selected, pdir, seed=int(seed),
                                              perforate=perf | {"splits": [sp]},
                                              workers=workers, scheduler=scheduler)
                        recs, st = collect_cases(
                            pdir, selected, cfg=cfg, coarse_model=model, workers=workers,
                            scheduler=scheduler, label=f"{sp}-{seed}", exclude=exclude)
                        buf = io.BytesIO()
                        torch.save(recs, buf)
                        write_bytes(kept, buf.getvalue())
                        write_json(counts, st)
                    shutil.copyfile(kept, stage / sp / f"{name}.pt")
                    stats[f"{sp}/{name}"] = json.loads(counts.read_text())
        write_json(stage / "stats.json", stats)
    shutil.rmtree(resume, ignore_errors=True)
    return stats


def decode_rows(tc, uv, *, scale: float):
    """Curvature at the rows from a ``(H, W)`` torch ``t`` image: bilinear at pixel positions
    ``uv`` (column, row; pixel centres at +0.5), as :func:`srcurvann.roi.image.sample_curvature`
    (arctan colormap)."""
    import torch
    import torch.nn.functional as Fn

    Hh, W = tc.shape
    g = torch.stack([2.0 * uv[:, 0] / W - 1.0, 2.0 * uv[:, 1] / Hh - 1.0], 1)[None, None]
    ts = Fn.grid_sample(tc[None, None], g, mode="bilinear", padding_mode="border",
                        align_corners=False)[0, 0, 0]
    eps = 0.5 / 255.0
    return -scale * torch.tan(np.pi * (ts.clamp(eps, 1 - eps) - 0.5))


def target_rows(r, pred_t, *, scale: float):
    """The target curvature at a ROI record's rows from a predicted ``t`` image, composited into
    the hole as the repair does (torch)."""
    import torch

    return decode_rows(torch.where(r["hole"], pred_t, r["t"]), r["uv"], scale=scale)


def offset_error(r, delta):
    """Area-weighted mean ``|delta - d|`` over a ROI record's new vertices (torch or numpy)."""
    w, d = r["w"], r["d"]
    if isinstance(delta, np.ndarray):
        w, d = w.numpy(), d.numpy()
    return (w * abs(delta - d)).sum() / w.sum()


def proxy_error(r, pred_t, *, scale: float):
    """:func:`offset_error` of one ROI after the first linear step to a predicted ``t`` image
    (torch)."""
    return offset_error(r, r["delta0"] + r["M"] @ target_rows(r, pred_t, scale=scale))


def fitted_error(r, pred_t, *, scale: float, cfg):
    """The ROI error after the repair's own nonlinear fairing (its value, as
    :func:`exact_error`), with the gradient of the fit's solution linearized where it ends
    (implicit function theorem: ``d delta = M* d H*``, ``M*`` of :func:`linear_step` at the
    faired positions), so a training loss sees the whole fairing, not its first step (torch)."""
    import torch

    H = target_rows(r, pred_t, scale=scale)
    Vr, delta = fair_rows(r, H.detach().double().numpy(), cfg)
    rows = np.concatenate([r["free"].numpy(), r["ring"].numpy()])
    _, M, _ = linear_step(Vr, r["F"].numpy(), r["free"].numpy(), rows,
                          damping=float(cfg.repair.damping))
    dl = torch.from_numpy(delta).float() + torch.from_numpy(M).float() @ (H - H.detach())
    return offset_error(r, dl)


def fair_rows(r, H, cfg):
    """The repair's nonlinear fairing of one ROI record to target ``H`` at its rows: the faired
    positions and the new vertices' offsets along their normals at Liepa's fill (numpy)."""
    from srcurvann.repair.deform import _operators, fair_to_curvature

    V, F = r["V"].numpy().astype(np.float64), r["F"].numpy()
    free, ring = r["free"].numpy(), r["ring"].numpy()
    Vr = fair_to_curvature(V, F, free, np.concatenate([free, ring]), H,
                           iters=int(cfg.repair.fair_iters), damping=float(cfg.repair.damping),
                           normal_only=True, accept=bool(cfg.repair.fair_accept))
    N = _operators(V, F)[2][free]
    return Vr, ((Vr[free] - V[free]) * N).sum(1)


def liepa_error(r):
    """:func:`offset_error` of Liepa's fill itself (no offset)."""
    return float(offset_error(r, 0.0 * r["d"]))


def exact_error(r, pred_t, *, scale: float, cfg) -> float:
    """The same ROI error after the repair's own nonlinear fairing with that target (numpy)."""
    import torch

    with torch.no_grad():
        H = target_rows(r, torch.as_tensor(pred_t, dtype=torch.float32), scale=scale)
    _, delta = fair_rows(r, H.double().numpy(), cfg)
    return float(offset_error(r, delta))


def load_net(path):
    """``(G, checkpoint dict)`` of a model file (one network)."""
    import torch

    from srcurvann.inpaint.modelfile import load_state, read
    from srcurvann.inpaint.nets import build

    ck = read(path)
    G, _, _, _ = build(ck["arch"], ck.get("generator"))
    load_state(G, ck["state_dict"], path, "generator")
    return G, ck


def predict(G, recs, batch: int = 16):
    """The network's ``t`` predictions for a list of ROI records (torch, grad enabled)."""
    import torch

    from srcurvann.inpaint.nets import generator_input

    x = torch.stack([r["t"] for r in recs])[:, None]
    m = torch.stack([r["hole"] for r in recs])[:, None].float()
    v = torch.stack([r["valid"] for r in recs])[:, None].float()
    return G(generator_input("scalar", x, m, v)).float().clamp(0, 1)[:, 0]


def per_mesh(recs, errs):
    """Per mesh: (summed proxy error, summed Liepa error), holes pooled by their area."""
    out = {}
    for r, e in zip(recs, errs):
        a = float(r["w"].sum())
        s = out.setdefault(r["mesh"], [0.0, 0.0])
        s[0] += e * a
        s[1] += liepa_error(r) * a
    return out


def summary(pm) -> str:
    q = np.array([e / max(l, 1e-30) for e, l in pm.values()])
    return (f"{np.median(q):.3f}, {(q < 1).sum()}/{len(q)}, worst {q.max():.3f}, "
            f"gmean {np.exp(np.log(q).mean()):.3f}")


def cmd_collect(args):
    import torch

    from srcurvann.core.atomic import atomic_path
    from srcurvann.core.config import load_params

    cfg = load_params(args.params, [])
    t0, recs = time.time(), []
    for d in args.data:
        recs += collect_cases(Path(d) / "perforated", Path(d) / "selected", cfg=cfg,
                              coarse_model=args.coarse_model, workers=args.workers,
                              label=Path(d).name)[0]
    with atomic_path(args.out) as tmp:
        torch.save(recs, tmp)
    ks = [len(r["d"]) for r in recs]
    print(f"{len(recs)} ROIs from {len(args.data)} folders in {time.time() - t0:.0f} s; new "
          f"vertices median {np.median(ks) if ks else 0:.0f}, max {max(ks, default=0)}")


def label(path) -> str:
    """A short unique name of a model file: its stem, with its run folder for a snapshot."""
    p = Path(path)
    return f"{p.parents[1].name}/{p.stem}" if p.parent.name == "snapshots" else p.stem


def cmd_score(args):
    import torch

    from srcurvann.core.config import load_params

    cfg = load_params(args.params, [])
    scale = float(cfg.curvature.scale)
    recs = torch.load(args.rois, weights_only=True)
    sources = {"identity": [r["t"] for r in recs], "oracle": [r["oracle"] for r in recs]}
    with torch.no_grad():
        for m in args.models:
            G, _ = load_net(m)
            G.eval()
            sources[label(m)] = [p for i in range(0, len(recs), 16)
                                     for p in predict(G, recs[i:i + 16])]
    print(f"{len(recs)} ROIs, {len({r['mesh'] for r in recs})} meshes; per source: median "
          f"per-mesh ratio to Liepa, better, worst, geometric mean")
    for name, preds in sources.items():
        e = [float(proxy_error(r, p, scale=scale)) for r, p in zip(recs, preds)]
        line = f"  {name:<24} linear: {summary(per_mesh(recs, e))}"
        if args.exact:
            ex = [exact_error(r, p.numpy(), scale=scale, cfg=cfg) for r, p in zip(recs, preds)]
            line += f" | exact: {summary(per_mesh(recs, ex))}"
        print(line, flush=True)
        if args.per_mesh:
            pm = per_mesh(recs, ex if args.exact else e)
            print("    " + " ".join(f"{m}={a / b:.3f}" for m, (a, b) in sorted(pm.items())
                                    if any(k in m for k in args.per_mesh)))


class FairingObjective:
    """The fitted fairing loss as a training objective (:class:`srcurvann.inpaint.train.Objective`):
    per ROI, ``log((e + eps) / (e_liepa + eps))`` with ``e`` the error after the repair's fairing
    (``mode: fitted``, :func:`fitted_error`) or after its first linear step (``linear``), a log
    ratio above 0 (worse than the start) weighted ``1 + asym``, plus ``l1`` times the hole-pixel
    L1 to the oracle's image on Liepa-start ROIs.

    Data: the ROI files of the ``rois`` stage, ``root/train/*.pt`` and ``root/val/*.pt``
    (:func:`collect_rois`), the training ROIs filtered to more than ``min_edges`` boundary edges
    and at most ``max_new`` new vertices (the fit is dense in the new vertices). Validation: the
    per-mesh ratio of the exact fairing error to Liepa's over the val ROIs (median, geometric
    mean, worst), and the hole L1 to the oracle (``val_l1_hole``).

    Parameters
    ----------
    root : path
        The ``rois`` stage's output folder.
    cfg : DictConfig
        The params (``train.fairing`` and, for the fairing itself, ``repair`` and ``curvature``).
    seed : int
        Batches are drawn from ``default_rng([seed, step])``.
    """

    name = "fairing"

    def __init__(self, root, cfg, seed: int):
        import torch

        f = cfg.train.fairing
        self.root, self.cfg, self.seed = Path(root), cfg, int(seed)
        self.scale = float(cfg.curvature.scale)
        self.mode, self.l1, self.eps = str(f.mode), float(f.l1), float(f.eps)
        self.asym, self.clip = float(f.asym), float(f.clip)
        if self.mode not in ("fitted", "linear"):
            raise ValueError(f"train.fairing.mode: '{self.mode}' (expected fitted or linear)")
        self.files = {sp: sorted((self.root / sp).glob("*.pt")) for sp in ("train", "val")}
        if not self.files["train"]:
            raise FileNotFoundError(f"{self.root}/train: no ROI files (run the rois stage)")
        load = lambda sp: [r for p in self.files[sp] for r in torch.load(p, weights_only=True)]  # noqa: E731
        self.train = [r for r in load("train")
                      if r["edges"] > int(f.min_edges) and len(r["d"]) <= int(f.max_new)]
        self.val = load("val")
        if not self.train:
            raise ValueError(f"{self.root}/train: no ROI of more than {f.min_edges} edges and at "
                             f"most {f.max_new} new vertices")

    def fingerprint(self) -> str:
        from srcurvann.inpaint.train import data_fingerprint

        return data_fingerprint(self.root)

    def batch(self, step: int, size: int):
        rng = np.random.default_rng([self.seed, int(step)])
        idx = rng.choice(len(self.train), min(size, len(self.train)), replace=False)
        return [self.train[i] for i in idx]

    def loss(self, G, batch):
        import torch

        pred = predict(G, batch)
        terms = []
        for r, p in zip(batch, pred):
            e = (fitted_error(r, p, scale=self.scale, cfg=self.cfg) if self.mode == "fitted"
                 else proxy_error(r, p, scale=self.scale))
            lr = torch.log((e + self.eps) / (liepa_error(r) + self.eps))
            if torch.isfinite(lr):                 # (a fit that broke teaches nothing)
                terms.append(lr + self.asym * torch.relu(lr))
        geo = torch.stack(terms).mean() if terms else torch.zeros((), requires_grad=True)
        l1 = hole_l1(batch, pred)
        return geo + self.l1 * l1, {"log_ratio": float(geo.item()), "l1": float(l1.item()),
                                    "dropped": len(batch) - len(terms)}

    def validate(self, G) -> dict:
        import torch

        if not self.val:
            return {}
        G.eval()
        errs, preds = [], []
        with torch.no_grad():
            for i in range(0, len(self.val), 16):
                chunk = self.val[i:i + 16]
                p = predict(G, chunk)
                preds.append(p)
                errs += [exact_error(r, q, scale=self.scale, cfg=self.cfg) for r, q in zip(chunk, p)]
        q = np.array([e / max(l, 1e-30) for e, l in per_mesh(self.val, errs).values()])
        return {"val_fairing_median": float(np.median(q)),
                "val_fairing_gmean": float(np.exp(np.log(np.maximum(q, 1e-12)).mean())),
                "val_fairing_worst": float(q.max()),
                "val_l1_hole": float(hole_l1(self.val, torch.cat(preds)).item())}


def hole_l1(recs, pred):
    """Mean hole-pixel L1 of ``pred`` (``(n, H, W)``) to the oracle's images, over the ROIs of
    fine-density fills (every ROI :func:`collect_mesh` records)."""
    import torch

    fine = torch.tensor([not r.get("density") for r in recs])
    hole = torch.stack([r["hole"] for r in recs]) & fine[:, None, None]
    orc = torch.stack([r["oracle"] for r in recs])
    return ((pred - orc).abs() * hole).sum() / hole.sum().clamp(min=1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", type=Path, default=Path("params.yaml"))
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("collect")
    c.add_argument("--data", type=Path, nargs="+", required=True)
    c.add_argument("--out", type=Path, required=True)
    c.add_argument("--workers", type=int, default=2)
    c.add_argument("--coarse-model", type=Path, default=None,
                   help="record the fine pass after this CurvUNet file's coarse pass (on-policy)")
    s = sub.add_parser("score")
    s.add_argument("--rois", type=Path, required=True)
    s.add_argument("--models", nargs="*", default=[])
    s.add_argument("--exact", action="store_true")
    s.add_argument("--per-mesh", nargs="*", default=[], help="print the meshes naming these")
    args = ap.parse_args()
    {"collect": cmd_collect, "score": cmd_score}[args.cmd](args)


if __name__ == "__main__":
    main()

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

    python -m srcurvann.prior.fairing collect --data /tmp/real/val [...] --out VAL.pt \
        [--coarse-model CURVUNET.pt]
    python -m srcurvann.prior.fairing score --rois VAL.pt --models PRIOR.pt S1.pt [--exact]
    python -m srcurvann.prior.fairing train --rois TRAIN.pt --val VAL.pt --init PRIOR.pt \
        --out DIR --steps 600 --lr 5e-5 --l1 0.5 --clip 1.0 --cosine [--loss fitted|linear]

``collect`` repairs each perforated mesh fine only with the params' settings and records each
hole's ROI as the repair renders it (the network's input), the oracle's image, the linear
operator and ``d``. With ``--coarse-model FILE`` it runs the params' coarse-to-fine repair
instead, that file's model on the coarse pass, and records the fine pass as the network sees
it there (on-policy; the start, and so ``d`` and the reference error, are the carried coarse
result's rather than Liepa's). ``score`` prints, per source, the per-mesh proxy ratio to Liepa (each
mesh's holes pooled by their summed error, as the benchmark pools them): median, better,
worst, geometric mean, and with ``--exact`` the same for the repair's own nonlinear fairing
run on each ROI with that target (the check of the linearization). ``train`` fine-tunes one
model file (a large-hole member) on ``log((e + eps) / (e_liepa + eps))`` per ROI, ``e`` the
error after the fairing (``--loss fitted``, the default: :func:`fitted_error`) or after its
first linear step (``linear``), a log ratio above 0 (worse than Liepa) weighted ``1 + --asym``,
plus ``--l1`` times the hole-pixel L1 to the oracle's image, and writes ``DIR/step-N.pt`` snapshots (model
files). Use train-real's train split for ``train`` and its val split to choose, never dev.
"""
from __future__ import annotations

import argparse
import dataclasses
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


def collect_mesh(item, *, params, coarse_model=None):
    """The ROI records of one perforated mesh ``(data, name)``: its fine pass from Liepa's fill;
    with ``coarse_model`` (a CurvUNet model file), the fine pass of the params' coarse-to-fine
    repair after that model's coarse pass (on-policy: the fine pass starts from the carried coarse
    result, so ``d`` and the reference error are the start's, not Liepa's)."""
    import trimesh

    from srcurvann.core.config import load_params
    from srcurvann.dataset.perforate import load_case
    from srcurvann.repair.core import repair_mesh
    from srcurvann.repair.run import make_source
    from srcurvann.repair.settings import RepairSettings

    data, name = Path(item[0]), item[1]
    cfg = load_params(params, [])
    c = load_case(data, name)
    s = RepairSettings.from_config(cfg).replace(probe=0, fair_iters=0)
    oracle = make_source("oracle", s.render, gt=(c.Vg, c.Fg, c.record))
    src = rec_src = Recorder(oracle)
    if coarse_model is None:
        s = dataclasses.replace(s, coarse_density=None)
    else:
        if s.coarse_density is None:
            raise ValueError("collect --coarse-model: the params' repair.coarse_density is null")
        src = ByPass(make_source("curvunet", s.render, checkpoint=coarse_model), rec_src)
    repair_mesh(c.V, c.F, src, s)
    gt = trimesh.Trimesh(oracle.Vg, oracle.Fg, process=False)
    out = []
    for img, ot in rec_src.images:
        r = roi_record(img, ot, gt, damping=float(s.damping))
        r["mesh"] = f"{data.name}/{name}"
        r["density"] = 0.0
        r["on_policy"] = coarse_model is not None
        r["edges"] = int(sum(len(lp) for lp in img.roi.loops))
        out.append(r)
    return out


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
    from srcurvann.core.executor import map_items

    from srcurvann.dataset.perforate import case_names

    items = [(str(d), n) for d in args.data for n in case_names(d)][:args.limit]
    t0 = time.time()
    res = map_items(collect_mesh, items, names=[f"{d}/{n}" for d, n in items],
                    workers=args.workers, desc="collect", params=str(args.params),
                    coarse_model=None if args.coarse_model is None else str(args.coarse_model))
    recs = []
    for (d, n), r in zip(items, res):
        if r.ok:
            recs += r.value
        else:
            print(f"FAILED {d}/{n}: {r.error}")
    with atomic_path(args.out) as tmp:
        torch.save(recs, tmp)
    ks = [len(r["d"]) for r in recs]
    print(f"{len(recs)} ROIs from {len(items)} meshes in {time.time() - t0:.0f} s; new vertices "
          f"median {np.median(ks):.0f}, max {max(ks)}")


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


def cmd_train(args):
    import torch

    from srcurvann.core.atomic import atomic_path
    from srcurvann.core.config import load_params

    cfg = load_params(args.params, [])
    scale = float(cfg.curvature.scale)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    recs = [r for f in args.rois for r in torch.load(f, weights_only=True)
            if r["edges"] > args.min_edges and len(r["d"]) <= args.max_new]
    print(f"{len(recs)} training ROIs of more than {args.min_edges} boundary edges and at most "
          f"{args.max_new} new vertices", flush=True)
    vals = [(Path(f).stem, torch.load(f, weights_only=True)) for f in args.val]
    G, ck = load_net(args.init)
    opt = torch.optim.Adam(G.parameters(), lr=args.lr)
    decay = (lambda k: 0.5 * (1 + np.cos(np.pi * k / args.steps))) if args.cosine else (lambda k: 1.0)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, decay)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    def val_score():
        G.eval()
        parts = []
        with torch.no_grad():
            for name, val in vals:
                e = [exact_error(r, p, scale=scale, cfg=cfg) for i in range(0, len(val), 16)
                     for r, p in zip(val[i:i + 16], predict(G, val[i:i + 16]))]
                parts.append(f"{name} {summary(per_mesh(val, e))}")
        G.train()
        return "; ".join(parts)

    if vals:
        print(f"step 0: val {val_score()}", flush=True)
    t0 = time.time()
    for step in range(1, args.steps + 1):
        batch = [recs[i] for i in rng.choice(len(recs), args.batch, replace=False)]
        G.train()
        pred = predict(G, batch)
        terms = []
        for r, p in zip(batch, pred):
            e = (fitted_error(r, p, scale=scale, cfg=cfg) if args.loss == "fitted"
                 else proxy_error(r, p, scale=scale))
            lr = torch.log((e + args.eps) / (liepa_error(r) + args.eps))
            terms.append(lr + args.asym * torch.relu(lr))
        geo = torch.stack(terms).mean()
        fine = torch.tensor([not r.get("density") for r in batch])[:, None, None]
        hole = torch.stack([r["hole"] for r in batch]) & fine     # L1 on fine-density ROIs only
        orc = torch.stack([r["oracle"] for r in batch])
        l1 = ((pred - orc).abs() * hole).sum() / hole.sum().clamp(min=1)
        loss = geo + args.l1 * l1
        opt.zero_grad()
        loss.backward()
        gnorm = float(torch.nn.utils.clip_grad_norm_(G.parameters(), args.clip))
        opt.step()
        sched.step()
        if step % 10 == 0 or step == 1:
            print(f"step {step}: log-ratio {geo.item():+.4f}, L1 {l1.item():.4f}, grad {gnorm:.3g}, "
                  f"{step * args.batch / (time.time() - t0):.1f} images/s", flush=True)
        if step % args.snapshot_every == 0 or step == args.steps:
            with atomic_path(out / f"step-{step:06d}.pt") as tmp:
                torch.save({**ck, "state_dict": G.state_dict()}, tmp)
            if vals:
                print(f"step {step}: val {val_score()}", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", type=Path, default=Path("params.yaml"))
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("collect")
    c.add_argument("--data", type=Path, nargs="+", required=True)
    c.add_argument("--out", type=Path, required=True)
    c.add_argument("--workers", type=int, default=2)
    c.add_argument("--limit", type=int, default=None)
    c.add_argument("--coarse-model", type=Path, default=None,
                   help="record the fine pass after this CurvUNet file's coarse pass (on-policy)")
    s = sub.add_parser("score")
    s.add_argument("--rois", type=Path, required=True)
    s.add_argument("--models", nargs="*", default=[])
    s.add_argument("--exact", action="store_true")
    s.add_argument("--per-mesh", nargs="*", default=[], help="print the meshes naming these")
    t = sub.add_parser("train")
    t.add_argument("--rois", type=Path, nargs="+", required=True)
    t.add_argument("--val", type=Path, nargs="*", default=[])
    t.add_argument("--init", type=Path, required=True)
    t.add_argument("--out", type=Path, required=True)
    t.add_argument("--steps", type=int, default=400)
    t.add_argument("--batch", type=int, default=16)
    t.add_argument("--lr", type=float, default=1e-4)
    t.add_argument("--l1", type=float, default=2.0)
    t.add_argument("--eps", type=float, default=2e-5)
    t.add_argument("--min-edges", type=int, default=30, help="train on holes above this many edges")
    t.add_argument("--max-new", type=int, default=1000,
                   help="train on holes of at most this many new vertices (the fit is dense)")
    t.add_argument("--loss", choices=["fitted", "linear"], default="fitted",
                   help="fitted: the fairing's result, gradient at its end; linear: its first step")
    t.add_argument("--clip", type=float, default=1.0, help="gradient norm clip")
    t.add_argument("--asym", type=float, default=0.0,
                   help="a ROI worse than Liepa's costs (1 + this) times its log ratio")
    t.add_argument("--cosine", action="store_true", help="cosine decay of the lr to 0")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--snapshot-every", type=int, default=100)
    args = ap.parse_args()
    {"collect": cmd_collect, "score": cmd_score, "train": cmd_train}[args.cmd](args)


if __name__ == "__main__":
    main()

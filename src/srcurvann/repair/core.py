"""SR-CurvANN repair of one mesh (the paper's "Mesh repair"): coarse fill, then per hole a
curvature image, its inpainting and a deformation of the new vertices.

1. Normalize (bounding-box center and diagonal, as the training meshes were), find the boundary
   loops once, choose the holes to fill (:mod:`srcurvann.roi.holes`: size limits, the open border
   of a scan) and Liepa-fill them (:func:`srcurvann.roi.fill.liepa_fill`, each on its
   neighbourhood).
2. Optionally, self-adaptation (:mod:`srcurvann.repair.adapt`: the prior fine-tuned on probes of
   the mesh's own surface), then the probe gate (:mod:`srcurvann.repair.gate`) decides whether the mesh's holes get
   the source, a scaled source, or keep Liepa's fill.
3. Per hole, its context (:mod:`srcurvann.roi.context`) and its repair on it
   (:func:`srcurvann.repair.hole.repair_hole`: coarse to fine when ``coarse_density`` is set,
   for a curvature source; an offset source, whose network predicts the truth's offset from
   Liepa's fine fill, takes one fine pass whatever ``coarse_density`` says: a coarse pass
   would move the fill by the offset twice).
4. A fill that crosses the surface or itself gets Liepa's positions back, then the
   triangulation alone, then rounds of removing what it crosses and filling again, as MeshFix
   does (:func:`srcurvann.repair.resolve.resolve_crossings`); the output is checked once
   (manifold, oriented, closed but for the holes left open: ``RepairResult.checks``), where
   it changed (:func:`srcurvann.repair.validate.output_checks_local`).
5. Coordinates go back to the input frame, and the original vertices are copied from the input
   exactly, so they never move.

Holes are repaired independently: each one's context holds the other holes' coarse fills as they
are, so the result does not depend on the order of the holes. Everything inside the loop over
holes is local to the hole. A hole that cannot be handled (the ROI is no disk even with one ring,
the loop is not simple, it has more than ``max_hole_fraction`` of the mesh's vertices on its
boundary, fewer than ``min_new_vertices`` new vertices, all its surrounding faces within
``flat_angle`` degrees of one plane) keeps its coarse fill and is reported in
``warnings``; a hole left open on purpose, or whose fill ran over its time limit, is in ``skipped``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from srcurvann.core.executor import map_items
from srcurvann.inpaint.views import DihedralViews
from srcurvann.mesh import topology as topo
from srcurvann.mesh.normalize import normalize
from srcurvann.repair.adapt import adapt_source
from srcurvann.repair.gate import probe_gain
from srcurvann.repair.hole import repair_hole_task
from srcurvann.repair.resolve import resolve_crossings
from srcurvann.repair.settings import RepairSettings
from srcurvann.repair.validate import output_checks_local
from srcurvann.roi.context import hole_context, hole_flat_angle, hole_record, why_keep_coarse
from srcurvann.roi.fill import liepa_fill
from srcurvann.roi.holes import hole_table, select_holes
from srcurvann.roi.source import (Confident, ImageInpainting, LearnedOffset, RangeClipped, Scaled,
                                 check_render)


@dataclass
class RepairResult:
    """What :func:`repair_mesh` returns, in the input's frame."""
    V: np.ndarray              # (n',3): V[:n_original] equals the input exactly
    F: np.ndarray              # (m',3)
    n_original: int
    holes: list                # per filled hole: its record (see repair_mesh)
    warnings: list
    seconds: dict
    skipped: list = field(default_factory=list)     # holes left open: loop_index, edges, reason
    table: list = field(default_factory=list)       # every hole's size (roi.holes.hole_table)
    probe: dict | None = None                       # the probe gate's record (gate.probe_gain)
    checks: dict = field(default_factory=dict)      # validate.output_checks of the result
    m_kept: int = 0                # F[:m_kept] are input faces, the rest new
    filled: np.ndarray | None = None   # (m',) bool, the fills' faces (the new faces but the
    #                                    pieces of input faces that a join of parts cut)
    joined: dict = field(default_factory=dict)      # parts joined, input faces replaced
    removed_faces: int = 0         # input faces removed to resolve crossing fills
    removed_area: float = 0.0      # their area, in the input's units
    loops: list = field(default_factory=list)       # the input's boundary loops (vertex ids)


def with_views(source, views: int | None):
    """``source`` with its network's output averaged over ``views`` dihedral views of each image
    (:class:`~srcurvann.inpaint.views.DihedralViews`) when it wraps a scalar inpainter: a
    curvature completion, or an offset source's offsets (:class:`LearnedOffset`). ``views``
    None takes the number the network's model file asks for (``default_views``, recorded by
    :func:`~srcurvann.inpaint.modelfile.pack`: the views it was cross-validated with), 1 when
    it records none. Any other source, or 1 view, is returned as it is."""
    inner = getattr(source, "inpainter", None)
    if views is None:
        views = int(getattr(inner, "default_views", 1) or 1)
    if views == 1 or inner is None or not inner.scalar or inner.name == "identity":
        return source
    if isinstance(source, LearnedOffset):
        return LearnedOffset(DihedralViews(inner, views), source.settings)
    if getattr(source, "field", "curvature") != "curvature":
        return source
    return ImageInpainting(DihedralViews(inner, views))


def repair_mesh(V, F, source=None, settings: RepairSettings | None = None, *,
                progress: bool = False, loops=None, images: bool = False,
                touching=None) -> RepairResult:
    """Repair the holes of ``(V, F)`` (module notes).

    Parameters
    ----------
    V : (n,3) float array
    F : (m,3) int array, manifold and consistently oriented (holes allowed)
    source : ImageSource or None
        :class:`srcurvann.roi.source.ImageSource`; None gives Liepa's fill only.
    settings : RepairSettings, optional
        Default: :meth:`RepairSettings.defaults`, the package's ``params.yaml``. Its render
        settings must be the source's model's (:func:`srcurvann.roi.source.check_render`).
    progress : bool
        A progress bar over the holes (stderr, terminals only).
    loops : list of arrays, optional
        ``topology.boundary_loops(F)``, when the caller has them (the cleaning does).
    touching : (n,) bool array, optional
        Repair only the holes whose boundary touches a True vertex; the others stay open
        (:func:`srcurvann.roi.holes.select_holes`).
    images : bool
        Keep each deformed hole's curvature images in its record (``images``: per pass,
        :func:`srcurvann.repair.hole.roi_pictures`), for a report.

    Raises
    ------
    ValueError
        The settings render otherwise than the source's model was trained on.

    Returns
    -------
    RepairResult
        ``holes`` has one record per filled hole (``hole``, ``loop_index``, ``edges``,
        ``new_vertices``, ``new_faces``, ``deformed`` and, when not deformed, ``reason``),
        ``skipped`` every hole left open and why, ``table`` every hole's size, ``probe`` the
        probe gate's record when it ran.
    """
    s = settings if settings is not None else RepairSettings.defaults()
    if source is not None:
        check_render(source, s.render)
    V0 = np.asarray(V, dtype=np.float64)
    F0 = np.asarray(F, dtype=np.int64)
    t0 = time.perf_counter()
    Vn, center, scale = normalize(V0)
    if source is not None:
        source.set_frame(center, scale)
    loops = topo.boundary_loops(F0) if loops is None else loops
    table = hole_table(V0, loops)
    chosen, skip = select_holes(table, max_edges=s.max_hole_edges,
                                max_diameter=s.max_hole_diameter, keep_border=s.keep_border,
                                touching=None if touching is None else np.asarray(touching, bool),
                                loops=loops)
    fkw = dict(loops=loops, time_limit_s=s.fill_time_limit_s)
    fill = liepa_fill(Vn, F0, holes=chosen, skip_reasons=skip, **fkw)
    t_fill = time.perf_counter() - t0
    warnings = list(fill.warnings)
    n = len(V0)
    Vc = fill.V.copy()
    report = [hole_record(hi, h) for hi, h in enumerate(fill.holes)]
    if images:
        for rec in report:
            rec["images"] = {}
    probed = None
    hole_secs = {}                                      # per deformed hole: its seconds
    if source is not None and fill.holes:
        vf = topo.vertex_faces(fill.F, len(fill.V))
        eligible = [h for h in fill.holes
                    if why_keep_coarse(h, n, s.max_hole_fraction, s.min_new_vertices) is None]
        offsets = getattr(source, "field", "curvature") == "offset"
        unused = [k for k, on in (("adapt", s.adapt > 0), ("probe", s.probe > 0),
                                  ("clip", s.clip is not None)) if on]
        if offsets and unused:                      # say so rather than ignore them silently
            warnings.append(f"repair.{', repair.'.join(unused)}: not applied: "
                            f"{source.name} predicts offsets, and these fine-tune, judge or "
                            f"clip curvature images")
        if s.adapt > 0 and source.probe_ok:
            source, adapted = adapt_source(fill, vf, eligible, source, s)
            if adapted is not None:
                warnings.append(f"adapt: {adapted['steps']} steps on {adapted['pairs']} pairs "
                                f"from the mesh's own surface ({adapted['seconds']:.1f} s)")
        source = with_views(source, s.views)
        if (s.confidence > 0 or s.confidence_gate > 0) and (source.probe_ok or offsets):
            source = Confident(source, s.confidence, s.confidence_gate)
        if s.clip is not None and source.probe_ok:
            source = RangeClipped(source, s.clip)
        if s.gain != 1.0 and (source.probe_ok or offsets):
            source = Scaled(source, s.gain)         # after the clip: gain 0 is the identity
        src = source
        if s.probe > 0 and source.probe_ok:
            probed = probe_gain(fill, vf, eligible, source, s)
            if probed["gain"] is None:
                src = None
                warnings.append(f"probe gate: Liepa's fill for every hole (probe ratios "
                                f"{probed['ratios']})")
            elif probed["gain"] != 1.0:
                src = Scaled(source, probed["gain"])
                warnings.append(f"probe gate: gain {probed['gain']:g} (probe ratios "
                                f"{probed['ratios']})")
        coarse, vfc = None, None
        if s.coarse_density is not None and src is not None and not offsets:   # (module notes)
            coarse = liepa_fill(Vn, F0, density=s.coarse_density,
                                holes=[h["loop_index"] for h in fill.holes], **fkw)
            vfc = topo.vertex_faces(coarse.F, len(coarse.V))
            by_loop = {h["loop_index"]: h for h in coarse.holes}
        tasks = []                                      # (hole, fine context, coarse context)
        for hi, hole in enumerate(fill.holes):
            rec = report[hi]
            why = why_keep_coarse(hole, n, s.max_hole_fraction, s.min_new_vertices)
            if why is None and src is None:             # (one warning for the mesh, above)
                rec["reason"] = "the probe gate keeps Liepa's fill"
                continue
            if why is None and s.flat_angle > 0:
                angle = hole_flat_angle(fill.V, fill.F, vf, hole["loops"][0], fill.m_original)
                if angle <= s.flat_angle:
                    why = (f"flat: the faces around it are within {angle:.1f} degrees of one "
                           f"plane (repair.flat_angle={s.flat_angle:g}), which Liepa's fill is")
            if why is not None:
                rec["reason"] = why
                warnings.append(f"hole {hi}: coarse fill only: {why}")
                continue
            ctx = hole_context(fill, fill.V, hole, vf, s.rings)
            cctx = None
            if coarse is not None and hole["loop_index"] in by_loop:
                ch = by_loop[hole["loop_index"]]
                if why_keep_coarse(ch, n, s.max_hole_fraction) is None:
                    cctx = hole_context(coarse, coarse.V, ch, vfc, s.rings)
            tasks.append((hi, ctx, cctx))
        done = map_items(repair_hole_task, [(c, cc, report[hi]) for hi, c, cc in tasks],
                         names=[f"hole {hi}" for hi, _, _ in tasks],
                         workers=hole_workers(s.hole_workers, len(tasks)), shared=(src, s),
                         desc="holes", show_progress=progress)
        for (hi, ctx, _), r in zip(tasks, done):
            if not r.ok:
                raise RuntimeError(f"hole {hi}: {r.error}")
            pos, report[hi], hole_secs[hi] = r.value
            if pos is not None:
                Vc[ctx.vid[ctx.free]] = pos
            if not report[hi]["deformed"]:
                warnings.append(f"hole {hi}: coarse fill only: "
                                f"{report[hi].get('reason', '?')}")
    res = resolve_crossings(Vc, fill.F, fill.n_original, fill.m_original, fill.holes, report,
                            warnings,
                            fill_positions=fill.V, protected=_open_vertices(fill),
                            skipped=fill.skipped, rounds=s.resolve_rounds, ring=s.resolve_ring,
                            max_share=s.resolve_max_share, join=s.join_parts,
                            join_max_faces=s.join_max_faces,
                            sheet_thickness=s.sheet_thickness,
                            time_limit_s=s.fill_time_limit_s)
    Vc, Fout, skipped = res.V, res.F, res.skipped
    out = Vc / scale + center
    out[:n] = V0                                  # the original vertices, exactly
    checks = output_checks_local(Fout, len(out), res.m_kept, res.changed, loops,
                                 open_loops=len(skipped))
    return RepairResult(out, Fout, n, report, warnings,
                        {"fill": t_fill, "total": time.perf_counter() - t0,
                         "holes": hole_secs}, loops=loops,
                        skipped=skipped, table=table, probe=probed, checks=checks,
                        m_kept=res.m_kept, filled=res.filled, joined=res.joined,
                        removed_faces=res.removed_faces,
                        removed_area=res.removed_area / scale ** 2)


PARALLEL_HOLES = 64        # holes from which a mesh's per-hole work goes to several processes


def hole_workers(setting: int, holes: int) -> int:
    """Processes for a mesh's per-hole work: ``setting`` when positive; 0 (auto) gives every
    core (up to 4) to a mesh of at least ``PARALLEL_HOLES`` holes repaired in a main process,
    and 1 otherwise: a mesh repaired inside a pool worker (a folder over ``run.workers``, a
    Dask worker) keeps to its process, so pools never nest."""
    import multiprocessing as mp
    import os

    if setting > 0:
        return setting
    if holes < PARALLEL_HOLES or mp.parent_process() is not None:
        return 1
    return max(1, min(os.cpu_count() or 1, 4))


def _open_vertices(fill):
    """The vertices of the loops left open on purpose (no removal may reach them)."""
    ids = [np.asarray(fill.loops[s["loop_index"]], np.int64) for s in fill.skipped]
    return np.concatenate(ids) if ids else np.zeros(0, np.int64)

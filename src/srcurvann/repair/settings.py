"""The one settings object of a repair: :class:`RepairSettings`, built from ``params.yaml``.

Every field is named as its ``repair.*`` key (the render settings come from ``patches`` and
``curvature``, the values the training images were made with), and there are no defaults here:
:meth:`RepairSettings.defaults` reads the package's bundled params, so a library call, the
command line and ``dvc repro`` run the same algorithm. The CLI flags and the
:func:`srcurvann.repair` keywords are the same names (``--max-hole-edges`` is
``max_hole_edges``), applied with :meth:`RepairSettings.replace`.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from srcurvann.inpaint.base import VIEWS
from srcurvann.roi.image import TARGETS, RenderSettings

JOIN_MODES = ("parts", "all", "none")     # repair.join_parts (srcurvann.repair.resolve)

DEFORMS = ("fairing", "paper")
POOLS = ("total", "median")
FALLBACKS = ("identity", "liepa", "probed")
CLEAN_KEYS = ("strict", "min_component_faces")      # repair.* keys that go to CleanSettings


@dataclass(frozen=True)
class CleanSettings:
    """How a mesh is made repairable: ``select.{repair_winding, merge_tolerance,
    min_face_area}`` and ``repair.{strict, min_component_faces}``. By default what a manifold,
    oriented surface cannot keep becomes part of a hole (:mod:`srcurvann.repair.defects`);
    ``strict`` refuses such a mesh instead, as ``select`` does
    (:func:`srcurvann.dataset.clean.clean_for_repair`)."""
    repair_winding: bool
    merge_tolerance: float
    min_face_area: float
    strict: bool = False
    min_component_faces: int = 0

    @classmethod
    def from_config(cls, cfg) -> "CleanSettings":
        s, r = cfg.select, cfg.repair
        return cls(repair_winding=bool(s.repair_winding), merge_tolerance=float(s.merge_tolerance),
                   min_face_area=float(s.min_face_area), strict=bool(r.strict),
                   min_component_faces=int(r.min_component_faces))


@dataclass(frozen=True)
class RepairSettings:
    """Frozen settings of :func:`srcurvann.repair.core.repair_mesh`; see ``params.yaml``'s
    ``repair:`` section for each key's meaning. Checked on construction: a bad value is a
    ``ValueError`` naming its key."""
    render: RenderSettings
    clean: CleanSettings
    deform: str
    context: float
    max_rings: int
    color_threshold: float
    max_iters: int
    step: float
    fair_iters: int
    coarse_fair_iters: int | None
    fair_accept: bool
    damping: float
    normal_only: bool
    band_smooth_iters: int
    coarse_density: float | None
    target: str
    max_hole_fraction: float
    max_hole_edges: int | None
    max_hole_diameter: float | None
    keep_border: bool
    fill_time_limit_s: float
    resolve_rounds: int
    resolve_ring: int
    resolve_max_share: float
    join_parts: str
    join_max_faces: int
    sheet_thickness: float
    hole_workers: int
    min_new_vertices: int
    flat_angle: float
    probe: int
    probe_gains: tuple
    probe_threshold: float
    probe_distance: float
    probe_holes: int
    probe_match: float
    probe_pool: str
    probe_fallback: str
    probe_margin: float
    adapt: int
    adapt_lr: float
    adapt_probes: int
    adapt_batch: int
    views: int | None               # None: the model file's own (its ``views``; 1 when none)
    gain: float
    clip: float | None
    confidence: float
    confidence_gate: float

    def __post_init__(self):
        if self.deform not in DEFORMS:
            raise ValueError(f"repair.deform: unknown deformation '{self.deform}' (expected one "
                             f"of {DEFORMS})")
        if self.target not in TARGETS:
            raise ValueError(f"repair.target: unknown curvature target '{self.target}' "
                             f"(expected one of {TARGETS})")
        if self.probe_pool not in POOLS:
            raise ValueError(f"repair.probe_pool must be one of {POOLS} (got '{self.probe_pool}')")
        if self.probe_fallback not in FALLBACKS:
            raise ValueError(f"repair.probe_fallback must be one of {FALLBACKS} "
                             f"(got '{self.probe_fallback}')")
        if not self.probe_margin >= 0:                        # NaN fails too
            raise ValueError(f"repair.probe_margin must be 0 or more (got {self.probe_margin})")
        if self.adapt < 0 or self.adapt_probes < 1 or self.adapt_batch < 1 or \
                not self.adapt_lr > 0:
            raise ValueError(f"repair.adapt must be 0 or more, repair.adapt_probes and "
                             f"repair.adapt_batch 1 or more, repair.adapt_lr positive (got "
                             f"{self.adapt}, {self.adapt_probes}, {self.adapt_batch}, "
                             f"{self.adapt_lr})")
        if not 0 <= self.gain < float("inf"):               # NaN fails too
            raise ValueError(f"repair.gain must be 0 or more (got {self.gain})")
        if not (0 <= self.confidence < float("inf") and 0 <= self.confidence_gate < float("inf")):
            raise ValueError(f"repair.confidence and repair.confidence_gate must be 0 or more "
                             f"(got {self.confidence}, {self.confidence_gate})")
        if self.clip is not None and not 0 <= self.clip < 0.5:     # NaN fails too
            raise ValueError(f"repair.clip must be null or in [0, 0.5) (got {self.clip})")
        if not 0 <= self.flat_angle < 90:                  # NaN fails too
            raise ValueError(f"repair.flat_angle must be in [0, 90) degrees (got {self.flat_angle})")
        if self.views is not None and self.views not in VIEWS:
            raise ValueError(f"repair.views must be null or one of {VIEWS} (got {self.views})")
        if self.hole_workers < 0:
            raise ValueError(f"repair.hole_workers must be 0 (auto) or more (got {self.hole_workers})")
        if self.resolve_rounds < 0 or self.resolve_ring < 1:
            raise ValueError(f"repair.resolve_rounds must be 0 or more and repair.resolve_ring 1 "
                             f"or more (got {self.resolve_rounds}, {self.resolve_ring})")
        if self.join_parts not in JOIN_MODES:
            raise ValueError(f"repair.join_parts must be one of {JOIN_MODES} "
                             f"(got {self.join_parts!r})")
        if not 0 <= self.sheet_thickness < 0.1:
            raise ValueError(f"repair.sheet_thickness must be 0 (off) or a share of the "
                             f"diagonal below 0.1 (got {self.sheet_thickness})")
        if self.probe < 0 or self.probe_holes < 1:
            raise ValueError(f"repair.probe must be 0 or more and repair.probe_holes 1 or more "
                             f"(got {self.probe}, {self.probe_holes})")

    @classmethod
    def from_config(cls, cfg) -> "RepairSettings":
        """From a loaded params object (:func:`srcurvann.core.config.load_params`)."""
        r = cfg.repair
        kw = {f.name: r[f.name] for f in dataclasses.fields(cls)
              if f.name not in ("render", "clean")}
        if int(r.min_component_faces) < 0:
            raise ValueError(f"repair.min_component_faces must be 0 or more "
                             f"(got {r.min_component_faces})")
        kw.update(fair_accept=bool(r.fair_accept), fill_time_limit_s=float(r.fill_time_limit_s),
                  resolve_rounds=int(r.resolve_rounds), resolve_ring=int(r.resolve_ring),
                  resolve_max_share=float(r.resolve_max_share), join_parts=str(r.join_parts),
                  join_max_faces=int(r.join_max_faces),
                  sheet_thickness=float(r.sheet_thickness),
                  probe_gains=tuple(float(g) for g in r.probe_gains),
                  probe_threshold=float(r.probe_threshold),
                  probe_distance=float(r.probe_distance), probe_match=float(r.probe_match),
                  probe_pool=str(r.probe_pool), probe_fallback=str(r.probe_fallback),
                  probe_margin=float(r.probe_margin), adapt_lr=float(r.adapt_lr),
                  gain=float(r.gain), confidence=float(r.confidence),
                  confidence_gate=float(r.confidence_gate), clip=None if r.clip is None else float(r.clip))
        return cls(render=RenderSettings.from_config(cfg), clean=CleanSettings.from_config(cfg),
                   **kw)

    @classmethod
    def defaults(cls) -> "RepairSettings":
        """The package's defaults: its bundled ``params.yaml``
        (:func:`srcurvann.core.config.package_params`)."""
        from srcurvann.core.config import load_params, package_params

        return cls.from_config(load_params(package_params()))

    def replace(self, **changes) -> "RepairSettings":
        """A copy with ``changes`` (field names, or ``strict`` and ``min_component_faces`` of
        :class:`CleanSettings`; None values are ignored, so unset CLI flags and API keywords keep
        the params' value). Unknown names are a ``TypeError``."""
        changes = {k: v for k, v in changes.items() if v is not None}
        clean = {k: changes.pop(k) for k in CLEAN_KEYS if k in changes}
        names = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise TypeError(f"unknown repair setting(s) {unknown}")
        if clean.get("min_component_faces", 0) < 0:
            raise ValueError(f"repair.min_component_faces must be 0 or more "
                             f"(got {clean['min_component_faces']})")
        if clean:
            changes["clean"] = dataclasses.replace(self.clean, **clean)
        return dataclasses.replace(self, **changes)

    @property
    def rings(self) -> int:
        """Rings of a hole's context: the ROI's largest growth plus the curvature's."""
        from srcurvann.roi.context import CURVATURE_RINGS

        return self.max_rings + CURVATURE_RINGS

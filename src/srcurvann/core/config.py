"""The typed schema of ``params.yaml`` and the loader that applies ``key=value`` overrides.

``params.yaml`` is the one source of values: the schema below only gives each key its type, so a
key missing from the file is an error rather than a silent default. Unknown keys and values of the
wrong type are rejected with a message naming the key. Overrides use omegaconf's dotted syntax
(``perforate.max_fraction=0.05``, ``patches.fps_seeds=[2,5]``), the same keys that
``dvc exp run -S`` sets.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional

from omegaconf import MISSING, DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

DEFAULT_PARAMS = Path("params.yaml")


def package_params() -> Path:
    """The params file the package's commands default to (``srcurvann repair``, ``check``,
    ``holes`` and :func:`srcurvann.repair`): the copy of the repository's ``params.yaml`` that a
    wheel carries (``srcurvann/params.yaml``, copied by ``setup.py`` at build time), else, in a
    source checkout or an editable install, the repository's own. Never the working
    directory's: a command run from any folder gets the same defaults."""
    pkg = Path(__file__).resolve().parents[1]
    bundled = pkg / "params.yaml"
    return bundled if bundled.is_file() else pkg.parents[1] / "params.yaml"


class ConfigError(ValueError):
    """A params file or override that does not fit the schema."""


@dataclass
class SyntheticConfig:
    n: int = MISSING
    faces: int = MISSING
    seed: int = MISSING
    grid: int = MISSING


@dataclass
class DataConfig:
    source: str = MISSING
    skip_corrupt: bool = MISSING
    synthetic: SyntheticConfig = field(default_factory=SyntheticConfig)


@dataclass
class SelectConfig:
    extensions: List[str] = MISSING
    min_faces: int = MISSING
    max_faces: int = MISSING
    keep_largest_component: bool = MISSING
    repair_winding: bool = MISSING
    merge_tolerance: float = MISSING
    min_face_area: float = MISSING


@dataclass
class SplitConfig:
    test_fraction: float = MISSING
    val_fraction: float = MISSING


@dataclass
class PerforateConfig:
    n_holes: int = MISSING
    min_fraction: float = MISSING
    max_fraction: float = MISSING
    max_retries: int = MISSING
    splits: List[str] = MISSING
    planar_angle: Optional[float] = MISSING     # planar holes: grown within flat faces (degrees)


@dataclass
class CurvatureConfig:
    transform: str = MISSING
    scale: float = MISSING


@dataclass
class SDFConfig:
    enabled: bool = MISSING
    rays: int = MISSING
    cone_angle: float = MISSING
    max_clusters: int = MISSING
    smoothing: float = MISSING


@dataclass
class PatchesConfig:
    splits: List[str] = MISSING
    image_size: int = MISSING
    margin: int = MISSING
    param: str = MISSING
    fps_seeds: List[int] = MISSING
    sdf: SDFConfig = field(default_factory=SDFConfig)
    min_faces: int = MISSING
    min_faces_fraction: float = MISSING
    max_split_depth: int = MISSING
    contact_sheet: int = MISSING


@dataclass
class MasksConfig:
    center_sigma: float = MISSING
    min_fraction: float = MISSING
    max_fraction: float = MISSING


@dataclass
class AugmentConfig:
    variants: List[str] = MISSING
    mask_variants: int = MISSING
    min_coverage: float = MISSING
    max_tries: int = MISSING
    augment_splits: List[str] = MISSING
    shard_size: int = MISSING


@dataclass
class LossConfig:
    l1_hole: float = MISSING
    l1_known: float = MISSING
    adv: float = MISSING
    fm: float = MISSING
    r1: float = MISSING
    perceptual: float = MISSING
    aux: float = MISSING
    nll: float = MISSING                # Laplace NLL of a scale head (CurvUNet generator.scale)


@dataclass
class ArchSizeConfig:
    generator: Dict[str, Any] = MISSING
    discriminator: Dict[str, Any] = MISSING
    init_from: Optional[str] = None     # this architecture's checkpoint to fine-tune from
    lr: Optional[float] = None          # this architecture's generator learning rate (else train.lr)
    lr_d: Optional[float] = None        # and its discriminator's (else train.lr_d)
    schedule: Optional[str] = None      # these four win over train.{schedule,lr_min,warmup,ema}
    lr_min: Optional[float] = None
    warmup: Optional[int] = None
    ema: Optional[float] = None


@dataclass
class FairingLossConfig:
    mode: str = MISSING                 # fitted (the fairing's result) | linear (its first step)
    l1: float = MISSING                 # weight of the hole L1 to the oracle's image
    eps: float = MISSING                # in log((e + eps) / (e_start + eps))
    asym: float = MISSING               # a ROI worse than its start costs (1 + asym) x
    clip: float = MISSING               # gradient norm clip (0: off)
    min_edges: int = MISSING            # train on holes of more boundary edges than this
    max_new: int = MISSING              # and at most this many new vertices


@dataclass
class TrainConfig:
    archs: List[str] = MISSING
    steps: int = MISSING
    batch_size: int = MISSING
    lr: float = MISSING
    lr_d: float = MISSING
    betas: List[float] = MISSING
    loss: LossConfig = field(default_factory=LossConfig)
    perceptual_weights: Optional[str] = MISSING
    workers: int = MISSING
    shuffle_buffer: int = MISSING
    log_every: int = MISSING
    eval_every: int = MISSING
    eval_batches: int = MISSING
    ckpt_every: int = MISSING
    init_from: Optional[str] = MISSING
    resume: bool = MISSING
    amp: bool = MISSING
    schedule: str = MISSING             # constant | cosine (decays to lr_min over the steps)
    lr_min: float = MISSING
    warmup: int = MISSING               # linear warm-up steps
    ema: float = MISSING                # EMA decay of the generator's weights (0: off)
    snapshot_every: int = MISSING       # write OUT/snapshots/step-N.pt every N steps (0: off)
    hole_set_weights: Optional[List[float]] = MISSING   # pair shards: keep probability per hole set
    resolution_weights: Optional[List[List[float]]] = MISSING   # [[ratio, weight], ...]
    scale_only: bool = MISSING          # train the scale head alone (the rest frozen)
    fairing: FairingLossConfig = field(default_factory=FairingLossConfig)
    lama: ArchSizeConfig = field(default_factory=ArchSizeConfig)
    aot: ArchSizeConfig = field(default_factory=ArchSizeConfig)
    comodgan: ArchSizeConfig = field(default_factory=ArchSizeConfig)
    crfill: ArchSizeConfig = field(default_factory=ArchSizeConfig)
    tfill: ArchSizeConfig = field(default_factory=ArchSizeConfig)
    curvunet: ArchSizeConfig = field(default_factory=ArchSizeConfig)


@dataclass
class RoiPairsConfig:
    splits: List[str] = MISSING
    perforations: int = MISSING
    densities: List[Optional[float]] = MISSING
    hole_sets: Optional[List[Dict[str, Any]]] = MISSING    # perforate overrides, cycled
    resolutions: List[float] = MISSING                     # face-count ratios, cycled
    max_faces: Optional[int] = MISSING                     # no variant above this
    target: str = MISSING                                  # curvature | offset


@dataclass
class FoldsConfig:
    k: int = MISSING                    # cross-validation folds
    pattern: str = MISSING              # regex: a model's source group is its match at the name's start
    hold_out: Optional[int] = MISSING   # the fold a cross-validation run leaves out (null: none)
    train_fraction: float = MISSING     # the share of the other folds' models a CV training keeps


@dataclass
class CvConfig:
    arch: str = MISSING                 # the fold models' architecture
    variants: Dict[str, Any] = MISSING  # NAME -> {set: [repair KEY=VALUE], methods, modes}
    models: Dict[str, str] = MISSING    # more model methods: NAME -> path, {fold} the held-out fold
    reference: str = MISSING            # the row every other is sign-tested against (VARIANT:ROW)
    workers: int = MISSING              # repair processes


@dataclass
class RoisConfig:
    train_seeds: List[int] = MISSING    # perforation seeds of the train split
    val_seeds: List[int] = MISSING      # and of the val split
    on_policy: bool = MISSING           # with a coarse model: also its coarse-to-fine fine pass


@dataclass
class PackConfig:
    small_edges: int = MISSING          # holes of at most this many boundary edges ...
    small_diameter: float = MISSING     # ... or this fraction of the bbox diagonal: small members
    gain: float = MISSING
    small_gain: float = MISSING
    views: int = MISSING                # the dihedral views the file asks for (repair.views null)


@dataclass
class EvaluateImagesConfig:
    classical: List[str] = MISSING


@dataclass
class SALConfig:
    iters: int = MISSING
    width: int = MISSING
    depth: int = MISSING
    batch: int = MISSING
    points: int = MISSING
    knn: int = MISSING
    lr: float = MISSING
    resolution: int = MISSING


@dataclass
class Point2MeshConfig:
    levels: int = MISSING
    subdivisions: int = MISSING
    iters: int = MISSING
    width: int = MISSING
    blocks: int = MISSING
    samples: int = MISSING
    points: int = MISSING
    lr: float = MISSING
    smooth: float = MISSING
    edge: float = MISSING


@dataclass
class RepairConfig:
    methods: List[str] = MISSING
    deform: str = MISSING
    context: float = MISSING
    max_rings: int = MISSING
    color_threshold: float = MISSING
    max_iters: int = MISSING
    step: float = MISSING
    fair_iters: int = MISSING
    coarse_fair_iters: Optional[int] = MISSING
    fair_accept: bool = MISSING
    damping: float = MISSING
    normal_only: bool = MISSING
    band_smooth_iters: int = MISSING
    coarse_density: Optional[float] = MISSING
    target: str = MISSING
    max_hole_fraction: float = MISSING
    max_hole_edges: Optional[int] = MISSING
    max_hole_diameter: Optional[float] = MISSING
    keep_border: bool = MISSING
    fill_time_limit_s: float = MISSING
    resolve_rounds: int = MISSING
    resolve_ring: int = MISSING
    resolve_max_share: float = MISSING
    join_parts: str = MISSING
    join_max_faces: int = MISSING
    sheet_thickness: float = MISSING
    hole_workers: int = MISSING
    min_new_vertices: int = MISSING
    flat_angle: float = MISSING
    probe: int = MISSING
    probe_gains: List[float] = MISSING
    probe_threshold: float = MISSING
    probe_distance: float = MISSING
    probe_holes: int = MISSING
    probe_match: float = MISSING
    probe_pool: str = MISSING
    probe_fallback: str = MISSING
    probe_margin: float = MISSING
    adapt: int = MISSING
    adapt_lr: float = MISSING
    adapt_probes: int = MISSING
    adapt_batch: int = MISSING
    views: Optional[int] = MISSING
    gain: float = MISSING
    clip: Optional[float] = MISSING
    confidence: float = MISSING
    confidence_gate: float = MISSING
    strict: bool = MISSING
    min_component_faces: int = MISSING
    time_limit_s: float = MISSING
    completion_budget: float = MISSING
    sal: SALConfig = field(default_factory=SALConfig)
    point2mesh: Point2MeshConfig = field(default_factory=Point2MeshConfig)


@dataclass
class EvaluateConfig:
    samples: int = MISSING
    hole_samples: int = MISSING
    table_models: int = MISSING
    figures: int = MISSING


@dataclass
class RunConfig:
    workers: int = MISSING
    scheduler: Optional[str] = MISSING
    shared_fs: bool = MISSING           # Dask workers read and write the files themselves


@dataclass
class Params:
    seed: int = MISSING
    data: DataConfig = field(default_factory=DataConfig)
    select: SelectConfig = field(default_factory=SelectConfig)
    split: SplitConfig = field(default_factory=SplitConfig)
    perforate: PerforateConfig = field(default_factory=PerforateConfig)
    curvature: CurvatureConfig = field(default_factory=CurvatureConfig)
    patches: PatchesConfig = field(default_factory=PatchesConfig)
    masks: MasksConfig = field(default_factory=MasksConfig)
    augment: AugmentConfig = field(default_factory=AugmentConfig)
    roi_pairs: RoiPairsConfig = field(default_factory=RoiPairsConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    folds: FoldsConfig = field(default_factory=FoldsConfig)
    cv: CvConfig = field(default_factory=CvConfig)
    rois: RoisConfig = field(default_factory=RoisConfig)
    pack: PackConfig = field(default_factory=PackConfig)
    evaluate_images: EvaluateImagesConfig = field(default_factory=EvaluateImagesConfig)
    repair: RepairConfig = field(default_factory=RepairConfig)
    evaluate: EvaluateConfig = field(default_factory=EvaluateConfig)
    run: RunConfig = field(default_factory=RunConfig)


def _explain(exc: OmegaConfBaseException, where: str) -> ConfigError:
    key = getattr(exc, "full_key", None) or "?"
    msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return ConfigError(f"{where}: key '{key}': {msg}")


def preset(spec: str) -> DictConfig:
    """One preset ``FILE:SECTION``: the mapping at ``SECTION`` (dotted) of the YAML file ``FILE``,
    a partial params tree (``{roi_pairs: {perforations: 12}}``) that :func:`load_params` merges
    onto ``params.yaml``. A pipeline that runs a stage several ways (``prior/dvc.yaml``) names
    each way's values once, in its own params file, and DVC tracks that section as the stage's
    params.

    Raises
    ------
    ConfigError
        For a spec without ``:``, a missing or invalid file, or a section that is not a mapping.
    """
    file, sep, section = str(spec).rpartition(":")
    if not sep or not file or not section:
        raise ConfigError(f"preset '{spec}': expected FILE:SECTION")
    if not Path(file).is_file():
        raise ConfigError(f"preset '{spec}': {file}: params file not found")
    try:
        node = OmegaConf.select(OmegaConf.load(file), section)
    except Exception as exc:  # yaml errors come in many types
        raise ConfigError(f"preset '{spec}': {file}: not valid YAML: {exc}") from exc
    if not isinstance(node, DictConfig):
        raise ConfigError(f"preset '{spec}': {file} has no mapping '{section}'")
    return node


def load_params(path=DEFAULT_PARAMS, overrides=(), presets=()) -> DictConfig:
    """Load ``path`` into the typed schema, merge ``presets`` onto it, then apply ``key=value``
    overrides.

    Parameters
    ----------
    path : path-like
        The params file (``params.yaml``).
    overrides : sequence of str
        ``key=value`` strings in omegaconf dotted syntax.
    presets : sequence of str
        ``FILE:SECTION`` specs (:func:`preset`), merged in order before the overrides.

    Returns
    -------
    cfg : DictConfig
        Read-only, typed; ``cfg.perforate.max_fraction`` etc.

    Raises
    ------
    ConfigError
        For a missing file, an unknown key, a wrong type or a key without a value; the message
        names the file or override and the key.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: params file not found")
    schema = OmegaConf.structured(Params)
    try:
        loaded = OmegaConf.load(path)
    except Exception as exc:  # yaml errors come in many types
        raise ConfigError(f"{path}: not valid YAML: {exc}") from exc
    try:
        cfg = OmegaConf.merge(schema, loaded)
    except OmegaConfBaseException as exc:
        raise _explain(exc, str(path)) from exc
    for spec in presets:
        try:
            cfg = OmegaConf.merge(cfg, preset(spec))
        except OmegaConfBaseException as exc:
            raise _explain(exc, f"preset '{spec}'") from exc
    for item in overrides:
        if "=" not in item or item.startswith(("+", "~")):
            raise ConfigError(f"override '{item}': expected key=value")
        try:
            cfg = OmegaConf.merge(cfg, OmegaConf.from_dotlist([item]))
        except OmegaConfBaseException as exc:
            raise _explain(exc, f"override '{item}'") from exc
    missing = sorted(OmegaConf.missing_keys(cfg))
    if missing:
        raise ConfigError(f"{path}: no value for key(s) {', '.join(missing)}")
    OmegaConf.set_readonly(cfg, True)
    return cfg


def to_kwargs(section: DictConfig) -> dict:
    """A plain ``dict`` of one section, for library functions that take keyword arguments."""
    return OmegaConf.to_container(section, resolve=True)

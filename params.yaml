# The one source of values for every stage. Edit by hand or with `dvc exp run -S key=value`;
# stage scripts also take key=value overrides for ad-hoc runs. Types are checked by
# src/srcurvann/core/config.py.
seed: 0

data:
  source: data/synthetic        # a folder of meshes (any layout, GSO included) or the procedural set
  skip_corrupt: false           # loader: skip a corrupt shard with a warning instead of failing
  synthetic:                    # the procedural default data set written by the `generate` stage
    n: 24                       # shapes
    faces: 8000                 # target faces per shape
    seed: 0
    grid: 96                    # marching-cubes resolution per axis

select:
  extensions: [.obj, .off, .ply, .stl, .glb, .gltf]   # with dots: YAML 1.1 reads a bare off as false
  min_faces: 1000
  max_faces: 1000000
  keep_largest_component: false
  repair_winding: true
  merge_tolerance: 1.0e-9       # weld distance, times the bounding-box diagonal
  min_face_area: 1.0e-14        # zero-area threshold, times the squared diagonal

split:
  test_fraction: 0.15           # models held out as the repair benchmark
  val_fraction: 0.1             # share of the remaining models used for validation

perforate:
  n_holes: 5                    # farthest-point seeds
  min_fraction: 0.02            # removed vertices drawn uniformly in [min, max) of all vertices
  max_fraction: 0.1
  max_retries: 10
  splits: [test]                # which splits get perforated
  planar_angle:                 # degrees: planar holes, seeded on flat faces and grown within them up to their sharp edges (null: anywhere)

curvature:                      # per-vertex mean curvature -> [0, 1] -> rainbow (H > 0 convex = blue)
  transform: arctan             # arctan (no clipping) or clip (linear, saturating at +-scale)
  scale: 8.0                    # inverse bounding-box diagonals; a normalized sphere has H = 3.5

patches:
  splits: [train, val, test]    # test-model images feed only the image evaluation, never training
  image_size: 128               # 128 trains on a CPU; 256 or 512 for full-scale runs
  margin: 4                     # free pixels around the parametrized patch
  param: harmonic               # harmonic (boundary on a circle by arc length) or lscm
  fps_seeds: [2, 5, 10]         # geodesic farthest-point Voronoi segmentations (17 patches)
  sdf:                          # shape-diameter-function segmentation (Shapira et al. 2008)
    enabled: true
    rays: 30                    # rays per face
    cone_angle: 120.0           # full cone opening, degrees
    max_clusters: 5             # GMM components tried; k chosen by BIC
    smoothing: 0.5              # graph-cut weight of the crease-aware smoothness term
  min_faces: 100                # pieces below max(min_faces, min_faces_fraction * faces) are slivers
  min_faces_fraction: 0.005
  max_split_depth: 8            # bisections tried to cut a non-disk piece into disks
  contact_sheet: 32             # (image, mask) pairs in reports/patches/contact.png

masks:                          # one training hole per patch image (augment adds moved copies)
  center_sigma: 0.25            # std of the center's distance from the image center, half sides
  min_fraction: 0.1             # hole holds more than this share of the patch's vertices ...
  max_fraction: 0.3             # ... drawn uniformly up to this

augment:                        # patch images -> WebDataset shards (data/shards)
  variants: [id, r90, r180, r270, fliph, flipv]   # the paper's 4 rotations and 2 flips
  mask_variants: 5              # extra masks per variant, by moving the hole rigidly
  min_coverage: 0.05            # a moved hole keeps at least this share of the valid pixels
  max_tries: 20
  augment_splits: [train, val]  # other splits (test) keep the identity and their own mask
  shard_size: 1000              # samples per tar

roi_pairs:                      # repair-time pairs (data/roi_pairs): the repair's ROI image -> the oracle's
  splits: [train, val]          # models perforated for pairs (test models never)
  perforations: 2               # seeded perforations per model (perforate params: holes, sizes)
  densities: [0.8, null]        # Liepa fills rendered: the coarse pass (CGAL density 0.8) and the fine one
  hole_sets:                    # perforate overrides cycled over perforations (null: the perforate params);
                                # the prior's pairs: [{n_holes: 5}, {n_holes: 30, min_fraction: 0.005, max_fraction: 0.02}]
  resolutions: [1.0]            # face-count ratios cycled over perforations: 0.5, 0.25 decimate, 4 subdivides once
  max_faces: 400000             # a resolution variant above this falls back to the model as it is
  target: curvature             # what the pairs teach: curvature (target.png), or offset (the truth's offset along the fill's normals, offset.npy)

train:                          # one model per architecture (dvc.yaml foreach), fine-tuned from the shipped weights
  archs: [lama, aot, comodgan, crfill, tfill]  # what `dvc repro` trains; models/ARCH/model.pt
  steps: 100                    # optimizer steps (one D and one G update each): a short fine-tuning, ~1.5 min each on 2 cores
  batch_size: 8
  lr: 1.0e-3                    # generator Adam
  lr_d: 1.0e-4                  # discriminator Adam
  betas: [0.5, 0.999]
  loss:
    l1_hole: 1.0                # L1 weight in the hole
    l1_known: 0.1               # L1 weight on the known patch pixels
    adv: 0.01                   # adversarial term
    fm: 1.0                     # feature matching (LaMa)
    r1: 0.001                   # R1 penalty on real images (LaMa)
    perceptual: 0.1             # VGG-19 perceptual term, only with perceptual_weights
    aux: 1.0                    # L1 on extra images of two-stage nets (CR-Fill, TFill coarse; CR branch)
    nll: 0.0                    # Laplace NLL of the truth under a scale head's predicted scale (CurvUNet generator.scale: true)
  perceptual_weights:           # a torchvision vgg19 state dict (.pth) to enable the perceptual loss
  workers: 1                    # DataLoader workers per process
  shuffle_buffer: 1000
  log_every: 25
  eval_every: 50
  eval_batches: 8
  ckpt_every: 50
  init_from:                    # a checkpoint for every arch (strict keys); train.ARCH.init_from wins; null: from scratch
  resume: true                  # continue from models/ARCH/checkpoint.pt when its config matches
  amp: true                     # float16 autocast on CUDA (ignored on CPU)
  schedule: constant            # learning rate: constant, or cosine (decays to lr_min at the last step)
  lr_min: 1.0e-5
  warmup: 0                     # linear warm-up steps
  ema: 0                        # EMA decay of the generator's weights (0: off); model.pt then holds the EMA
  snapshot_every: 0             # model files of the run every N steps (OUT/snapshots/): learning curves
  hole_set_weights:             # pair shards: keep a pair of roi_pairs hole set k with probability w[k]/max(w)
  scale_only: false             # train a scale head alone, every other weight frozen at init_from (calibrates that network)
  resolution_weights:           # pair shards: [[ratio, weight], ...] the same per roi_pairs resolution (unlisted: 1)
  fairing:                      # the fairing stage's loss (srcurvann.prior.fairing.FairingObjective) on the rois stage's ROIs
    mode: fitted                # fitted: the repair's fairing, gradient at its end; linear: its first step
    l1: 0.5                     # + this x hole L1 to the oracle's image
    eps: 2.0e-5                 # log((e + eps) / (e_start + eps)) per ROI
    asym: 0.0                   # a ROI worse than its start costs (1 + asym) x its log ratio
    clip: 1.0                   # gradient norm clip (0: off)
    min_edges: 30               # train on holes of more boundary edges than this (the large-hole member)
    max_new: 1000               # and at most this many new vertices (the fit is dense)
  lama:                         # sizes; Big-LaMa is ngf 64, n_blocks 18
    generator: {ngf: 32, n_down: 3, n_blocks: 3}
    discriminator: {ndf: 32, n_layers: 3}
    init_from: src/srcurvann/models/lama.pt   # the shipped weights (model card: src/srcurvann/models/lama.md)
  aot:                          # the paper's AOT-GAN is dim 256, n_blocks 8
    generator: {dim: 64, n_blocks: 4}
    discriminator: {ndf: 32, n_layers: 3}
    init_from: src/srcurvann/models/aot.pt   # the shipped weights (model card: src/srcurvann/models/aot.md)
    lr: 1.0e-4                  # the AOT-GAN reference's, G and D: at train.lr 1e-3 its tanh head saturated
    lr_d: 1.0e-4                # (a constant image from step 250 on) in the pretraining run
  comodgan:                     # the reference (512 px) is latent 512, n_mapping 8, max_ch 512
    generator: {ngf: 16, max_ch: 128, n_down: 5, latent: 128, n_mapping: 2}
    discriminator: {ndf: 16, max_ch: 128, n_down: 4}
    init_from: src/srcurvann/models/comodgan.pt   # the shipped weights (model card: src/srcurvann/models/comodgan.md)
  crfill:                       # the reference is DeepFill v2's layout at cnum 48
    generator: {cnum: 16}
    discriminator: {ndf: 32, n_layers: 3}
    init_from: src/srcurvann/models/crfill.pt   # the shipped weights (model card: src/srcurvann/models/crfill.md)
    lr: 1.0e-4                  # the CR-Fill / DeepFill v2 reference's: at 1e-3 its tanh head saturated
    lr_d: 1.0e-4                # too (a constant image by step 250) in the pretraining run
  tfill:                        # the reference: 512-wide tokens, about a dozen transformer layers
    generator: {dim: 128, n_layers: 4, heads: 4, patch: 8, ngf: 16, n_res: 2}
    discriminator: {ndf: 32, n_layers: 3}
    init_from: src/srcurvann/models/tfill.pt   # the shipped weights (model card: src/srcurvann/models/tfill.md)
    lr: 1.0e-4                  # the reference's; at 1e-3 the pretraining run learned slowly (val L1 0.235 at 500 steps)
    lr_d: 1.0e-4
  curvunet:                     # scalar residual U-Net on the roi_pairs (train_prior stage), no discriminator
    generator: {ch: 16, max_ch: 64, levels: 4}   # the shipped weights' sizes
    discriminator: {}
    init_from: src/srcurvann/models/curvunet.pt  # fine-tune the shipped prior (model card beside it)

folds:                          # cross-validation by source (the folds stage): a group never straddles two folds
  k: 5
  pattern: "^[^-_]+"            # a model's source group: this regex's match at the start of its name (first group if any)
  hold_out: null                # the fold a run leaves out: train skips its models, cv_repair repairs them
  train_fraction: 1.0           # a CV training keeps this share of the other folds' models (a seeded, nested draw: the learning curve)

cv:                              # the prior's cross-validation (prior/crossval/dvc.yaml: cv_repair, cv_table)
  arch: curvunet                # the fold models' architecture
  variants: {}                  # NAME: {set: [repair KEY=VALUE], methods, modes}, the rows scored; method `model` is the fold's model (prior/params.yaml: cv)
  models: {}                    # more methods standing for model files: NAME: path, `{fold}` replaced by the held-out fold
  reference: "model:model/c2f"   # every other row is sign-tested against this one (VARIANT:ROW)
  workers: 2                    # repair processes

rois:                           # fairing ROIs (the prior's rois stage): perforated, repaired, each hole's ROI recorded
  train_seeds: [7]              # perforation seeds of the train split (the prior's recipe: prior/params.yaml)
  val_seeds: [0]                # and of the val split
  on_policy: true               # with a coarse model: also the fine pass after its coarse pass

pack:                           # an ensemble file's routing (the prior's pack stage)
  small_edges: 30               # holes of at most this many boundary edges ...
  small_diameter: 0.05          # ... or at most this fraction of the bbox diagonal across: the small members
  gain: 1.0
  small_gain: 1.0
  views: 1                      # the dihedral views the packed file asks for at repair time (what repair.views null takes)

evaluate_images:                # image metrics on the test shards, learned models and these
  classical: [biharmonic, telea, ns]

repair:                         # coarse Liepa fill + curvature-image inpainting + deformation
  methods: [liepa, identity, oracle, biharmonic, curvunet, lama, aot, comodgan, crfill, tfill, meshfix, spsr,
            pymeshlab_close_holes, point2mesh, sal]
  deform: fairing               # fairing (curvature-targeted least squares) or paper (control points)
  context: 1.0                  # context ring area around a hole, times the hole's area
  max_rings: 8
  color_threshold: 30           # paper: control vertex where a channel differs by more than this
  max_iters: 20                 # paper scheme iterations
  step: 1.0                     # paper scheme step, times the curvature-to-offset estimate
  fair_iters: 16                # fairing: damped Gauss-Newton steps of the fine pass (chosen on val with fair_accept; without it 16 shoot spikes: model card)
  coarse_fair_iters: 16         # ...and of the coarse pass (null: fair_iters)
  fair_accept: true             # fairing: keep a step only if it lowers the fit's residual (Levenberg-Marquardt); false: every step, as before
  damping: 0.003                # fairing: Levenberg damping, times the mean normal-matrix diagonal (chosen by cross-validation: docs/prior.md)
  normal_only: true             # fairing: new vertices move along their normals only
  band_smooth_iters: 0          # Laplacian smoothing of the new vertices next to the original ones
  coarse_density: 0.8           # coarse to fine: first fill with this CGAL density (< 1.41); null: fine only
  target: absolute              # absolute: the decoded curvature; residual: current + the source's change (exactly neutral)
  max_hole_fraction: 0.25       # holes with more boundary vertices than this share keep the coarse fill
  max_hole_edges:               # leave holes with more boundary edges open (null: fill all); CLI --max-hole-edges
  max_hole_diameter:            # leave holes wider than this share of the bbox diagonal open; --max-hole-diameter
  keep_border: false            # leave the longest boundary loop (an open scan's border) open; --keep-border
  fill_time_limit_s: 10         # a giant hole whose CGAL fill runs longer stays open (holes over 500 edges)
  resolve_rounds: 4             # a fill that crosses the surface: rounds of removing what it crosses (and a ring around) and filling again, as MeshFix does (0: left open)
  resolve_ring: 1               # ...the rings of faces each round after the first adds around what was removed
  resolve_max_share: 0.05       # ...but a hole's removals stop at this share of the input's area (then it stays open, its input faces put back)
  join_parts: parts             # parts: a fill that crosses another part (a CAD soup's eyeball, a lid) joins the parts by a boolean union before any removal; all: also a fill still crossing its own part after the rounds (closes more, may leave coplanar touches pymeshlab counts); none: removal only
  join_max_faces: 200000        # ...only parts of at most this many faces in all (an exact arrangement: seconds per 100 k faces)
  sheet_thickness: 0.001        # when the rounds fail on a part that encloses no volume (a decal, a blade modelled by one side), it is given this thickness (share of the bbox diagonal) and joined; 0: left open
  hole_workers: 0               # processes for one mesh's per-hole work (0: every core, up to 4, for a mesh of 64 holes or more repaired alone; 1: in the process)
  min_new_vertices: 0           # holes with fewer new vertices keep Liepa's fill (0: every hole gets the prior; chosen by the prior's CV: docs/prior.md)
  flat_angle: 5.0               # a hole whose surrounding faces are all within this many degrees of one plane keeps Liepa's fill, that plane (0: off; chosen by the prior's CV and planar slice: docs/prior.md)
  probe: 0                      # self-check probes per probed hole: a same-size hole cut next to it, repaired and measured (0: no probe gate, the default: the CV found it costs 4x the time and loses more meshes than it saves)
  probe_gains: [1.0]            # the source's correction scaled by each; the mesh gets the gain its probes liked best
  probe_threshold: 1.0          # ...or probe_fallback for the whole mesh, when the best pooled probe ratio to Liepa (probe_pool) is above this, less probe_margin
  probe_distance: 2.5           # probe centres at this many hole radii from the hole
  probe_holes: 10               # probe at most this many holes per mesh (spread over the sizes)
  probe_match: 1.0              # probe where the surroundings' curvature is closest to the hole's: this share of the candidates (1: anywhere)
  probe_pool: total             # the probes' total error over Liepa's (total: as the benchmark pools a mesh's holes) or their median ratio (median)
  probe_fallback: liepa         # a mesh the gate fails keeps Liepa's fill (liepa), gets the identity source (identity), or the identity if its own probes pass, else Liepa's (probed)
  probe_margin: 0.02            # the source's probe error must be below Liepa's by this times R^2 per point (R the hole's radius, bbox diagonal 1): a gain a small curvature bias would give does not count (chosen on the val split)
  adapt: 0                      # self-adaptation: fine-tune the prior this many steps on ROIs cut from the mesh's own surface before repairing it (0: off); --adapt
  adapt_lr: 1.0e-4              # its Adam learning rate
  adapt_probes: 2               # its probes per probed hole (repair.probe_holes holes, both fill densities)
  adapt_batch: 8                # images per step
  views: null                   # the prior's completion averaged over this many dihedral views of each image (1, 2, 4, 8; 1: off; null: the model file's own, 1 when it records none); --views
  gain: 1.0                     # the prior's correction of the fill's curvature image times this (1: as predicted; below 1 shrinks it toward the fill's own)
  clip: null                    # the prior's completion of a hole clipped to the q and 1 - q quantiles of the curvature image's known pixels around it (null: off)
  confidence: 0.0               # shrink each pixel's correction r by its predicted Laplace scale b, r^2 / (r^2 + k 2 b^2) with k this (0: off; needs a model with a scale head, or several members)
  confidence_gate: 0.0          # a hole whose correction is below this times its predicted error (RMS over the hole) keeps Liepa's curvature, the identity (0: off)
  strict: false                 # true: refuse a mesh with defects other than holes; false: remove what a manifold oriented surface cannot keep, and fill its holes
  min_component_faces: 0        # drop components with fewer faces (0: keep every one; each is repaired on its own)
  time_limit_s: 540             # per mesh and method (the paper allowed 9 minutes)
  completion_budget: 0.8        # point2mesh, sal: stop optimizing at this share of time_limit_s
  sal:                          # implicit MLP on the perforated mesh's points, then marching cubes
    # default-run budgets (the whole `dvc repro` in 30 min on 2 cores); the previous CPU settings
    # are iters 1500, resolution 96 and point2mesh.iters 400; paper-size runs: see the README
    iters: 400                  # Adam steps (the paper's SAL trains far longer, on a GPU)
    width: 128                  # the original: 8 layers of 512
    depth: 6
    batch: 4096                 # space samples per step
    points: 20000               # surface samples of the input
    knn: 50                     # sample sigma: distance to this neighbour
    lr: 1.0e-3
    resolution: 64              # marching-cubes grid per axis
  point2mesh:                   # MeshCNN self-prior deforming the convex hull
    levels: 2                   # coarse-to-fine: one midpoint subdivision per further level
    subdivisions: 3             # initial hull mesh: icosphere level (642 vertices)
    iters: 100                  # Adam steps per level (the original: thousands, on a GPU)
    width: 64                   # MeshConv channels; the original U-Net is wider, with edge pooling
    blocks: 2
    samples: 3000               # Chamfer samples per step (mesh and input)
    points: 20000
    lr: 3.0e-3
    smooth: 0.03                # mean uniform-Laplacian norm (not in the original; see completion.py)
    edge: 0.1                   # mean squared edge length (likewise)

evaluate:                       # Hausdorff metrics of the repairs (units: ground-truth bbox diagonal)
  samples: 20000                # points per mesh for the whole-surface symmetric distance
  hole_samples: 5000            # points on the ground truth's removed faces
  table_models: 8               # models in the "selected models" table
  figures: 2                    # models rendered with every repair, colored by signed distance

run:                            # machine settings: no stage lists these, so changing them re-runs nothing
  workers: 2
  scheduler:                    # null: local processes; "local": a Dask LocalCluster; or tcp://host:8786
  shared_fs: false              # srcurvann repair through a scheduler: false, the client reads and writes every file and ships arrays; true, the workers read and write them (absolute paths; they must see the client's files)

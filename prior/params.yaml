# The prior's recipe: `dvc repro prior/dvc.yaml` turns train-real into prior/curvunet.pt, the
# file shipped as src/srcurvann/models/curvunet.pt (docs/prior.md). Every stage is a stage of
# srcurvann.pipeline run on the repository's params.yaml with one section of this file merged on
# top (`--preset prior/params.yaml:SECTION`); DVC tracks that section as the stage's params.
# The top-level keys are DVC template variables of prior/dvc.yaml and prior/crossval/dvc.yaml.
source: ../shared/meshes/train-real     # the training meshes (never the dev set)
cv_folds: [0, 1, 2]                     # the cross-validation's folds (folds.k of them)
cv_seed: 1                              # the training-noise control: cv_train's recipe again at this seed (cv_seed_train)
cv_fractions: [0.25]                    # the learning curve's points: shares of the other folds' models (1.0 is cv_train's); each needs its cv_curve.models entry
cv_recipes: [anneal, anneal_s1, ema, ema_s1]         # cv_train's recipe changed by one `recipe` section each (cv_recipe_train), scored against it by cv_recipe_repair; each needs its cv_recipe.models entry

select:                 # train-real, up to 200k faces, 10 % of the models held out to validate
  select: {max_faces: 200000}
  split: {test_fraction: 0.0, val_fraction: 0.1}

pairs_base:             # the large-hole start's pairs: 3 perforations of 5 holes (2-10 % of the vertices), both fill densities
  roi_pairs: {splits: [train, val], perforations: 3, densities: [0.8, null], hole_sets: null,
              resolutions: [1.0]}

pairs_offset:           # the offset target's pairs (issue 52, docs/prior.md "The offset target"): pairs_base's holes, the scale-free curvature in, the truth's offset along the fill's normals over the ROI's length out
  roi_pairs: {splits: [train, val], perforations: 3, densities: [0.8, null], hole_sets: null,
              resolutions: [1.0], target: offset}

pairs_small:            # the small members' pairs: also 30 holes of 0.5-2 %, at 1, 1/2, 1/4 and 4 times the faces
  roi_pairs: {splits: [train, val], perforations: 12, densities: [0.8, null],
              hole_sets: [{n_holes: 5}, {n_holes: 30, min_fraction: 0.005, max_fraction: 0.02}],
              resolutions: [1.0, 0.5, 1.0, 0.25, 1.0, 4.0]}

base:                   # from scratch on pairs_base
  seed: 0
  train:
    steps: 4000
    batch_size: 16
    lr: 1.0e-3
    betas: [0.9, 0.999]
    loss: {l1_hole: 1.0, l1_known: 0.1}
    schedule: constant
    warmup: 0
    ema: 0.0
    shuffle_buffer: 2000
    eval_every: 500
    eval_batches: 16
    ckpt_every: 100
    snapshot_every: 0
    init_from: null
    curvunet: {init_from: null}

small:                  # fine-tuned from base on pairs_small, small-hole pairs kept with probability 0.2; seed per member
  train:
    steps: 1000
    batch_size: 16
    lr: 2.0e-4
    betas: [0.9, 0.999]
    loss: {l1_hole: 1.0, l1_known: 0.1}
    schedule: cosine
    lr_min: 1.0e-5
    warmup: 50
    ema: 0.998
    shuffle_buffer: 2000
    eval_every: 200
    eval_batches: 16
    ckpt_every: 100
    snapshot_every: 0
    hole_set_weights: [1.0, 0.2]
    init_from: null
    curvunet: {init_from: prior/models/base/model.pt}

pack:                   # the routing of a pack with small members (the CV's fair, fs, bs): holes of at most 30 boundary edges or 0.05 of the diagonal go to them; the shipped file has none
  pack: {small_edges: 30, small_diameter: 0.05, gain: 1.0, small_gain: 1.0}

rois:                   # fairing ROIs: the train split perforated with 9 seeds, the val split with 3; on-policy after base's coarse pass
  rois: {train_seeds: [7, 8, 9, 10, 11, 12, 13, 14, 15], val_seeds: [0, 1, 2], on_policy: true}

fairing:                # the large-hole member: base fine-tuned on the fitted fairing loss
  seed: 0
  train:
    steps: 600
    batch_size: 16
    lr: 5.0e-5
    betas: [0.9, 0.999]
    schedule: cosine
    lr_min: 0.0
    warmup: 0
    ema: 0.0
    eval_every: 100
    ckpt_every: 20
    snapshot_every: 100
    init_from: null
    curvunet: {init_from: prior/models/base/model.pt}
    fairing: {mode: fitted, l1: 0.5, eps: 2.0e-5, asym: 0.0, clip: 1.0, min_edges: 30, max_new: 1000}

scale:                  # the confidence head (docs/prior.md, "Confidence"): a trained network's per-pixel Laplace scale, fitted on pairs_base after the fact with every other weight frozen, so the network predicts what it did
  seed: 0
  train:
    steps: 500
    batch_size: 16
    lr: 1.0e-3
    betas: [0.9, 0.999]
    loss: {l1_hole: 0.0, l1_known: 0.0, nll: 1.0}
    scale_only: true
    schedule: cosine
    lr_min: 1.0e-5
    warmup: 0
    ema: 0.0
    shuffle_buffer: 2000
    eval_every: 250
    eval_batches: 16
    ckpt_every: 100
    snapshot_every: 0
    init_from: null
    curvunet: {generator: {ch: 16, max_ch: 64, levels: 4, scale: true}, init_from: prior/models/fairing/model.pt}

cv_conf:                # the confidence under CV (cv_conf_*): each fold's cv_train model, and the same network with a scale head fitted on the other folds' pairs (cv_conf_train), its correction shrunk per pixel (repair.confidence k) or a hole's kept at the identity (repair.confidence_gate g)
  cv:
    models: {scale: "prior/cv/conf/fold{fold}/model.pt"}
    variants:
      floor: {set: [], methods: [identity, oracle, offset_oracle], modes: [c2f]}     # the floor, the curvature's ceiling and the offset target's (the fill moved along its normals onto the truth)
      model: {set: [], methods: [model], modes: [c2f]}
      conf05: {set: [confidence=0.5], methods: [scale], modes: [c2f]}
      conf1: {set: [confidence=1.0], methods: [scale], modes: [c2f]}
      gate03: {set: [confidence_gate=0.3], methods: [scale], modes: [c2f]}     # about the lowest fifth of the holes' snr on the val split's pairs (benchmarks/calibration.py)
    reference: "model:model/c2f"

offset_train:           # the offset network under CV (cv_offset_train, merged on base and cv_train): the same U-Net and budget, its output the offset over the ROI's length, trained on pairs_offset
  train: {curvunet: {generator: {ch: 16, max_ch: 64, levels: 4, output: offset}}}

offset_scale:           # the offset network's confidence under CV (cv_offset_conf_train): the scale preset's head fitted to a fold's offset network on pairs_offset, every other weight frozen
  train: {curvunet: {generator: {ch: 16, max_ch: 64, levels: 4, scale: true, output: offset}}}

cv_offset:              # the learned offset under CV (cv_offset_*): each fold's offset network (cv_offset_train) beside its cv_train model, one pass on Liepa's fine fill (the pairs' own input; coarse to fine would move the fill twice), alone and shrunk by its scale head (cv_offset_conf_train)
  cv:
    models: {offset: "prior/cv/offset/fold{fold}/model.pt", offset_conf: "prior/cv/offset/conf/fold{fold}/model.pt"}
    variants:
      floor: {set: [], methods: [identity, oracle, offset_oracle], modes: [c2f]}
      model: {set: [], methods: [model], modes: [c2f]}
      offset: {set: [], methods: [offset], modes: [fine]}
      offset_conf05: {set: [confidence=0.5], methods: [offset_conf], modes: [fine]}
      offset_conf1: {set: [confidence=1.0], methods: [offset_conf], modes: [fine]}
    reference: "model:model/c2f"

offset2k_train:         # the offset network's learning curve (cv_offset2k_train): cv_offset_train's run resumed from its 1,000-step checkpoint to 2,000 (the rate is constant, so this is the same run as 2,000 steps from scratch)
  train: {steps: 2000, eval_every: 500}

cv_offset2k:            # the offset's learning curve under CV (cv_offset2k_*): each fold's offset network at 1,000 and at 2,000 steps, one fine pass, against the 1,000; the 2,000 also over 4 views, shrunk by their disagreement, and with a wider context
  cv:
    models: {offset: "prior/cv/offset/fold{fold}/model.pt", offset2k: "prior/cv/offset2k/fold{fold}/model.pt"}
    variants:
      offset: {set: [], methods: [offset], modes: [fine]}
      offset2k: {set: [], methods: [offset2k], modes: [fine]}
      offset2k_v4: {set: [views=4], methods: [offset2k], modes: [fine]}     # its mean over 4 dihedral views of each image
      offset2k_v4c05: {set: [views=4, confidence=0.5], methods: [offset2k], modes: [fine]}   # ...shrunk where the views disagree (no scale head)
      offset2k_ctx2: {set: [context=2.0], methods: [offset2k], modes: [fine]}   # a context ring of twice the hole's area (1 in training): the input is scale-free, so the hole looks smaller in a wider view
    reference: "offset:offset/fine"

offset4k_train:         # ...and on to 4,000 (cv_offset4k_train, resumed from cv_offset2k_train's checkpoint): base's budget, the shipped file's
  train: {steps: 4000, eval_every: 500}

cv_offset4k:            # the learning curve's last point (cv_offset4k_*): each fold's offset network at 4,000 steps against its 1,000, also over 4 views
  cv:
    models: {offset: "prior/cv/offset/fold{fold}/model.pt", offset4k: "prior/cv/offset4k/fold{fold}/model.pt"}
    variants:
      offset: {set: [], methods: [offset], modes: [fine]}
      offset4k: {set: [], methods: [offset4k], modes: [fine]}
      offset4k_v4: {set: [views=4], methods: [offset4k], modes: [fine]}     # its mean over 4 dihedral views of each image
    reference: "offset:offset/fine"

offset8k_train:         # ...and on to 8,000 (cv_offset8k_train, resumed from cv_offset4k_train's checkpoint): twice the shipped budget
  train: {steps: 8000, eval_every: 500}

cv_offset8k:            # the learning curve's next point (cv_offset8k_*): each fold's offset network at 8,000 steps against its 4,000
  cv:
    models: {offset4k: "prior/cv/offset4k/fold{fold}/model.pt", offset8k: "prior/cv/offset8k/fold{fold}/model.pt"}
    variants:
      offset4k: {set: [], methods: [offset4k], modes: [fine]}
      offset8k: {set: [], methods: [offset8k], modes: [fine]}
    reference: "offset4k:offset4k/fine"

cv_flat:                # the flat-hole guard under CV (cv_flat_*, main CV and planar slice): repair.flat_angle 5 (the planar slice's own angle, not tuned) on the fold's curvature network, coarse to fine, and on its offset network at 2,000 steps over 4 views
  cv:
    models: {offset2k: "prior/cv/offset2k/fold{fold}/model.pt"}
    variants:
      floor: {set: [], methods: [identity], modes: [c2f]}
      model: {set: [], methods: [model], modes: [c2f]}
      model_flat: {set: [flat_angle=5.0], methods: [model], modes: [c2f]}
      offset: {set: [views=4], methods: [offset2k], modes: [fine]}
      offset_flat: {set: [views=4, flat_angle=5.0], methods: [offset2k], modes: [fine]}
    reference: "model:model/c2f"

folds:                  # cross-validation by source: a SHREC'07 class, YCB, TOSCA (both resolutions), the trimesh CAD parts, VTK, each single model: one group
  folds: {k: 3, pattern: "^(shrec07-[a-z]+|tosca|[a-z0-9]+)"}

cv_perforate:           # the cross-validation's test holes: every selected model perforated (5 holes, 2-10 % of the vertices)
  perforate: {splits: [train, val]}

cv_planar:              # the planar slice's test holes (prior/data/planar): every selected model with a flat face perforated within its flat faces, up to their sharp edges (perforate.planar_angle; a model without one is not in the slice)
  perforate: {splits: [train, val], planar_angle: 5.0}

cv_train:               # a fold's model: base's recipe (merged first) on the other folds' pairs, at a quarter of its steps
  train: {steps: 1000, eval_every: 250}

recipe:                 # training-recipe variants: merged on cv_train's (base's at 1,000 steps); at its seed 0 a fold's model differs from cv_train's only here
  anneal: {train: {schedule: cosine, lr_min: 1.0e-5}}     # the learning rate decayed to 1e-5 by a cosine instead of held at 1e-3: the last iterate's noise
  anneal_s1: {seed: 1, train: {schedule: cosine, lr_min: 1.0e-5}}     # the same at another seed: a second draw of the change (one training per fold moves all its meshes together)
  ema: {train: {ema: 0.998}}                  # weight averaging (issue 52): an exponential moving average of the weights over about the last 500 steps, what validation and model.pt use
  ema_s1: {seed: 1, train: {ema: 0.998}}      # the same at another seed: does averaging make two trainings agree per fold?

cv:                     # each fold's meshes repaired by its model: the rows scored (cv.variants), sign-tested against cv.reference
  cv:
    variants:
      floor: {set: [probe=0], methods: [identity, oracle], modes: [fine, c2f]}
      model: {set: [probe=0], methods: [model], modes: [fine, c2f]}
      gate: {set: [probe=3], methods: [model], modes: [c2f]}
      fair8: {set: [probe=0, fair_iters=8, coarse_fair_iters=4, fair_accept=false], methods: [model], modes: [c2f]}
      min_new_0: {set: [probe=0, min_new_vertices=0], methods: [model], modes: [c2f]}
    reference: "model:model/c2f"

cv_adapt:               # self-adaptation scored apart (its repairs cost about ten times the others'): each fold's meshes with and without 10 steps
  cv:
    variants:
      model: {set: [probe=0], methods: [model], modes: [c2f]}
      adapt: {set: [probe=0, adapt=10], methods: [model], modes: [c2f]}
    reference: "model:model/c2f"

cv_views:               # the prior's noise: test-time dihedral views (repair.views: 2, 4) and a scaled correction (repair.gain 0.75, 1.25, 1.5), scored apart like cv_adapt
  cv:
    variants:
      model: {set: [probe=0], methods: [model], modes: [c2f]}
      views2: {set: [probe=0, views=2], methods: [model], modes: [c2f]}
      views4: {set: [probe=0, views=4], methods: [model], modes: [c2f]}
      gain75: {set: [probe=0, gain=0.75], methods: [model], modes: [c2f]}
      gain125: {set: [probe=0, gain=1.25], methods: [model], modes: [c2f]}
      gain150: {set: [probe=0, gain=1.5], methods: [model], modes: [c2f]}
      views4_gain125: {set: [probe=0, views=4, gain=1.25], methods: [model], modes: [c2f]}
    reference: "model:model/c2f"

cv_clip:                # the prior's completion of each hole clipped to the curvature range around it (repair.clip: between the known pixels' q and 1 - q quantiles, q 0 to 0.1), scored apart like cv_views
  cv:
    variants:
      model: {set: [probe=0, clip=null], methods: [model], modes: [c2f]}     # off: the table is clip against none
      clip0: {set: [probe=0, clip=0.0], methods: [model], modes: [c2f]}
      clip02: {set: [probe=0, clip=0.02], methods: [model], modes: [c2f]}
      clip05: {set: [probe=0, clip=0.05], methods: [model], modes: [c2f]}
      clip10: {set: [probe=0, clip=0.1], methods: [model], modes: [c2f]}
    reference: "model:model/c2f"

cv_fit:                 # the deformation's fit to the prior's target: the residual target (the current curvature plus the prior's change, so the identity is Liepa exactly) and the Levenberg damping at a third and three times the default, scored apart like cv_views
  cv:
    variants:
      model: {set: [probe=0, damping=0.01], methods: [model], modes: [c2f]}     # the damping before this table chose 0.003
      residual: {set: [probe=0, target=residual, damping=0.01], methods: [model], modes: [c2f]}
      damp003: {set: [probe=0, damping=0.003], methods: [model], modes: [c2f]}
      damp03: {set: [probe=0, damping=0.03], methods: [model], modes: [c2f]}
    reference: "model:model/c2f"

cv_curve:               # the learning curve over training meshes: each fold's meshes repaired by its model (all the other folds' models), by one trained as cv_train on a share of them (cv_curve_train), and by cv_train's recipe at another seed (cv_seed_train: how far two trainings on the same meshes differ)
  cv:
    models: {model25: "prior/cv/curve/fold{fold}/f0.25/model.pt", seed1: "prior/cv/seed1/fold{fold}/model.pt"}
    variants:
      full: {set: [], methods: [model], modes: [c2f]}
      share25: {set: [], methods: [model25], modes: [c2f]}
      seed: {set: [], methods: [seed1], modes: [c2f]}     # the noise: the full share at another training seed
    reference: "full:model/c2f"

cv_recipe:              # each fold's meshes repaired by its cv_train model and by each recipe variant's (cv_recipe_train), coarse to fine at the defaults
  cv:
    models: {anneal: "prior/cv/recipe/fold{fold}/anneal/model.pt", anneal_s1: "prior/cv/recipe/fold{fold}/anneal_s1/model.pt",
             ema: "prior/cv/recipe/fold{fold}/ema/model.pt", ema_s1: "prior/cv/recipe/fold{fold}/ema_s1/model.pt"}
    variants:
      model: {set: [], methods: [model], modes: [c2f]}
      anneal: {set: [], methods: [anneal], modes: [c2f]}
      anneal_s1: {set: [], methods: [anneal_s1], modes: [c2f]}
      ema: {set: [], methods: [ema], modes: [c2f]}
      ema_s1: {set: [], methods: [ema_s1], modes: [c2f]}
    reference: "model:model/c2f"

cv_rois:                # the fairing member's CV (cv_fair_*): a fold's ROIs from the other folds' meshes, on-policy after its cv_train model's coarse pass; 5 training perforations instead of 9 for the cost
  rois: {train_seeds: [7, 8, 9, 10, 11], val_seeds: [0], on_policy: true}

cv_fair:                # the large-hole member under CV: each fold's meshes repaired by its cv_train model, by that model with its fairing member for the large holes (routed as the pack section says), and by the member for every hole
  cv:
    models: {fair: "prior/cv/fair/fold{fold}/fair.pt", fair_all: "prior/cv/fair/fold{fold}/fairing/model.pt"}
    variants:
      model: {set: [], methods: [model], modes: [c2f]}
      fair: {set: [], methods: [fair], modes: [c2f]}
      fair_all: {set: [], methods: [fair_all], modes: [c2f]}
    reference: "model:model/c2f"

cv_fair2:               # a second on-policy round under CV (cv_fair2_*): the fairing member trained again from the fold's model on the ROIs collected after the one-round member's coarse pass (fair_all, the shipped file's structure), scored against it
  cv:
    models: {fair_all: "prior/cv/fair/fold{fold}/fairing/model.pt", fair2: "prior/cv/fair/fold{fold}/fairing2/model.pt"}
    variants:
      fair_all: {set: [], methods: [fair_all], modes: [c2f]}
      fair2: {set: [], methods: [fair2], modes: [c2f]}
    reference: "fair_all:fair_all/c2f"

cv_small:               # the small-hole member under CV (cv_small_*): base fine-tuned from the fold's model on pairs_small as the small stage does (seed 0), packed for the small holes with the fairing member (fs) or the fold's model (bs) for the large, against the fairing member for every hole
  cv:
    models: {fair_all: "prior/cv/fair/fold{fold}/fairing/model.pt", fs: "prior/cv/small/fold{fold}/fs.pt", bs: "prior/cv/small/fold{fold}/bs.pt"}
    variants:
      fair_all: {set: [], methods: [fair_all], modes: [c2f]}
      fs: {set: [], methods: [fs], modes: [c2f]}
      bs: {set: [], methods: [bs], modes: [c2f]}
    reference: "fair_all:fair_all/c2f"

cv_ens:                 # ensembles of the fold's networks (cv_ens_pack: their mean prediction): the annealed recipe's two seeds, and those with cv_train's; seed averaging against the seed noise cv_recipe found
  cv:
    models: {anneal2: "prior/cv/ens/fold{fold}/anneal2.pt", all3: "prior/cv/ens/fold{fold}/all3.pt"}
    variants:
      model: {set: [], methods: [model], modes: [c2f]}
      anneal2: {set: [], methods: [anneal2], modes: [c2f]}
      all3: {set: [], methods: [all3], modes: [c2f]}
    reference: "model:model/c2f"

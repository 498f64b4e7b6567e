# The prior's recipe (docs/prior.md): `dvc repro prior/dvc.yaml` turns train-real into
# prior/curvunet.pt. Commands, params and outs by hand; the src deps are the import walk of
# each stage's entry (tests/test_dvc_deps.py checks them). --small lists one model per
# prior/params.yaml small_seeds.
stages:
  select:
    wdir: ..
    cmd: python -m stages.select --src ${source} --out prior/data/selected --reports prior/reports/select
      --preset prior/params.yaml:select
    deps:
    - stages/select.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/topology.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/viz.py
    - ${source}
    params:
    - seed
    - select
    - split
    - prior/params.yaml:
      - select
    outs:
    - prior/data/selected
    - prior/reports/select:
        cache: false
  folds:
    wdir: ..
    cmd: python -m stages.folds --src prior/data/selected --out prior/data/folds.csv --preset prior/params.yaml:folds
    deps:
    - stages/folds.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/topology.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/viz.py
    - prior/data/selected
    params:
    - seed
    - folds
    - prior/params.yaml:
      - folds
    outs:
    - prior/data/folds.csv
  pairs_base:
    wdir: ..
    cmd: python -m stages.roi_pairs --src prior/data/selected --out prior/data/pairs_base --preset prior/params.yaml:pairs_base
    deps:
    - stages/roi_pairs.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/augment.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/patches.py
    - src/srcurvann/dataset/perforate.py
    - src/srcurvann/dataset/roi_pairs.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/images
    - src/srcurvann/mesh
    - src/srcurvann/pipeline.py
    - src/srcurvann/roi
    - src/srcurvann/viz.py
    - prior/data/selected
    params:
    - seed
    - roi_pairs
    - perforate
    - repair
    - patches.image_size
    - patches.margin
    - patches.param
    - curvature
    - prior/params.yaml:
      - pairs_base
    outs:
    - prior/data/pairs_base
  pairs_small:
    wdir: ..
    cmd: python -m stages.roi_pairs --src prior/data/selected --out prior/data/pairs_small --preset prior/params.yaml:pairs_small
    deps:
    - stages/roi_pairs.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/augment.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/patches.py
    - src/srcurvann/dataset/perforate.py
    - src/srcurvann/dataset/roi_pairs.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/images
    - src/srcurvann/mesh
    - src/srcurvann/pipeline.py
    - src/srcurvann/roi
    - src/srcurvann/viz.py
    - prior/data/selected
    params:
    - seed
    - roi_pairs
    - perforate
    - repair
    - patches.image_size
    - patches.margin
    - patches.param
    - curvature
    - prior/params.yaml:
      - pairs_small
    outs:
    - prior/data/pairs_small
  base:
    wdir: ..
    cmd: python -m stages.train --arch curvunet --shards prior/data/pairs_base --out prior/models/base
      --logs prior/metrics/base --preset prior/params.yaml:base
    deps:
    - stages/train.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/seeding.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/data.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets
    - src/srcurvann/inpaint/train.py
    - src/srcurvann/pipeline.py
    - prior/data/pairs_base
    params:
    - seed
    - data.skip_corrupt
    - train
    - patches.image_size
    - patches.margin
    - patches.param
    - curvature
    - prior/params.yaml:
      - base
    outs:
    - prior/models/base:
        persist: true
    - prior/metrics/base:
        cache: false
        persist: true
  small:
    foreach: ${small_seeds}
    do:
      wdir: ..
      cmd: python -m stages.train --arch curvunet --shards prior/data/pairs_small --out prior/models/small-${item}
        --logs prior/metrics/small-${item} --preset prior/params.yaml:small seed=${item}
      deps:
      - stages/train.py
      - src/srcurvann/__init__.py
      - src/srcurvann/core/__init__.py
      - src/srcurvann/core/atomic.py
      - src/srcurvann/core/config.py
      - src/srcurvann/core/seeding.py
      - src/srcurvann/core/timings.py
      - src/srcurvann/data.py
      - src/srcurvann/images/__init__.py
      - src/srcurvann/images/colormap.py
      - src/srcurvann/images/raster.py
      - src/srcurvann/images/render.py
      - src/srcurvann/inpaint/__init__.py
      - src/srcurvann/inpaint/base.py
      - src/srcurvann/inpaint/classical.py
      - src/srcurvann/inpaint/ensemble.py
      - src/srcurvann/inpaint/factory.py
      - src/srcurvann/inpaint/learned.py
      - src/srcurvann/inpaint/modelfile.py
      - src/srcurvann/inpaint/nets
      - src/srcurvann/inpaint/train.py
      - src/srcurvann/pipeline.py
      - prior/data/pairs_small
      - prior/models/base/model.pt
      params:
      - data.skip_corrupt
      - train
      - patches.image_size
      - patches.margin
      - patches.param
      - curvature
      - prior/params.yaml:
        - small
      outs:
      - prior/models/small-${item}:
          persist: true
      - prior/metrics/small-${item}:
          cache: false
          persist: true
  draft:
    wdir: ..
    cmd: python -m stages.pack --large prior/models/base/model.pt --small prior/models/small-0/model.pt,prior/models/small-1/model.pt
      --out prior/draft.pt --preset prior/params.yaml:pack
    deps:
    - stages/pack.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets
    - src/srcurvann/pipeline.py
    - prior/models/base/model.pt
    - prior/models/small-0/model.pt
    - prior/models/small-1/model.pt
    params:
    - pack
    - prior/params.yaml:
      - pack
    outs:
    - prior/draft.pt
  rois:
    wdir: ..
    cmd: python -m stages.rois --src prior/data/selected --coarse prior/draft.pt --out prior/data/rois
      --preset prior/params.yaml:rois
    deps:
    - stages/rois.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core
    - src/srcurvann/data.py
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/perforate.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/evaluate/__init__.py
    - src/srcurvann/evaluate/metrics.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/curvature.py
    - src/srcurvann/images/parametrize.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/images/segment.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets
    - src/srcurvann/inpaint/train.py
    - src/srcurvann/inpaint/views.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/topology.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/prior
    - src/srcurvann/repair/__init__.py
    - src/srcurvann/repair/adapt.py
    - src/srcurvann/repair/attributes.py
    - src/srcurvann/repair/completion.py
    - src/srcurvann/repair/core.py
    - src/srcurvann/repair/defects.py
    - src/srcurvann/repair/deform.py
    - src/srcurvann/repair/gate.py
    - src/srcurvann/repair/hole.py
    - src/srcurvann/repair/probe.py
    - src/srcurvann/repair/run.py
    - src/srcurvann/repair/settings.py
    - src/srcurvann/repair/validate.py
    - src/srcurvann/roi
    - src/srcurvann/viz.py
    - prior/data/selected
    - prior/draft.pt
    params:
    - seed
    - rois
    - perforate
    - repair
    - patches.image_size
    - patches.margin
    - patches.param
    - curvature
    - prior/params.yaml:
      - rois
    outs:
    - prior/data/rois
  fairing:
    wdir: ..
    cmd: python -m stages.fairing --shards prior/data/rois --out prior/models/fairing --logs prior/metrics/fairing
      --preset prior/params.yaml:fairing
    deps:
    - stages/fairing.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core
    - src/srcurvann/data.py
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/perforate.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/evaluate/__init__.py
    - src/srcurvann/evaluate/metrics.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/curvature.py
    - src/srcurvann/images/parametrize.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/images/segment.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets
    - src/srcurvann/inpaint/train.py
    - src/srcurvann/inpaint/views.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/topology.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/prior
    - src/srcurvann/repair/__init__.py
    - src/srcurvann/repair/adapt.py
    - src/srcurvann/repair/attributes.py
    - src/srcurvann/repair/completion.py
    - src/srcurvann/repair/core.py
    - src/srcurvann/repair/defects.py
    - src/srcurvann/repair/deform.py
    - src/srcurvann/repair/gate.py
    - src/srcurvann/repair/hole.py
    - src/srcurvann/repair/probe.py
    - src/srcurvann/repair/run.py
    - src/srcurvann/repair/settings.py
    - src/srcurvann/repair/validate.py
    - src/srcurvann/roi
    - src/srcurvann/viz.py
    - prior/data/rois
    - prior/models/base/model.pt
    params:
    - seed
    - data.skip_corrupt
    - train
    - patches.image_size
    - patches.margin
    - patches.param
    - curvature
    - repair
    - prior/params.yaml:
      - fairing
    outs:
    - prior/models/fairing:
        persist: true
    - prior/metrics/fairing:
        cache: false
        persist: true
  pack:
    wdir: ..
    cmd: python -m stages.pack --large prior/models/fairing/model.pt --small prior/models/small-0/model.pt,prior/models/small-1/model.pt
      --out prior/curvunet.pt --preset prior/params.yaml:pack
    deps:
    - stages/pack.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets
    - src/srcurvann/pipeline.py
    - prior/models/fairing/model.pt
    - prior/models/small-0/model.pt
    - prior/models/small-1/model.pt
    params:
    - pack
    - prior/params.yaml:
      - pack
    outs:
    - prior/curvunet.pt:
        cache: false
  cv_perforate:
    wdir: ..
    cmd: python -m stages.perforate --src prior/data/selected --out prior/data/perforated --preset
      prior/params.yaml:cv_perforate
    deps:
    - stages/perforate.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/executor.py
    - src/srcurvann/core/seeding.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/perforate.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/topology.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/viz.py
    - prior/data/selected
    params:
    - seed
    - perforate
    - prior/params.yaml:
      - cv_perforate
    outs:
    - prior/data/perforated
  cv_train:
    foreach: ${cv_folds}
    do:
      wdir: ..
      cmd: python -m stages.train --arch curvunet --shards prior/data/pairs_base --folds prior/data/folds.csv
        --out prior/cv/models/fold${item} --logs prior/cv/train/fold${item} --preset prior/params.yaml:base
        --preset prior/params.yaml:cv_train folds.hold_out=${item}
      deps:
      - stages/train.py
      - src/srcurvann/__init__.py
      - src/srcurvann/core/__init__.py
      - src/srcurvann/core/atomic.py
      - src/srcurvann/core/config.py
      - src/srcurvann/core/seeding.py
      - src/srcurvann/core/timings.py
      - src/srcurvann/data.py
      - src/srcurvann/images/__init__.py
      - src/srcurvann/images/colormap.py
      - src/srcurvann/images/raster.py
      - src/srcurvann/images/render.py
      - src/srcurvann/inpaint/__init__.py
      - src/srcurvann/inpaint/base.py
      - src/srcurvann/inpaint/classical.py
      - src/srcurvann/inpaint/ensemble.py
      - src/srcurvann/inpaint/factory.py
      - src/srcurvann/inpaint/learned.py
      - src/srcurvann/inpaint/modelfile.py
      - src/srcurvann/inpaint/nets
      - src/srcurvann/inpaint/train.py
      - src/srcurvann/pipeline.py
      - prior/data/pairs_base
      - prior/data/folds.csv
      params:
      - seed
      - data.skip_corrupt
      - train
      - patches.image_size
      - patches.margin
      - patches.param
      - curvature
      - prior/params.yaml:
        - base
        - cv_train
      outs:
      - prior/cv/models/fold${item}:
          persist: true
      - prior/cv/train/fold${item}:
          cache: false
          persist: true
  cv_repair:
    foreach: ${cv_folds}
    do:
      wdir: ..
      cmd: python -m stages.cv_repair --data prior/data --folds prior/data/folds.csv --model
        prior/cv/models/fold${item}/model.pt --out prior/cv/repairs/fold-${item}.json --preset
        prior/params.yaml:cv folds.hold_out=${item}
      deps:
      - stages/cv_repair.py
      - src/srcurvann/__init__.py
      - src/srcurvann/core/__init__.py
      - src/srcurvann/core/atomic.py
      - src/srcurvann/core/config.py
      - src/srcurvann/core/executor.py
      - src/srcurvann/core/seeding.py
      - src/srcurvann/core/timings.py
      - src/srcurvann/data.py
      - src/srcurvann/dataset/__init__.py
      - src/srcurvann/dataset/clean.py
      - src/srcurvann/dataset/perforate.py
      - src/srcurvann/dataset/select.py
      - src/srcurvann/dataset/split.py
      - src/srcurvann/evaluate/__init__.py
      - src/srcurvann/evaluate/metrics.py
      - src/srcurvann/images/__init__.py
      - src/srcurvann/images/colormap.py
      - src/srcurvann/images/curvature.py
      - src/srcurvann/images/parametrize.py
      - src/srcurvann/images/raster.py
      - src/srcurvann/images/render.py
      - src/srcurvann/images/segment.py
      - src/srcurvann/inpaint/__init__.py
      - src/srcurvann/inpaint/base.py
      - src/srcurvann/inpaint/classical.py
      - src/srcurvann/inpaint/ensemble.py
      - src/srcurvann/inpaint/factory.py
      - src/srcurvann/inpaint/learned.py
      - src/srcurvann/inpaint/modelfile.py
      - src/srcurvann/inpaint/nets/__init__.py
      - src/srcurvann/inpaint/nets/aot.py
      - src/srcurvann/inpaint/nets/common.py
      - src/srcurvann/inpaint/nets/comodgan.py
      - src/srcurvann/inpaint/nets/crfill.py
      - src/srcurvann/inpaint/nets/curvunet.py
      - src/srcurvann/inpaint/nets/lama.py
      - src/srcurvann/inpaint/nets/tfill.py
      - src/srcurvann/inpaint/views.py
      - src/srcurvann/mesh/__init__.py
      - src/srcurvann/mesh/grow.py
      - src/srcurvann/mesh/io.py
      - src/srcurvann/mesh/normalize.py
      - src/srcurvann/mesh/topology.py
      - src/srcurvann/pipeline.py
      - src/srcurvann/prior/__init__.py
      - src/srcurvann/prior/cv.py
      - src/srcurvann/repair/__init__.py
      - src/srcurvann/repair/adapt.py
      - src/srcurvann/repair/attributes.py
      - src/srcurvann/repair/completion.py
      - src/srcurvann/repair/core.py
      - src/srcurvann/repair/defects.py
      - src/srcurvann/repair/deform.py
      - src/srcurvann/repair/gate.py
      - src/srcurvann/repair/hole.py
      - src/srcurvann/repair/probe.py
      - src/srcurvann/repair/ratios.py
      - src/srcurvann/repair/run.py
      - src/srcurvann/repair/settings.py
      - src/srcurvann/repair/validate.py
      - src/srcurvann/roi/__init__.py
      - src/srcurvann/roi/context.py
      - src/srcurvann/roi/fill.py
      - src/srcurvann/roi/holes.py
      - src/srcurvann/roi/image.py
      - src/srcurvann/roi/source.py
      - src/srcurvann/viz.py
      - prior/data/selected
      - prior/data/perforated
      - prior/data/folds.csv
      - prior/cv/models/fold${item}/model.pt
      params:
      - seed
      - repair
      - cv
      - run.scheduler
      - prior/params.yaml:
        - cv
      outs:
      - prior/cv/repairs/fold-${item}.json:
          cache: false
  cv_adapt:
    foreach: ${cv_folds}
    do:
      wdir: ..
      cmd: python -m stages.cv_repair --data prior/data --folds prior/data/folds.csv --model
        prior/cv/models/fold${item}/model.pt --out prior/cv/adapt/fold-${item}.json --preset
        prior/params.yaml:cv_adapt folds.hold_out=${item}
      deps:
      - stages/cv_repair.py
      - src/srcurvann/__init__.py
      - src/srcurvann/core/__init__.py
      - src/srcurvann/core/atomic.py
      - src/srcurvann/core/config.py
      - src/srcurvann/core/executor.py
      - src/srcurvann/core/seeding.py
      - src/srcurvann/core/timings.py
      - src/srcurvann/data.py
      - src/srcurvann/dataset/__init__.py
      - src/srcurvann/dataset/clean.py
      - src/srcurvann/dataset/perforate.py
      - src/srcurvann/dataset/select.py
      - src/srcurvann/dataset/split.py
      - src/srcurvann/evaluate/__init__.py
      - src/srcurvann/evaluate/metrics.py
      - src/srcurvann/images/__init__.py
      - src/srcurvann/images/colormap.py
      - src/srcurvann/images/curvature.py
      - src/srcurvann/images/parametrize.py
      - src/srcurvann/images/raster.py
      - src/srcurvann/images/render.py
      - src/srcurvann/images/segment.py
      - src/srcurvann/inpaint/__init__.py
      - src/srcurvann/inpaint/base.py
      - src/srcurvann/inpaint/classical.py
      - src/srcurvann/inpaint/ensemble.py
      - src/srcurvann/inpaint/factory.py
      - src/srcurvann/inpaint/learned.py
      - src/srcurvann/inpaint/modelfile.py
      - src/srcurvann/inpaint/nets/__init__.py
      - src/srcurvann/inpaint/nets/aot.py
      - src/srcurvann/inpaint/nets/common.py
      - src/srcurvann/inpaint/nets/comodgan.py
      - src/srcurvann/inpaint/nets/crfill.py
      - src/srcurvann/inpaint/nets/curvunet.py
      - src/srcurvann/inpaint/nets/lama.py
      - src/srcurvann/inpaint/nets/tfill.py
      - src/srcurvann/inpaint/views.py
      - src/srcurvann/mesh/__init__.py
      - src/srcurvann/mesh/grow.py
      - src/srcurvann/mesh/io.py
      - src/srcurvann/mesh/normalize.py
      - src/srcurvann/mesh/topology.py
      - src/srcurvann/pipeline.py
      - src/srcurvann/prior/__init__.py
      - src/srcurvann/prior/cv.py
      - src/srcurvann/repair/__init__.py
      - src/srcurvann/repair/adapt.py
      - src/srcurvann/repair/attributes.py
      - src/srcurvann/repair/completion.py
      - src/srcurvann/repair/core.py
      - src/srcurvann/repair/defects.py
      - src/srcurvann/repair/deform.py
      - src/srcurvann/repair/gate.py
      - src/srcurvann/repair/hole.py
      - src/srcurvann/repair/probe.py
      - src/srcurvann/repair/ratios.py
      - src/srcurvann/repair/run.py
      - src/srcurvann/repair/settings.py
      - src/srcurvann/repair/validate.py
      - src/srcurvann/roi/__init__.py
      - src/srcurvann/roi/context.py
      - src/srcurvann/roi/fill.py
      - src/srcurvann/roi/holes.py
      - src/srcurvann/roi/image.py
      - src/srcurvann/roi/source.py
      - src/srcurvann/viz.py
      - prior/data/selected
      - prior/data/perforated
      - prior/data/folds.csv
      - prior/cv/models/fold${item}/model.pt
      params:
      - seed
      - repair
      - cv
      - run.scheduler
      - prior/params.yaml:
        - cv_adapt
      outs:
      - prior/cv/adapt/fold-${item}.json:
          cache: false
  cv_table:
    wdir: ..
    cmd: python -m stages.cv_table --src prior/cv/repairs --out prior/cv/cv.json --report prior/reports/cv.md
      --preset prior/params.yaml:cv
    deps:
    - stages/cv_table.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/executor.py
    - src/srcurvann/core/seeding.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/data.py
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/perforate.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/evaluate/__init__.py
    - src/srcurvann/evaluate/metrics.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/curvature.py
    - src/srcurvann/images/parametrize.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/images/segment.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets/__init__.py
    - src/srcurvann/inpaint/nets/aot.py
    - src/srcurvann/inpaint/nets/common.py
    - src/srcurvann/inpaint/nets/comodgan.py
    - src/srcurvann/inpaint/nets/crfill.py
    - src/srcurvann/inpaint/nets/curvunet.py
    - src/srcurvann/inpaint/nets/lama.py
    - src/srcurvann/inpaint/nets/tfill.py
    - src/srcurvann/inpaint/views.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/topology.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/prior/__init__.py
    - src/srcurvann/prior/cv.py
    - src/srcurvann/repair/__init__.py
    - src/srcurvann/repair/adapt.py
    - src/srcurvann/repair/attributes.py
    - src/srcurvann/repair/completion.py
    - src/srcurvann/repair/core.py
    - src/srcurvann/repair/defects.py
    - src/srcurvann/repair/deform.py
    - src/srcurvann/repair/gate.py
    - src/srcurvann/repair/hole.py
    - src/srcurvann/repair/probe.py
    - src/srcurvann/repair/ratios.py
    - src/srcurvann/repair/run.py
    - src/srcurvann/repair/settings.py
    - src/srcurvann/repair/validate.py
    - src/srcurvann/roi/__init__.py
    - src/srcurvann/roi/context.py
    - src/srcurvann/roi/fill.py
    - src/srcurvann/roi/holes.py
    - src/srcurvann/roi/image.py
    - src/srcurvann/roi/source.py
    - src/srcurvann/viz.py
    - prior/cv/repairs
    params:
    - cv
    - prior/params.yaml:
      - cv
    metrics:
    - prior/cv/cv.json:
        cache: false
    outs:
    - prior/reports/cv.md:
        cache: false
  cv_adapt_table:
    wdir: ..
    cmd: python -m stages.cv_table --src prior/cv/adapt --out prior/cv/adapt.json --report prior/reports/cv_adapt.md
      --preset prior/params.yaml:cv_adapt
    deps:
    - stages/cv_table.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/executor.py
    - src/srcurvann/core/seeding.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/data.py
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/perforate.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/evaluate/__init__.py
    - src/srcurvann/evaluate/metrics.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/curvature.py
    - src/srcurvann/images/parametrize.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/images/segment.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets/__init__.py
    - src/srcurvann/inpaint/nets/aot.py
    - src/srcurvann/inpaint/nets/common.py
    - src/srcurvann/inpaint/nets/comodgan.py
    - src/srcurvann/inpaint/nets/crfill.py
    - src/srcurvann/inpaint/nets/curvunet.py
    - src/srcurvann/inpaint/nets/lama.py
    - src/srcurvann/inpaint/nets/tfill.py
    - src/srcurvann/inpaint/views.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/topology.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/prior/__init__.py
    - src/srcurvann/prior/cv.py
    - src/srcurvann/repair/__init__.py
    - src/srcurvann/repair/adapt.py
    - src/srcurvann/repair/attributes.py
    - src/srcurvann/repair/completion.py
    - src/srcurvann/repair/core.py
    - src/srcurvann/repair/defects.py
    - src/srcurvann/repair/deform.py
    - src/srcurvann/repair/gate.py
    - src/srcurvann/repair/hole.py
    - src/srcurvann/repair/probe.py
    - src/srcurvann/repair/ratios.py
    - src/srcurvann/repair/run.py
    - src/srcurvann/repair/settings.py
    - src/srcurvann/repair/validate.py
    - src/srcurvann/roi/__init__.py
    - src/srcurvann/roi/context.py
    - src/srcurvann/roi/fill.py
    - src/srcurvann/roi/holes.py
    - src/srcurvann/roi/image.py
    - src/srcurvann/roi/source.py
    - src/srcurvann/viz.py
    - prior/cv/adapt
    params:
    - cv
    - prior/params.yaml:
      - cv_adapt
    metrics:
    - prior/cv/adapt.json:
        cache: false
    outs:
    - prior/reports/cv_adapt.md:
        cache: false
  cv_views:
    foreach: ${cv_folds}
    do:
      wdir: ..
      cmd: python -m stages.cv_repair --data prior/data --folds prior/data/folds.csv --model
        prior/cv/models/fold${item}/model.pt --out prior/cv/views/fold-${item}.json --preset
        prior/params.yaml:cv_views folds.hold_out=${item}
      deps:
      - stages/cv_repair.py
      - src/srcurvann/__init__.py
      - src/srcurvann/core/__init__.py
      - src/srcurvann/core/atomic.py
      - src/srcurvann/core/config.py
      - src/srcurvann/core/executor.py
      - src/srcurvann/core/seeding.py
      - src/srcurvann/core/timings.py
      - src/srcurvann/data.py
      - src/srcurvann/dataset/__init__.py
      - src/srcurvann/dataset/clean.py
      - src/srcurvann/dataset/perforate.py
      - src/srcurvann/dataset/select.py
      - src/srcurvann/dataset/split.py
      - src/srcurvann/evaluate/__init__.py
      - src/srcurvann/evaluate/metrics.py
      - src/srcurvann/images/__init__.py
      - src/srcurvann/images/colormap.py
      - src/srcurvann/images/curvature.py
      - src/srcurvann/images/parametrize.py
      - src/srcurvann/images/raster.py
      - src/srcurvann/images/render.py
      - src/srcurvann/images/segment.py
      - src/srcurvann/inpaint/__init__.py
      - src/srcurvann/inpaint/base.py
      - src/srcurvann/inpaint/classical.py
      - src/srcurvann/inpaint/ensemble.py
      - src/srcurvann/inpaint/factory.py
      - src/srcurvann/inpaint/learned.py
      - src/srcurvann/inpaint/modelfile.py
      - src/srcurvann/inpaint/nets/__init__.py
      - src/srcurvann/inpaint/nets/aot.py
      - src/srcurvann/inpaint/nets/common.py
      - src/srcurvann/inpaint/nets/comodgan.py
      - src/srcurvann/inpaint/nets/crfill.py
      - src/srcurvann/inpaint/nets/curvunet.py
      - src/srcurvann/inpaint/nets/lama.py
      - src/srcurvann/inpaint/nets/tfill.py
      - src/srcurvann/inpaint/views.py
      - src/srcurvann/mesh/__init__.py
      - src/srcurvann/mesh/grow.py
      - src/srcurvann/mesh/io.py
      - src/srcurvann/mesh/normalize.py
      - src/srcurvann/mesh/topology.py
      - src/srcurvann/pipeline.py
      - src/srcurvann/prior/__init__.py
      - src/srcurvann/prior/cv.py
      - src/srcurvann/repair/__init__.py
      - src/srcurvann/repair/adapt.py
      - src/srcurvann/repair/attributes.py
      - src/srcurvann/repair/completion.py
      - src/srcurvann/repair/core.py
      - src/srcurvann/repair/defects.py
      - src/srcurvann/repair/deform.py
      - src/srcurvann/repair/gate.py
      - src/srcurvann/repair/hole.py
      - src/srcurvann/repair/probe.py
      - src/srcurvann/repair/ratios.py
      - src/srcurvann/repair/run.py
      - src/srcurvann/repair/settings.py
      - src/srcurvann/repair/validate.py
      - src/srcurvann/roi/__init__.py
      - src/srcurvann/roi/context.py
      - src/srcurvann/roi/fill.py
      - src/srcurvann/roi/holes.py
      - src/srcurvann/roi/image.py
      - src/srcurvann/roi/source.py
      - src/srcurvann/viz.py
      - prior/data/selected
      - prior/data/perforated
      - prior/data/folds.csv
      - prior/cv/models/fold${item}/model.pt
      params:
      - seed
      - repair
      - cv
      - run.scheduler
      - prior/params.yaml:
        - cv_views
      outs:
      - prior/cv/views/fold-${item}.json:
          cache: false
  cv_views_table:
    wdir: ..
    cmd: python -m stages.cv_table --src prior/cv/views --out prior/cv/views.json --report prior/reports/cv_views.md
      --preset prior/params.yaml:cv_views
    deps:
    - stages/cv_table.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/executor.py
    - src/srcurvann/core/seeding.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/data.py
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/perforate.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/evaluate/__init__.py
    - src/srcurvann/evaluate/metrics.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/curvature.py
    - src/srcurvann/images/parametrize.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/images/segment.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets/__init__.py
    - src/srcurvann/inpaint/nets/aot.py
    - src/srcurvann/inpaint/nets/common.py
    - src/srcurvann/inpaint/nets/comodgan.py
    - src/srcurvann/inpaint/nets/crfill.py
    - src/srcurvann/inpaint/nets/curvunet.py
    - src/srcurvann/inpaint/nets/lama.py
    - src/srcurvann/inpaint/nets/tfill.py
    - src/srcurvann/inpaint/views.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/topology.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/prior/__init__.py
    - src/srcurvann/prior/cv.py
    - src/srcurvann/repair/__init__.py
    - src/srcurvann/repair/adapt.py
    - src/srcurvann/repair/attributes.py
    - src/srcurvann/repair/completion.py
    - src/srcurvann/repair/core.py
    - src/srcurvann/repair/defects.py
    - src/srcurvann/repair/deform.py
    - src/srcurvann/repair/gate.py
    - src/srcurvann/repair/hole.py
    - src/srcurvann/repair/probe.py
    - src/srcurvann/repair/ratios.py
    - src/srcurvann/repair/run.py
    - src/srcurvann/repair/settings.py
    - src/srcurvann/repair/validate.py
    - src/srcurvann/roi/__init__.py
    - src/srcurvann/roi/context.py
    - src/srcurvann/roi/fill.py
    - src/srcurvann/roi/holes.py
    - src/srcurvann/roi/image.py
    - src/srcurvann/roi/source.py
    - src/srcurvann/viz.py
    - prior/cv/views
    params:
    - cv
    - prior/params.yaml:
      - cv_views
    metrics:
    - prior/cv/views.json:
        cache: false
    outs:
    - prior/reports/cv_views.md:
        cache: false
  cv_clip:
    foreach: ${cv_folds}
    do:
      wdir: ..
      cmd: python -m stages.cv_repair --data prior/data --folds prior/data/folds.csv --model
        prior/cv/models/fold${item}/model.pt --out prior/cv/clip/fold-${item}.json --preset
        prior/params.yaml:cv_clip folds.hold_out=${item}
      deps:
      - stages/cv_repair.py
      - src/srcurvann/__init__.py
      - src/srcurvann/core/__init__.py
      - src/srcurvann/core/atomic.py
      - src/srcurvann/core/config.py
      - src/srcurvann/core/executor.py
      - src/srcurvann/core/seeding.py
      - src/srcurvann/core/timings.py
      - src/srcurvann/data.py
      - src/srcurvann/dataset/__init__.py
      - src/srcurvann/dataset/clean.py
      - src/srcurvann/dataset/perforate.py
      - src/srcurvann/dataset/select.py
      - src/srcurvann/dataset/split.py
      - src/srcurvann/evaluate/__init__.py
      - src/srcurvann/evaluate/metrics.py
      - src/srcurvann/images/__init__.py
      - src/srcurvann/images/colormap.py
      - src/srcurvann/images/curvature.py
      - src/srcurvann/images/parametrize.py
      - src/srcurvann/images/raster.py
      - src/srcurvann/images/render.py
      - src/srcurvann/images/segment.py
      - src/srcurvann/inpaint/__init__.py
      - src/srcurvann/inpaint/base.py
      - src/srcurvann/inpaint/classical.py
      - src/srcurvann/inpaint/ensemble.py
      - src/srcurvann/inpaint/factory.py
      - src/srcurvann/inpaint/learned.py
      - src/srcurvann/inpaint/modelfile.py
      - src/srcurvann/inpaint/nets/__init__.py
      - src/srcurvann/inpaint/nets/aot.py
      - src/srcurvann/inpaint/nets/common.py
      - src/srcurvann/inpaint/nets/comodgan.py
      - src/srcurvann/inpaint/nets/crfill.py
      - src/srcurvann/inpaint/nets/curvunet.py
      - src/srcurvann/inpaint/nets/lama.py
      - src/srcurvann/inpaint/nets/tfill.py
      - src/srcurvann/inpaint/views.py
      - src/srcurvann/mesh/__init__.py
      - src/srcurvann/mesh/grow.py
      - src/srcurvann/mesh/io.py
      - src/srcurvann/mesh/normalize.py
      - src/srcurvann/mesh/topology.py
      - src/srcurvann/pipeline.py
      - src/srcurvann/prior/__init__.py
      - src/srcurvann/prior/cv.py
      - src/srcurvann/repair/__init__.py
      - src/srcurvann/repair/adapt.py
      - src/srcurvann/repair/attributes.py
      - src/srcurvann/repair/completion.py
      - src/srcurvann/repair/core.py
      - src/srcurvann/repair/defects.py
      - src/srcurvann/repair/deform.py
      - src/srcurvann/repair/gate.py
      - src/srcurvann/repair/hole.py
      - src/srcurvann/repair/probe.py
      - src/srcurvann/repair/ratios.py
      - src/srcurvann/repair/run.py
      - src/srcurvann/repair/settings.py
      - src/srcurvann/repair/validate.py
      - src/srcurvann/roi/__init__.py
      - src/srcurvann/roi/context.py
      - src/srcurvann/roi/fill.py
      - src/srcurvann/roi/holes.py
      - src/srcurvann/roi/image.py
      - src/srcurvann/roi/source.py
      - src/srcurvann/viz.py
      - prior/data/selected
      - prior/data/perforated
      - prior/data/folds.csv
      - prior/cv/models/fold${item}/model.pt
      params:
      - seed
      - repair
      - cv
      - run.scheduler
      - prior/params.yaml:
        - cv_clip
      outs:
      - prior/cv/clip/fold-${item}.json:
          cache: false
  cv_clip_table:
    wdir: ..
    cmd: python -m stages.cv_table --src prior/cv/clip --out prior/cv/clip.json --report prior/reports/cv_clip.md
      --preset prior/params.yaml:cv_clip
    deps:
    - stages/cv_table.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/executor.py
    - src/srcurvann/core/seeding.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/data.py
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/perforate.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/evaluate/__init__.py
    - src/srcurvann/evaluate/metrics.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/curvature.py
    - src/srcurvann/images/parametrize.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/images/segment.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets/__init__.py
    - src/srcurvann/inpaint/nets/aot.py
    - src/srcurvann/inpaint/nets/common.py
    - src/srcurvann/inpaint/nets/comodgan.py
    - src/srcurvann/inpaint/nets/crfill.py
    - src/srcurvann/inpaint/nets/curvunet.py
    - src/srcurvann/inpaint/nets/lama.py
    - src/srcurvann/inpaint/nets/tfill.py
    - src/srcurvann/inpaint/views.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/topology.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/prior/__init__.py
    - src/srcurvann/prior/cv.py
    - src/srcurvann/repair/__init__.py
    - src/srcurvann/repair/adapt.py
    - src/srcurvann/repair/attributes.py
    - src/srcurvann/repair/completion.py
    - src/srcurvann/repair/core.py
    - src/srcurvann/repair/defects.py
    - src/srcurvann/repair/deform.py
    - src/srcurvann/repair/gate.py
    - src/srcurvann/repair/hole.py
    - src/srcurvann/repair/probe.py
    - src/srcurvann/repair/ratios.py
    - src/srcurvann/repair/run.py
    - src/srcurvann/repair/settings.py
    - src/srcurvann/repair/validate.py
    - src/srcurvann/roi/__init__.py
    - src/srcurvann/roi/context.py
    - src/srcurvann/roi/fill.py
    - src/srcurvann/roi/holes.py
    - src/srcurvann/roi/image.py
    - src/srcurvann/roi/source.py
    - src/srcurvann/viz.py
    - prior/cv/clip
    params:
    - cv
    - prior/params.yaml:
      - cv_clip
    metrics:
    - prior/cv/clip.json:
        cache: false
    outs:
    - prior/reports/cv_clip.md:
        cache: false
  cv_fit:
    foreach: ${cv_folds}
    do:
      wdir: ..
      cmd: python -m stages.cv_repair --data prior/data --folds prior/data/folds.csv --model
        prior/cv/models/fold${item}/model.pt --out prior/cv/fit/fold-${item}.json --preset
        prior/params.yaml:cv_fit folds.hold_out=${item}
      deps:
      - stages/cv_repair.py
      - src/srcurvann/__init__.py
      - src/srcurvann/core/__init__.py
      - src/srcurvann/core/atomic.py
      - src/srcurvann/core/config.py
      - src/srcurvann/core/executor.py
      - src/srcurvann/core/seeding.py
      - src/srcurvann/core/timings.py
      - src/srcurvann/data.py
      - src/srcurvann/dataset/__init__.py
      - src/srcurvann/dataset/clean.py
      - src/srcurvann/dataset/perforate.py
      - src/srcurvann/dataset/select.py
      - src/srcurvann/dataset/split.py
      - src/srcurvann/evaluate/__init__.py
      - src/srcurvann/evaluate/metrics.py
      - src/srcurvann/images/__init__.py
      - src/srcurvann/images/colormap.py
      - src/srcurvann/images/curvature.py
      - src/srcurvann/images/parametrize.py
      - src/srcurvann/images/raster.py
      - src/srcurvann/images/render.py
      - src/srcurvann/images/segment.py
      - src/srcurvann/inpaint/__init__.py
      - src/srcurvann/inpaint/base.py
      - src/srcurvann/inpaint/classical.py
      - src/srcurvann/inpaint/ensemble.py
      - src/srcurvann/inpaint/factory.py
      - src/srcurvann/inpaint/learned.py
      - src/srcurvann/inpaint/modelfile.py
      - src/srcurvann/inpaint/nets/__init__.py
      - src/srcurvann/inpaint/nets/aot.py
      - src/srcurvann/inpaint/nets/common.py
      - src/srcurvann/inpaint/nets/comodgan.py
      - src/srcurvann/inpaint/nets/crfill.py
      - src/srcurvann/inpaint/nets/curvunet.py
      - src/srcurvann/inpaint/nets/lama.py
      - src/srcurvann/inpaint/nets/tfill.py
      - src/srcurvann/inpaint/views.py
      - src/srcurvann/mesh/__init__.py
      - src/srcurvann/mesh/grow.py
      - src/srcurvann/mesh/io.py
      - src/srcurvann/mesh/normalize.py
      - src/srcurvann/mesh/topology.py
      - src/srcurvann/pipeline.py
      - src/srcurvann/prior/__init__.py
      - src/srcurvann/prior/cv.py
      - src/srcurvann/repair/__init__.py
      - src/srcurvann/repair/adapt.py
      - src/srcurvann/repair/attributes.py
      - src/srcurvann/repair/completion.py
      - src/srcurvann/repair/core.py
      - src/srcurvann/repair/defects.py
      - src/srcurvann/repair/deform.py
      - src/srcurvann/repair/gate.py
      - src/srcurvann/repair/hole.py
      - src/srcurvann/repair/probe.py
      - src/srcurvann/repair/ratios.py
      - src/srcurvann/repair/run.py
      - src/srcurvann/repair/settings.py
      - src/srcurvann/repair/validate.py
      - src/srcurvann/roi/__init__.py
      - src/srcurvann/roi/context.py
      - src/srcurvann/roi/fill.py
      - src/srcurvann/roi/holes.py
      - src/srcurvann/roi/image.py
      - src/srcurvann/roi/source.py
      - src/srcurvann/viz.py
      - prior/data/selected
      - prior/data/perforated
      - prior/data/folds.csv
      - prior/cv/models/fold${item}/model.pt
      params:
      - seed
      - repair
      - cv
      - run.scheduler
      - prior/params.yaml:
        - cv_fit
      outs:
      - prior/cv/fit/fold-${item}.json:
          cache: false
  cv_fit_table:
    wdir: ..
    cmd: python -m stages.cv_table --src prior/cv/fit --out prior/cv/fit.json --report prior/reports/cv_fit.md
      --preset prior/params.yaml:cv_fit
    deps:
    - stages/cv_table.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/executor.py
    - src/srcurvann/core/seeding.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/data.py
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/perforate.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/evaluate/__init__.py
    - src/srcurvann/evaluate/metrics.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/curvature.py
    - src/srcurvann/images/parametrize.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/images/segment.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets/__init__.py
    - src/srcurvann/inpaint/nets/aot.py
    - src/srcurvann/inpaint/nets/common.py
    - src/srcurvann/inpaint/nets/comodgan.py
    - src/srcurvann/inpaint/nets/crfill.py
    - src/srcurvann/inpaint/nets/curvunet.py
    - src/srcurvann/inpaint/nets/lama.py
    - src/srcurvann/inpaint/nets/tfill.py
    - src/srcurvann/inpaint/views.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/topology.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/prior/__init__.py
    - src/srcurvann/prior/cv.py
    - src/srcurvann/repair/__init__.py
    - src/srcurvann/repair/adapt.py
    - src/srcurvann/repair/attributes.py
    - src/srcurvann/repair/completion.py
    - src/srcurvann/repair/core.py
    - src/srcurvann/repair/defects.py
    - src/srcurvann/repair/deform.py
    - src/srcurvann/repair/gate.py
    - src/srcurvann/repair/hole.py
    - src/srcurvann/repair/probe.py
    - src/srcurvann/repair/ratios.py
    - src/srcurvann/repair/run.py
    - src/srcurvann/repair/settings.py
    - src/srcurvann/repair/validate.py
    - src/srcurvann/roi/__init__.py
    - src/srcurvann/roi/context.py
    - src/srcurvann/roi/fill.py
    - src/srcurvann/roi/holes.py
    - src/srcurvann/roi/image.py
    - src/srcurvann/roi/source.py
    - src/srcurvann/viz.py
    - prior/cv/fit
    params:
    - cv
    - prior/params.yaml:
      - cv_fit
    metrics:
    - prior/cv/fit.json:
        cache: false
    outs:
    - prior/reports/cv_fit.md:
        cache: false
  cv_seed_train:
    foreach: ${cv_folds}
    do:
      wdir: ..
      cmd: python -m stages.train --arch curvunet --shards prior/data/pairs_base --folds prior/data/folds.csv
        --out prior/cv/seed${cv_seed}/fold${item} --logs prior/cv/seed${cv_seed}/train/fold${item}
        --preset prior/params.yaml:base --preset prior/params.yaml:cv_train folds.hold_out=${item}
        seed=${cv_seed}
      deps:
      - stages/train.py
      - src/srcurvann/__init__.py
      - src/srcurvann/core/__init__.py
      - src/srcurvann/core/atomic.py
      - src/srcurvann/core/config.py
      - src/srcurvann/core/seeding.py
      - src/srcurvann/core/timings.py
      - src/srcurvann/data.py
      - src/srcurvann/images/__init__.py
      - src/srcurvann/images/colormap.py
      - src/srcurvann/images/raster.py
      - src/srcurvann/images/render.py
      - src/srcurvann/inpaint/__init__.py
      - src/srcurvann/inpaint/base.py
      - src/srcurvann/inpaint/classical.py
      - src/srcurvann/inpaint/ensemble.py
      - src/srcurvann/inpaint/factory.py
      - src/srcurvann/inpaint/learned.py
      - src/srcurvann/inpaint/modelfile.py
      - src/srcurvann/inpaint/nets
      - src/srcurvann/inpaint/train.py
      - src/srcurvann/pipeline.py
      - prior/data/pairs_base
      - prior/data/folds.csv
      params:
      - seed
      - data.skip_corrupt
      - train
      - patches.image_size
      - patches.margin
      - patches.param
      - curvature
      - prior/params.yaml:
        - base
        - cv_train
      outs:
      - prior/cv/seed${cv_seed}/fold${item}:
          persist: true
      - prior/cv/seed${cv_seed}/train/fold${item}:
          cache: false
          persist: true
  cv_curve_train:
    matrix:
      fold: ${cv_folds}
      fraction: ${cv_fractions}
    wdir: ..
    cmd: python -m stages.train --arch curvunet --shards prior/data/pairs_base --folds prior/data/folds.csv
      --out prior/cv/curve/fold${item.fold}/f${item.fraction} --logs prior/cv/curve/train/fold${item.fold}-f${item.fraction}
      --preset prior/params.yaml:base --preset prior/params.yaml:cv_train folds.hold_out=${item.fold}
      folds.train_fraction=${item.fraction}
    deps:
    - stages/train.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/seeding.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/data.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets
    - src/srcurvann/inpaint/train.py
    - src/srcurvann/pipeline.py
    - prior/data/pairs_base
    - prior/data/folds.csv
    params:
    - seed
    - data.skip_corrupt
    - train
    - patches.image_size
    - patches.margin
    - patches.param
    - curvature
    - prior/params.yaml:
      - base
      - cv_train
    outs:
    - prior/cv/curve/fold${item.fold}/f${item.fraction}:
        persist: true
    - prior/cv/curve/train/fold${item.fold}-f${item.fraction}:
        cache: false
        persist: true
  cv_curve_repair:
    foreach: ${cv_folds}
    do:
      wdir: ..
      cmd: python -m stages.cv_repair --data prior/data --folds prior/data/folds.csv --model
        prior/cv/models/fold${item}/model.pt --out prior/cv/curve/repairs/fold-${item}.json --preset
        prior/params.yaml:cv_curve folds.hold_out=${item}
      deps:
      - stages/cv_repair.py
      - src/srcurvann/__init__.py
      - src/srcurvann/core/__init__.py
      - src/srcurvann/core/atomic.py
      - src/srcurvann/core/config.py
      - src/srcurvann/core/executor.py
      - src/srcurvann/core/seeding.py
      - src/srcurvann/core/timings.py
      - src/srcurvann/data.py
      - src/srcurvann/dataset/__init__.py
      - src/srcurvann/dataset/clean.py
      - src/srcurvann/dataset/perforate.py
      - src/srcurvann/dataset/select.py
      - src/srcurvann/dataset/split.py
      - src/srcurvann/evaluate/__init__.py
      - src/srcurvann/evaluate/metrics.py
      - src/srcurvann/images/__init__.py
      - src/srcurvann/images/colormap.py
      - src/srcurvann/images/curvature.py
      - src/srcurvann/images/parametrize.py
      - src/srcurvann/images/raster.py
      - src/srcurvann/images/render.py
      - src/srcurvann/images/segment.py
      - src/srcurvann/inpaint/__init__.py
      - src/srcurvann/inpaint/base.py
      - src/srcurvann/inpaint/classical.py
      - src/srcurvann/inpaint/ensemble.py
      - src/srcurvann/inpaint/factory.py
      - src/srcurvann/inpaint/learned.py
      - src/srcurvann/inpaint/modelfile.py
      - src/srcurvann/inpaint/nets/__init__.py
      - src/srcurvann/inpaint/nets/aot.py
      - src/srcurvann/inpaint/nets/common.py
      - src/srcurvann/inpaint/nets/comodgan.py
      - src/srcurvann/inpaint/nets/crfill.py
      - src/srcurvann/inpaint/nets/curvunet.py
      - src/srcurvann/inpaint/nets/lama.py
      - src/srcurvann/inpaint/nets/tfill.py
      - src/srcurvann/inpaint/views.py
      - src/srcurvann/mesh/__init__.py
      - src/srcurvann/mesh/grow.py
      - src/srcurvann/mesh/io.py
      - src/srcurvann/mesh/normalize.py
      - src/srcurvann/mesh/topology.py
      - src/srcurvann/pipeline.py
      - src/srcurvann/prior/__init__.py
      - src/srcurvann/prior/cv.py
      - src/srcurvann/repair/__init__.py
      - src/srcurvann/repair/adapt.py
      - src/srcurvann/repair/attributes.py
      - src/srcurvann/repair/completion.py
      - src/srcurvann/repair/core.py
      - src/srcurvann/repair/defects.py
      - src/srcurvann/repair/deform.py
      - src/srcurvann/repair/gate.py
      - src/srcurvann/repair/hole.py
      - src/srcurvann/repair/probe.py
      - src/srcurvann/repair/ratios.py
      - src/srcurvann/repair/run.py
      - src/srcurvann/repair/settings.py
      - src/srcurvann/repair/validate.py
      - src/srcurvann/roi/__init__.py
      - src/srcurvann/roi/context.py
      - src/srcurvann/roi/fill.py
      - src/srcurvann/roi/holes.py
      - src/srcurvann/roi/image.py
      - src/srcurvann/roi/source.py
      - src/srcurvann/viz.py
      - prior/data/selected
      - prior/data/perforated
      - prior/data/folds.csv
      - prior/cv/models/fold${item}/model.pt
      - prior/cv/curve/fold${item}
      - prior/cv/seed${cv_seed}/fold${item}/model.pt
      params:
      - seed
      - repair
      - cv
      - run.scheduler
      - prior/params.yaml:
        - cv_curve
      outs:
      - prior/cv/curve/repairs/fold-${item}.json:
          cache: false
  cv_curve_table:
    wdir: ..
    cmd: python -m stages.cv_table --src prior/cv/curve/repairs --out prior/cv/curve.json --report prior/reports/cv_curve.md
      --preset prior/params.yaml:cv_curve
    deps:
    - stages/cv_table.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/executor.py
    - src/srcurvann/core/seeding.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/data.py
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/perforate.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/evaluate/__init__.py
    - src/srcurvann/evaluate/metrics.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/curvature.py
    - src/srcurvann/images/parametrize.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/images/segment.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets/__init__.py
    - src/srcurvann/inpaint/nets/aot.py
    - src/srcurvann/inpaint/nets/common.py
    - src/srcurvann/inpaint/nets/comodgan.py
    - src/srcurvann/inpaint/nets/crfill.py
    - src/srcurvann/inpaint/nets/curvunet.py
    - src/srcurvann/inpaint/nets/lama.py
    - src/srcurvann/inpaint/nets/tfill.py
    - src/srcurvann/inpaint/views.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/topology.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/prior/__init__.py
    - src/srcurvann/prior/cv.py
    - src/srcurvann/repair/__init__.py
    - src/srcurvann/repair/adapt.py
    - src/srcurvann/repair/attributes.py
    - src/srcurvann/repair/completion.py
    - src/srcurvann/repair/core.py
    - src/srcurvann/repair/defects.py
    - src/srcurvann/repair/deform.py
    - src/srcurvann/repair/gate.py
    - src/srcurvann/repair/hole.py
    - src/srcurvann/repair/probe.py
    - src/srcurvann/repair/ratios.py
    - src/srcurvann/repair/run.py
    - src/srcurvann/repair/settings.py
    - src/srcurvann/repair/validate.py
    - src/srcurvann/roi/__init__.py
    - src/srcurvann/roi/context.py
    - src/srcurvann/roi/fill.py
    - src/srcurvann/roi/holes.py
    - src/srcurvann/roi/image.py
    - src/srcurvann/roi/source.py
    - src/srcurvann/viz.py
    - prior/cv/curve/repairs
    params:
    - cv
    - prior/params.yaml:
      - cv_curve
    metrics:
    - prior/cv/curve.json:
        cache: false
    outs:
    - prior/reports/cv_curve.md:
        cache: false
  cv_recipe_train:
    matrix:
      fold: ${cv_folds}
      recipe: ${cv_recipes}
    wdir: ..
    cmd: python -m stages.train --arch curvunet --shards prior/data/pairs_base --folds prior/data/folds.csv
      --out prior/cv/recipe/fold${item.fold}/${item.recipe} --logs prior/cv/recipe/train/fold${item.fold}-${item.recipe}
      --preset prior/params.yaml:base --preset prior/params.yaml:cv_train --preset prior/params.yaml:recipe.${item.recipe}
      folds.hold_out=${item.fold}
    deps:
    - stages/train.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/seeding.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/data.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets
    - src/srcurvann/inpaint/train.py
    - src/srcurvann/pipeline.py
    - prior/data/pairs_base
    - prior/data/folds.csv
    params:
    - seed
    - data.skip_corrupt
    - train
    - patches.image_size
    - patches.margin
    - patches.param
    - curvature
    - prior/params.yaml:
      - base
      - cv_train
      - recipe
    outs:
    - prior/cv/recipe/fold${item.fold}/${item.recipe}:
        persist: true
    - prior/cv/recipe/train/fold${item.fold}-${item.recipe}:
        cache: false
        persist: true
  cv_recipe_repair:
    foreach: ${cv_folds}
    do:
      wdir: ..
      cmd: python -m stages.cv_repair --data prior/data --folds prior/data/folds.csv --model
        prior/cv/models/fold${item}/model.pt --out prior/cv/recipe/repairs/fold-${item}.json --preset
        prior/params.yaml:cv_recipe folds.hold_out=${item}
      deps:
      - stages/cv_repair.py
      - src/srcurvann/__init__.py
      - src/srcurvann/core/__init__.py
      - src/srcurvann/core/atomic.py
      - src/srcurvann/core/config.py
      - src/srcurvann/core/executor.py
      - src/srcurvann/core/seeding.py
      - src/srcurvann/core/timings.py
      - src/srcurvann/data.py
      - src/srcurvann/dataset/__init__.py
      - src/srcurvann/dataset/clean.py
      - src/srcurvann/dataset/perforate.py
      - src/srcurvann/dataset/select.py
      - src/srcurvann/dataset/split.py
      - src/srcurvann/evaluate/__init__.py
      - src/srcurvann/evaluate/metrics.py
      - src/srcurvann/images/__init__.py
      - src/srcurvann/images/colormap.py
      - src/srcurvann/images/curvature.py
      - src/srcurvann/images/parametrize.py
      - src/srcurvann/images/raster.py
      - src/srcurvann/images/render.py
      - src/srcurvann/images/segment.py
      - src/srcurvann/inpaint/__init__.py
      - src/srcurvann/inpaint/base.py
      - src/srcurvann/inpaint/classical.py
      - src/srcurvann/inpaint/ensemble.py
      - src/srcurvann/inpaint/factory.py
      - src/srcurvann/inpaint/learned.py
      - src/srcurvann/inpaint/modelfile.py
      - src/srcurvann/inpaint/nets/__init__.py
      - src/srcurvann/inpaint/nets/aot.py
      - src/srcurvann/inpaint/nets/common.py
      - src/srcurvann/inpaint/nets/comodgan.py
      - src/srcurvann/inpaint/nets/crfill.py
      - src/srcurvann/inpaint/nets/curvunet.py
      - src/srcurvann/inpaint/nets/lama.py
      - src/srcurvann/inpaint/nets/tfill.py
      - src/srcurvann/inpaint/views.py
      - src/srcurvann/mesh/__init__.py
      - src/srcurvann/mesh/grow.py
      - src/srcurvann/mesh/io.py
      - src/srcurvann/mesh/normalize.py
      - src/srcurvann/mesh/topology.py
      - src/srcurvann/pipeline.py
      - src/srcurvann/prior/__init__.py
      - src/srcurvann/prior/cv.py
      - src/srcurvann/repair/__init__.py
      - src/srcurvann/repair/adapt.py
      - src/srcurvann/repair/attributes.py
      - src/srcurvann/repair/completion.py
      - src/srcurvann/repair/core.py
      - src/srcurvann/repair/defects.py
      - src/srcurvann/repair/deform.py
      - src/srcurvann/repair/gate.py
      - src/srcurvann/repair/hole.py
      - src/srcurvann/repair/probe.py
      - src/srcurvann/repair/ratios.py
      - src/srcurvann/repair/run.py
      - src/srcurvann/repair/settings.py
      - src/srcurvann/repair/validate.py
      - src/srcurvann/roi/__init__.py
      - src/srcurvann/roi/context.py
      - src/srcurvann/roi/fill.py
      - src/srcurvann/roi/holes.py
      - src/srcurvann/roi/image.py
      - src/srcurvann/roi/source.py
      - src/srcurvann/viz.py
      - prior/data/selected
      - prior/data/perforated
      - prior/data/folds.csv
      - prior/cv/models/fold${item}/model.pt
      - prior/cv/recipe/fold${item}
      params:
      - seed
      - repair
      - cv
      - run.scheduler
      - prior/params.yaml:
        - cv_recipe
      outs:
      - prior/cv/recipe/repairs/fold-${item}.json:
          cache: false
  cv_recipe_table:
    wdir: ..
    cmd: python -m stages.cv_table --src prior/cv/recipe/repairs --out prior/cv/recipe.json --report prior/reports/cv_recipe.md
      --preset prior/params.yaml:cv_recipe
    deps:
    - stages/cv_table.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/executor.py
    - src/srcurvann/core/seeding.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/data.py
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/perforate.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/evaluate/__init__.py
    - src/srcurvann/evaluate/metrics.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/curvature.py
    - src/srcurvann/images/parametrize.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/images/segment.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets/__init__.py
    - src/srcurvann/inpaint/nets/aot.py
    - src/srcurvann/inpaint/nets/common.py
    - src/srcurvann/inpaint/nets/comodgan.py
    - src/srcurvann/inpaint/nets/crfill.py
    - src/srcurvann/inpaint/nets/curvunet.py
    - src/srcurvann/inpaint/nets/lama.py
    - src/srcurvann/inpaint/nets/tfill.py
    - src/srcurvann/inpaint/views.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/topology.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/prior/__init__.py
    - src/srcurvann/prior/cv.py
    - src/srcurvann/repair/__init__.py
    - src/srcurvann/repair/adapt.py
    - src/srcurvann/repair/attributes.py
    - src/srcurvann/repair/completion.py
    - src/srcurvann/repair/core.py
    - src/srcurvann/repair/defects.py
    - src/srcurvann/repair/deform.py
    - src/srcurvann/repair/gate.py
    - src/srcurvann/repair/hole.py
    - src/srcurvann/repair/probe.py
    - src/srcurvann/repair/ratios.py
    - src/srcurvann/repair/run.py
    - src/srcurvann/repair/settings.py
    - src/srcurvann/repair/validate.py
    - src/srcurvann/roi/__init__.py
    - src/srcurvann/roi/context.py
    - src/srcurvann/roi/fill.py
    - src/srcurvann/roi/holes.py
    - src/srcurvann/roi/image.py
    - src/srcurvann/roi/source.py
    - src/srcurvann/viz.py
    - prior/cv/recipe/repairs
    params:
    - cv
    - prior/params.yaml:
      - cv_recipe
    metrics:
    - prior/cv/recipe.json:
        cache: false
    outs:
    - prior/reports/cv_recipe.md:
        cache: false

  cv_ens_pack:
    foreach: ${cv_folds}
    do:
      wdir: ..
      cmd: python -m stages.pack --large prior/cv/recipe/fold${item}/anneal/model.pt,prior/cv/recipe/fold${item}/anneal_s1/model.pt
        --out prior/cv/ens/fold${item}/anneal2.pt --preset prior/params.yaml:pack && python -m stages.pack
        --large prior/cv/models/fold${item}/model.pt,prior/cv/recipe/fold${item}/anneal/model.pt,prior/cv/recipe/fold${item}/anneal_s1/model.pt
        --out prior/cv/ens/fold${item}/all3.pt --preset prior/params.yaml:pack
      deps:
      - stages/pack.py
      - src/srcurvann/__init__.py
      - src/srcurvann/core/__init__.py
      - src/srcurvann/core/atomic.py
      - src/srcurvann/core/config.py
      - src/srcurvann/core/timings.py
      - src/srcurvann/images/__init__.py
      - src/srcurvann/images/colormap.py
      - src/srcurvann/images/raster.py
      - src/srcurvann/images/render.py
      - src/srcurvann/inpaint/__init__.py
      - src/srcurvann/inpaint/base.py
      - src/srcurvann/inpaint/classical.py
      - src/srcurvann/inpaint/ensemble.py
      - src/srcurvann/inpaint/factory.py
      - src/srcurvann/inpaint/learned.py
      - src/srcurvann/inpaint/modelfile.py
      - src/srcurvann/inpaint/nets
      - src/srcurvann/pipeline.py
      - prior/cv/models/fold${item}/model.pt
      - prior/cv/recipe/fold${item}
      params:
      - pack
      - prior/params.yaml:
        - pack
      outs:
      - prior/cv/ens/fold${item}/anneal2.pt:
          cache: false
      - prior/cv/ens/fold${item}/all3.pt:
          cache: false
  cv_ens_repair:
    foreach: ${cv_folds}
    do:
      wdir: ..
      cmd: python -m stages.cv_repair --data prior/data --folds prior/data/folds.csv --model
        prior/cv/models/fold${item}/model.pt --out prior/cv/ens/repairs/fold-${item}.json --preset
        prior/params.yaml:cv_ens folds.hold_out=${item}
      deps:
      - stages/cv_repair.py
      - src/srcurvann/__init__.py
      - src/srcurvann/core/__init__.py
      - src/srcurvann/core/atomic.py
      - src/srcurvann/core/config.py
      - src/srcurvann/core/executor.py
      - src/srcurvann/core/seeding.py
      - src/srcurvann/core/timings.py
      - src/srcurvann/data.py
      - src/srcurvann/dataset/__init__.py
      - src/srcurvann/dataset/clean.py
      - src/srcurvann/dataset/perforate.py
      - src/srcurvann/dataset/select.py
      - src/srcurvann/dataset/split.py
      - src/srcurvann/evaluate/__init__.py
      - src/srcurvann/evaluate/metrics.py
      - src/srcurvann/images/__init__.py
      - src/srcurvann/images/colormap.py
      - src/srcurvann/images/curvature.py
      - src/srcurvann/images/parametrize.py
      - src/srcurvann/images/raster.py
      - src/srcurvann/images/render.py
      - src/srcurvann/images/segment.py
      - src/srcurvann/inpaint/__init__.py
      - src/srcurvann/inpaint/base.py
      - src/srcurvann/inpaint/classical.py
      - src/srcurvann/inpaint/ensemble.py
      - src/srcurvann/inpaint/factory.py
      - src/srcurvann/inpaint/learned.py
      - src/srcurvann/inpaint/modelfile.py
      - src/srcurvann/inpaint/nets/__init__.py
      - src/srcurvann/inpaint/nets/aot.py
      - src/srcurvann/inpaint/nets/common.py
      - src/srcurvann/inpaint/nets/comodgan.py
      - src/srcurvann/inpaint/nets/crfill.py
      - src/srcurvann/inpaint/nets/curvunet.py
      - src/srcurvann/inpaint/nets/lama.py
      - src/srcurvann/inpaint/nets/tfill.py
      - src/srcurvann/inpaint/views.py
      - src/srcurvann/mesh/__init__.py
      - src/srcurvann/mesh/grow.py
      - src/srcurvann/mesh/io.py
      - src/srcurvann/mesh/normalize.py
      - src/srcurvann/mesh/topology.py
      - src/srcurvann/pipeline.py
      - src/srcurvann/prior/__init__.py
      - src/srcurvann/prior/cv.py
      - src/srcurvann/repair/__init__.py
      - src/srcurvann/repair/adapt.py
      - src/srcurvann/repair/attributes.py
      - src/srcurvann/repair/completion.py
      - src/srcurvann/repair/core.py
      - src/srcurvann/repair/defects.py
      - src/srcurvann/repair/deform.py
      - src/srcurvann/repair/gate.py
      - src/srcurvann/repair/hole.py
      - src/srcurvann/repair/probe.py
      - src/srcurvann/repair/ratios.py
      - src/srcurvann/repair/run.py
      - src/srcurvann/repair/settings.py
      - src/srcurvann/repair/validate.py
      - src/srcurvann/roi/__init__.py
      - src/srcurvann/roi/context.py
      - src/srcurvann/roi/fill.py
      - src/srcurvann/roi/holes.py
      - src/srcurvann/roi/image.py
      - src/srcurvann/roi/source.py
      - src/srcurvann/viz.py
      - prior/data/selected
      - prior/data/perforated
      - prior/data/folds.csv
      - prior/cv/models/fold${item}/model.pt
      - prior/cv/ens/fold${item}/anneal2.pt
      - prior/cv/ens/fold${item}/all3.pt
      params:
      - seed
      - repair
      - cv
      - run.scheduler
      - prior/params.yaml:
        - cv_ens
      outs:
      - prior/cv/ens/repairs/fold-${item}.json:
          cache: false
  cv_ens_table:
    wdir: ..
    cmd: python -m stages.cv_table --src prior/cv/ens/repairs --out prior/cv/ens.json --report prior/reports/cv_ens.md
      --preset prior/params.yaml:cv_ens
    deps:
    - stages/cv_table.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/executor.py
    - src/srcurvann/core/seeding.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/data.py
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/perforate.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/evaluate/__init__.py
    - src/srcurvann/evaluate/metrics.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/curvature.py
    - src/srcurvann/images/parametrize.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/images/segment.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets/__init__.py
    - src/srcurvann/inpaint/nets/aot.py
    - src/srcurvann/inpaint/nets/common.py
    - src/srcurvann/inpaint/nets/comodgan.py
    - src/srcurvann/inpaint/nets/crfill.py
    - src/srcurvann/inpaint/nets/curvunet.py
    - src/srcurvann/inpaint/nets/lama.py
    - src/srcurvann/inpaint/nets/tfill.py
    - src/srcurvann/inpaint/views.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/topology.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/prior/__init__.py
    - src/srcurvann/prior/cv.py
    - src/srcurvann/repair/__init__.py
    - src/srcurvann/repair/adapt.py
    - src/srcurvann/repair/attributes.py
    - src/srcurvann/repair/completion.py
    - src/srcurvann/repair/core.py
    - src/srcurvann/repair/defects.py
    - src/srcurvann/repair/deform.py
    - src/srcurvann/repair/gate.py
    - src/srcurvann/repair/hole.py
    - src/srcurvann/repair/probe.py
    - src/srcurvann/repair/ratios.py
    - src/srcurvann/repair/run.py
    - src/srcurvann/repair/settings.py
    - src/srcurvann/repair/validate.py
    - src/srcurvann/roi/__init__.py
    - src/srcurvann/roi/context.py
    - src/srcurvann/roi/fill.py
    - src/srcurvann/roi/holes.py
    - src/srcurvann/roi/image.py
    - src/srcurvann/roi/source.py
    - src/srcurvann/viz.py
    - prior/cv/ens/repairs
    params:
    - cv
    - prior/params.yaml:
      - cv_ens
    metrics:
    - prior/cv/ens.json:
        cache: false
    outs:
    - prior/reports/cv_ens.md:
        cache: false

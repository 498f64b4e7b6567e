# The prior's recipe (docs/prior.md): `dvc repro prior/dvc.yaml` turns train-real into
# prior/curvunet.pt. Commands, params and outs by hand; the src deps are the import walk of
# each stage's entry (tests/test_dvc_deps.py checks them). The shipped file is the fairing
# member alone, for every hole: the small-hole members lost under cross-validation (cv_small).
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
    - src/srcurvann/mesh/texture.py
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
    - src/srcurvann/mesh/texture.py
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
  pairs_offset:
    wdir: ..
    cmd: python -m stages.roi_pairs --src prior/data/selected --out prior/data/pairs_offset --preset prior/params.yaml:pairs_offset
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
      - pairs_offset
    outs:
    - prior/data/pairs_offset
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
    - src/srcurvann/core/extras.py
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
    - src/srcurvann/viz.py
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
  offset:
    wdir: ..
    cmd: python -m stages.train --arch curvunet --shards prior/data/pairs_offset --out prior/models/offset
      --logs prior/metrics/offset --preset prior/params.yaml:base --preset prior/params.yaml:offset_train
    deps:
    - stages/train.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/extras.py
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
    - src/srcurvann/viz.py
    - prior/data/pairs_offset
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
      - offset_train
    outs:
    - prior/models/offset:
        persist: true
    - prior/metrics/offset:
        cache: false
        persist: true
  rois:
    wdir: ..
    cmd: python -m stages.rois --src prior/data/selected --coarse prior/models/base/model.pt --out prior/data/rois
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
    - src/srcurvann/mesh/texture.py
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
    - src/srcurvann/repair/parts.py
    - src/srcurvann/repair/resolve.py
    - src/srcurvann/repair/surface.py
    - src/srcurvann/repair/join.py
    - src/srcurvann/repair/validate.py
    - src/srcurvann/roi
    - src/srcurvann/viz.py
    - prior/data/selected
    - prior/models/base/model.pt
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
    - src/srcurvann/mesh/texture.py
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
    - src/srcurvann/repair/parts.py
    - src/srcurvann/repair/resolve.py
    - src/srcurvann/repair/surface.py
    - src/srcurvann/repair/join.py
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
    cmd: python -m stages.pack --large prior/models/fairing/model.pt
      --out prior/curvunet.pt --preset prior/params.yaml:pack
    deps:
    - stages/pack.py
    - src/srcurvann/__init__.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/extras.py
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
    - src/srcurvann/viz.py
    - prior/models/fairing/model.pt
    params:
    - pack
    - prior/params.yaml:
      - pack
    outs:
    - prior/curvunet.pt:
        cache: false

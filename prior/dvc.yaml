# The prior's recipe (docs/prior.md): `dvc repro prior/dvc.yaml` turns train-real into
# prior/curvunet.pt. Commands, params and outs by hand; the src deps are the import walk of
# each stage's entry (tests/test_dvc_deps.py checks them). The shipped file is the offset
# network alone (4,000 steps on pairs_offset, 4 dihedral views at repair time): under
# cross-validation it won every fold against the fairing member it replaces (cv_offset4k,
# cv_fair; docs/prior.md). pairs_base and folds are the CV's inputs (prior/crossval/dvc.yaml).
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
  pack:
    wdir: ..
    cmd: python -m stages.pack --large prior/models/offset/model.pt
      --out prior/curvunet.pt --preset prior/params.yaml:pack_offset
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
    - prior/models/offset/model.pt
    params:
    - pack
    - prior/params.yaml:
      - pack_offset
    outs:
    - prior/curvunet.pt:
        cache: false

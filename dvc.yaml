# The pipeline. Values come from params.yaml (`run:` is machine settings and deliberately
# tracked by no stage); paths are written here and passed to the stage scripts.
stages:
  generate:
    cmd: python -m stages.generate --out data/synthetic
    deps:
    - stages/generate.py
    - src/srcurvann/__init__.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/core
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/synthetic.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/texture.py
    - src/srcurvann/mesh/topology.py
    params:
    - data.synthetic
    outs:
    - data/synthetic
  select:
    cmd: python -m stages.select --src ${data.source} --out data/selected --reports reports/select
    deps:
    - stages/select.py
    - src/srcurvann/__init__.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/viz.py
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
    - ${data.source}
    params:
    - seed
    - data.source
    - select
    - split
    outs:
    - data/selected
    - reports/select/polygons.png:
        cache: false
    plots:
    - reports/select/polygons.csv:
        x: models
        y: bin
        template: bar_horizontal
        cache: false
  perforate:
    cmd: python -m stages.perforate --src data/selected --out data/perforated
    deps:
    - stages/perforate.py
    - src/srcurvann/__init__.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/viz.py
    - src/srcurvann/core
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/perforate.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/texture.py
    - src/srcurvann/mesh/topology.py
    - data/selected
    params:
    - seed
    - perforate
    outs:
    - data/perforated
  patches:
    cmd: python -m stages.patches --src data/selected --out data/patches --reports reports/patches
    deps:
    - stages/patches.py
    - src/srcurvann/__init__.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/viz.py
    - src/srcurvann/core
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/patches.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/images
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/texture.py
    - src/srcurvann/mesh/topology.py
    - data/selected
    params:
    - seed
    - curvature
    - patches
    - masks
    outs:
    - data/patches
    - reports/patches/contact.png:
        cache: false
  augment:
    cmd: python -m stages.augment --src data/patches --out data/shards
    deps:
    - stages/augment.py
    - src/srcurvann/__init__.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/viz.py
    - src/srcurvann/core
    - src/srcurvann/dataset/__init__.py
    - src/srcurvann/dataset/augment.py
    - src/srcurvann/dataset/clean.py
    - src/srcurvann/dataset/patches.py
    - src/srcurvann/dataset/select.py
    - src/srcurvann/dataset/split.py
    - src/srcurvann/images
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/texture.py
    - src/srcurvann/mesh/topology.py
    - data/patches
    params:
    - seed
    - augment
    outs:
    - data/shards
  roi_pairs:
    cmd: python -m stages.roi_pairs --src data/selected --out data/roi_pairs
    deps:
    - stages/roi_pairs.py
    - src/srcurvann/__init__.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/viz.py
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
    - src/srcurvann/roi
    - data/selected
    params:
    - seed
    - roi_pairs
    - perforate
    - repair
    - patches.image_size
    - patches.margin
    - patches.param
    - curvature
    outs:
    - data/roi_pairs
  train_prior:
    cmd: python -m stages.train --arch curvunet --shards data/roi_pairs --out models/curvunet --logs metrics/train/curvunet
    deps:
    - stages/train.py
    - src/srcurvann/__init__.py
    - src/srcurvann/data.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/extras.py
    - src/srcurvann/core/seeding.py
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
    - src/srcurvann/inpaint/train.py
    - src/srcurvann/inpaint/nets
    - src/srcurvann/models/curvunet.pt
    - src/srcurvann/viz.py
    - data/roi_pairs
    params:
    - seed
    - data.skip_corrupt
    - train.steps
    - train.batch_size
    - train.lr
    - train.betas
    - train.loss
    - train.shuffle_buffer
    - train.eval_every
    - train.eval_batches
    - train.init_from
    - train.amp
    - train.curvunet
    - patches.image_size
    - patches.margin
    - patches.param
    - curvature
    outs:
    - models/curvunet:
        persist: true
    - metrics/train/curvunet:
        cache: false
        persist: true
  train:
    foreach: ${train.archs}
    do:
      cmd: python -m stages.train --arch ${item} --shards data/shards --out models/${item} --logs metrics/train/${item}
      deps:
      - stages/train.py
      - src/srcurvann/__init__.py
      - src/srcurvann/data.py
      - src/srcurvann/pipeline.py
      - src/srcurvann/core/__init__.py
      - src/srcurvann/core/atomic.py
      - src/srcurvann/core/config.py
      - src/srcurvann/core/extras.py
      - src/srcurvann/core/seeding.py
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
      - src/srcurvann/inpaint/train.py
      - src/srcurvann/inpaint/nets
      - src/srcurvann/models/${item}.pt
      - src/srcurvann/viz.py
      - data/shards
      params:
      - seed
      - data.skip_corrupt
      - train.steps
      - train.batch_size
      - train.lr
      - train.lr_d
      - train.betas
      - train.loss
      - train.perceptual_weights
      - train.shuffle_buffer
      - train.eval_every
      - train.eval_batches
      - train.init_from
      - train.amp
      - train.${item}
      - patches.image_size
      - patches.margin
      - patches.param
      - curvature
      outs:
      - models/${item}:
          persist: true
      - metrics/train/${item}:
          cache: false
          persist: true
  evaluate_images:
    cmd: python -m stages.evaluate_images --shards data/shards --models models --out metrics/inpainting.json
      --report reports/inpainting.md
    deps:
    - stages/evaluate_images.py
    - src/srcurvann/__init__.py
    - src/srcurvann/data.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/extras.py
    - src/srcurvann/core/seeding.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/images/__init__.py
    - src/srcurvann/images/colormap.py
    - src/srcurvann/images/raster.py
    - src/srcurvann/images/render.py
    - src/srcurvann/inpaint/__init__.py
    - src/srcurvann/inpaint/base.py
    - src/srcurvann/inpaint/classical.py
    - src/srcurvann/inpaint/ensemble.py
    - src/srcurvann/inpaint/evaluate.py
    - src/srcurvann/inpaint/factory.py
    - src/srcurvann/inpaint/learned.py
    - src/srcurvann/inpaint/modelfile.py
    - src/srcurvann/inpaint/nets
    - src/srcurvann/viz.py
    - data/shards
    - models
    params:
    - train.archs
    - evaluate_images
    metrics:
    - metrics/inpainting.json:
        cache: false
    outs:
    - reports/inpainting.md:
        cache: false
    - reports/inpainting_grid.png:
        cache: false
  repair:
    cmd: python -m stages.repair --src data/perforated --gt data/selected --models models --out data/repaired
    deps:
    - stages/repair.py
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
    - src/srcurvann/inpaint/views.py
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/grow.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/normalize.py
    - src/srcurvann/mesh/texture.py
    - src/srcurvann/mesh/topology.py
    - src/srcurvann/pipeline.py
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
    - src/srcurvann/repair/stage.py
    - src/srcurvann/repair/parts.py
    - src/srcurvann/repair/resolve.py
    - src/srcurvann/repair/surface.py
    - src/srcurvann/repair/join.py
    - src/srcurvann/repair/validate.py
    - src/srcurvann/roi
    - src/srcurvann/viz.py
    - data/perforated
    - data/selected
    - models
    params:
    - repair
    - patches.image_size
    - patches.margin
    - patches.param
    - curvature
    outs:
    - data/repaired
  evaluate:
    cmd: python -m stages.evaluate --src data/perforated --gt data/selected --repaired data/repaired --out
      metrics/hausdorff.json --reports reports
    deps:
    - stages/evaluate.py
    - src/srcurvann/__init__.py
    - src/srcurvann/pipeline.py
    - src/srcurvann/viz.py
    - src/srcurvann/core/__init__.py
    - src/srcurvann/core/atomic.py
    - src/srcurvann/core/config.py
    - src/srcurvann/core/executor.py
    - src/srcurvann/core/extras.py
    - src/srcurvann/core/timings.py
    - src/srcurvann/evaluate
    - src/srcurvann/mesh/__init__.py
    - src/srcurvann/mesh/io.py
    - src/srcurvann/mesh/texture.py
    - data/perforated
    - data/selected
    - data/repaired
    params:
    - seed
    - evaluate
    metrics:
    - metrics/hausdorff.json:
        cache: false
    outs:
    - reports/hausdorff.csv:
        cache: false
    - reports/hausdorff.md:
        cache: false
    - reports/hausdorff_box.png:
        cache: false
    - reports/figures:
        cache: false
plots:
- metrics/train:
    x: step


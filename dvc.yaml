# The pipeline. Values come from params.yaml (`run:` is machine settings and deliberately
# tracked by no stage); paths are written here and passed to the stage scripts.
stages:
  generate:
    cmd: python -m stages.generate --out data/synthetic
    deps:
      - stages/generate.py
      - src/srcurvann/pipeline.py
      - src/srcurvann/core
      - src/srcurvann/mesh
      - src/srcurvann/dataset/synthetic.py
    params:
      - data.synthetic
    outs:
      - data/synthetic

  select:
    cmd: python -m stages.select --src ${data.source} --out data/selected --reports reports/select
    deps:
      - stages/select.py
      - src/srcurvann/pipeline.py
      - src/srcurvann/core
      - src/srcurvann/mesh
      - src/srcurvann/dataset/clean.py
      - src/srcurvann/dataset/select.py
      - src/srcurvann/dataset/split.py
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
      - src/srcurvann/pipeline.py
      - src/srcurvann/core
      - src/srcurvann/mesh
      - src/srcurvann/dataset/perforate.py
      - src/srcurvann/dataset/select.py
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
      - src/srcurvann/pipeline.py
      - src/srcurvann/core
      - src/srcurvann/mesh
      - src/srcurvann/images
      - src/srcurvann/dataset/patches.py
      - src/srcurvann/dataset/select.py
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

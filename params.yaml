# The one source of values for every stage. Edit by hand or with `dvc exp run -S key=value`;
# stage scripts also take key=value overrides for ad-hoc runs. Types are checked by
# src/srcurvann/core/config.py.
seed: 0

data:
  source: data/synthetic        # a folder of meshes (any layout, GSO included) or the procedural set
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
  splits:                       # which splits get perforated

  - test
run:                            # machine settings: no stage lists these, so changing them re-runs nothing
  workers: 2
  scheduler:                    # null: local processes; "local": a Dask LocalCluster; or tcp://host:8786

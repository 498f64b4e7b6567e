"""srcurvann: repair holes in triangle meshes by inpainting curvature images (SR-CurvANN).

The library is organized in layers; a module imports only from its own layer and those below
(``tests/test_dvc_deps.py`` enforces it, with no import circle):

- ``srcurvann.core``: configuration schema, the per-item executor, atomic writes, seeding.
- ``srcurvann.mesh``, ``srcurvann.viz``: mesh I/O and topology; pictures.
- ``srcurvann.images``: mean curvature, its rainbow encoding, disk parametrization, rendering.
- ``srcurvann.data``: the shard datasets training reads.
- ``srcurvann.inpaint``: the image inpainters (networks, classical), the model-file format and
  training.
- ``srcurvann.roi``: one hole: its Liepa fill, context, region of interest, image and image
  sources, shared by the repair and the datasets that train for it.
- ``srcurvann.dataset``: the procedural default data set, selection, splits, perforation,
  patches, shards and repair-time pairs.
- ``srcurvann.evaluate``: the Hausdorff metrics and the evaluate stage.
- ``srcurvann.repair``: the curvature-guided repair, its settings, probe gate and baselines;
  callable as the API, ``srcurvann.repair(mesh, **options)`` (:func:`srcurvann.api.repair`).
- ``srcurvann.prior``: how the shipped prior is fine-tuned on the repair's own fairing.
- ``srcurvann.api``, ``srcurvann.report``, ``srcurvann.pipeline``, ``srcurvann.cli``: the entry
  points, and the repair's pictures.
- ``srcurvann.blender``: the Blender add-on, which drives the ``srcurvann`` command from Blender
  and imports nothing else of the package.

    import srcurvann, trimesh
    repaired, report = srcurvann.repair(trimesh.load("scan.ply"), max_hole_edges=200)
"""

__version__ = "0.1.0"



def __getattr__(name):
    """``srcurvann.repair``, the callable subpackage (the Python API), imported on first use so
    that ``import srcurvann`` stays light (and no stage depends on it through this file)."""
    if name == "repair":
        import importlib

        return importlib.import_module("srcurvann.repair")
    raise AttributeError(f"module 'srcurvann' has no attribute '{name}'")

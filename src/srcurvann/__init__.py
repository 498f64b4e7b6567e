"""srcurvann: repair holes in triangle meshes by inpainting curvature images (SR-CurvANN).

The library is organized by subpackage:

- ``srcurvann.core``: configuration schema, the per-item executor, atomic writes, seeding.
- ``srcurvann.mesh``: mesh I/O and topology (boundary loops, manifoldness, components).
- ``srcurvann.dataset``: the procedural default data set, model selection, splits, perforation.
- ``srcurvann.images``: mean curvature per vertex and its invertible rainbow color encoding.
- ``srcurvann.inpaint``: the image inpainters (networks, classical) and their training.
- ``srcurvann.repair``: hole filling and the curvature-guided repair; callable as the API,
  ``srcurvann.repair(mesh, **options)`` (:func:`srcurvann.api.repair`).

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

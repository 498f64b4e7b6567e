"""srcurvann: repair holes in triangle meshes by inpainting curvature images (SR-CurvANN).

The library is organized by subpackage:

- ``srcurvann.core``: configuration schema, the per-item executor, atomic writes, seeding.
- ``srcurvann.mesh``: mesh I/O and topology (boundary loops, manifoldness, components).
- ``srcurvann.dataset``: the procedural default data set, model selection, splits, perforation.
- ``srcurvann.images``: mean curvature per vertex and its invertible rainbow color encoding.
"""

__version__ = "0.1.0"

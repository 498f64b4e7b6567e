"""Repairing holes: the coarse fill (:mod:`.fill`), hole sizes and selection (:mod:`.holes`),
the curvature-guided repair (:mod:`.core`), attributes of new vertices (:mod:`.attributes`),
baselines and the benchmark stage.

The package is callable: ``srcurvann.repair(mesh, **options)`` is
:func:`srcurvann.api.repair`, the Python API (the subpackage and the function share the name, so
the module's class gets a ``__call__``; ``srcurvann.repair.core`` and the rest import as usual).
"""
import sys
import types


class _CallableRepair(types.ModuleType):
    def __call__(self, mesh, **options):
        # imported by name on call: no pipeline stage calls the API, so its module is no stage's
        # dependency (tests/test_dvc_deps.py walks import statements)
        import importlib

        return importlib.import_module("srcurvann.api").repair(mesh, **options)


sys.modules[__name__].__class__ = _CallableRepair

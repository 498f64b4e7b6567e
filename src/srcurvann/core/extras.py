"""The optional extras of the install, and the one error a command gives when one is missing.

``pip install srcurvann`` is the repair (``srcurvann repair``, ``holes``, ``check``,
:func:`srcurvann.repair`); ``pip install 'srcurvann[pipeline]'`` adds what the stages, DVC,
training, the classical image inpainters, the baselines and the evaluation import. Code that
needs the extra calls :func:`require` before any work, so a missing package is one line naming
the extra (exit code 2 at the command line), never a traceback halfway through a run.
"""
from __future__ import annotations

import importlib.util

EXTRA = "pipeline"
INSTALL = "pip install 'srcurvann[pipeline]'"
# the import names of the pipeline extra's packages (pyproject.toml, optional-dependencies)
PIPELINE_MODULES = ("skimage", "pymeshlab", "dask", "distributed", "pandas", "pyarrow",
                    "matplotlib", "PIL", "dvc", "dvclive", "webdataset", "sklearn", "embreex",
                    "maxflow", "cv2", "pymeshfix")


class MissingExtra(ImportError):
    """A package of an extra is not installed; the message says how to install it."""


def missing(modules=PIPELINE_MODULES) -> list:
    """The names in ``modules`` that cannot be imported here (found without importing them)."""
    out = []
    for name in modules:
        try:
            if importlib.util.find_spec(name) is None:
                out.append(name)
        except (ImportError, ValueError):
            out.append(name)
    return out


def require(what: str, modules=PIPELINE_MODULES) -> None:
    """Raise :class:`MissingExtra` when any of ``modules`` is missing; ``what`` names the
    feature that needs them in the message."""
    gone = missing(modules)
    if gone:
        raise MissingExtra(f"{what} needs the {EXTRA} extra ({', '.join(gone)} not installed): "
                           f"{INSTALL}")


def hint(exc: BaseException) -> str | None:
    """The install hint for an import error of an extra's package anywhere in ``exc``'s chain,
    or None when ``exc`` is something else."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        if isinstance(exc, MissingExtra):
            return str(exc)
        if isinstance(exc, ImportError) and exc.name and \
                exc.name.split(".")[0] in PIPELINE_MODULES:
            return f"{exc.name.split('.')[0]} is not installed; it is part of the {EXTRA} " \
                   f"extra: {INSTALL}"
        exc = exc.__cause__ or exc.__context__
    return None

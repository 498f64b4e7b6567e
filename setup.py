"""The one build step ``pyproject.toml`` cannot express: a wheel carries the repository's
``params.yaml`` as ``srcurvann/params.yaml``, the defaults of ``srcurvann repair``, ``check``
and ``holes`` (and of ``srcurvann.repair()``) outside the repository
(:func:`srcurvann.core.config.package_params`). ``params.yaml`` stays the one source of values;
an editable install reads it in place."""
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

PARAMS = Path(__file__).resolve().parent / "params.yaml"


class BuildPyWithParams(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return
        dst = Path(self.build_lib) / "srcurvann" / "params.yaml"
        dst.parent.mkdir(parents=True, exist_ok=True)
        self.copy_file(str(PARAMS), str(dst))


setup(cmdclass={"build_py": BuildPyWithParams})

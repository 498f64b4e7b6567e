"""Wall-clock figures of the stages, kept out of every DVC-tracked output.

Timings (images/s, seconds per mesh, seconds per image) differ from run to run, so a tracked
output that held them would change its hash on every run and ``dvc.lock`` could never be
reproduced. Stages write them here instead, one JSON file per stage run under ``timings/``
(``SRCURVANN_TIMINGS`` overrides the folder), which git ignores and no stage lists as an output
or a dependency. The README's timing columns are read from these files.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from srcurvann.core.atomic import write_json


def timings_dir() -> Path:
    return Path(os.environ.get("SRCURVANN_TIMINGS", "timings"))


def write_timings(name: str, obj) -> Path:
    """Write ``obj`` (JSON-able) as ``timings/NAME.json``, atomically; returns the path."""
    path = timings_dir() / f"{name}.json"
    write_json(path, obj)
    return path


def read_timings(name: str):
    """``timings/NAME.json`` as an object, or None when no run wrote it."""
    path = timings_dir() / f"{name}.json"
    return json.loads(path.read_text()) if path.is_file() else None

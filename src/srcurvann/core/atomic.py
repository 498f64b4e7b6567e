"""Atomic output: every artifact is written to a temporary name and renamed into place.

An interrupted stage therefore never leaves a half-written file, and a stage's output folder is
assembled under a hidden staging name and swapped in only when the whole stage succeeded.
"""
from __future__ import annotations

import json
import os
import shutil
from contextlib import contextmanager
from pathlib import Path


def _tmp_name(path: Path) -> Path:
    return path.with_name(f".{path.name}.tmp-{os.getpid()}")


@contextmanager
def atomic_path(path):
    """Yield a temporary path next to ``path``; rename it onto ``path`` when the block succeeds.

    The temporary file is removed when the block raises, so nothing partial is left behind.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp_name(path)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())


def write_text(path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    write_bytes(path, text.encode("utf-8"))


def csv_text(rows, columns) -> str:
    """CSV text of dict rows in ``columns`` order (missing keys empty, extra keys ignored)."""
    import csv
    import io

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n", restval="",
                       extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def write_csv(path, rows, columns) -> None:
    """Write dict rows as CSV atomically (see :func:`csv_text`)."""
    write_text(path, csv_text(rows, columns))


def write_json(path, obj) -> None:
    """Write ``obj`` as JSON with sorted keys, so equal content gives equal bytes."""
    write_text(path, json.dumps(obj, indent=1, sort_keys=True) + "\n")


@contextmanager
def staged_dir(out):
    """Build a whole output folder under a hidden staging name, then swap it in.

    Yields the staging folder. On success the previous ``out`` (if any) is removed and the staging
    folder renamed to ``out``; on failure the staging folder is removed and ``out`` is untouched.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = out.with_name(f".{out.name}.partial")
    if stage.exists():
        shutil.rmtree(stage)
    stage.mkdir()
    try:
        yield stage
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    old = out.with_name(f".{out.name}.old")
    if old.exists():
        shutil.rmtree(old)
    if out.exists():
        os.replace(out, old)
    os.replace(stage, out)
    if old.exists():
        shutil.rmtree(old)

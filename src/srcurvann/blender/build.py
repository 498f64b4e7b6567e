"""Build the Blender add-on's zip: ``python -m srcurvann.blender.build [OUT.zip]``.

The zip holds the extension's manifest and modules at its root, as Blender's ``extension build``
lays them out, with fixed timestamps and order, so equal sources give equal bytes. Default
output: ``dist/srcurvann_blender-VERSION.zip``.
"""
from __future__ import annotations

import sys
import tomllib
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
FILES = ("blender_manifest.toml", "__init__.py", "engine.py", "ui.py")


def build(out=None) -> Path:
    """Write the zip to ``out`` (temp file, then rename) and return its path."""
    version = tomllib.loads((HERE / "blender_manifest.toml").read_text())["version"]
    out = Path(out) if out else Path("dist") / f"srcurvann_blender-{version}.zip"
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for name in FILES:
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            z.writestr(info, (HERE / name).read_bytes())
    tmp.replace(out)
    return out


if __name__ == "__main__":
    print(build(sys.argv[1] if len(sys.argv) > 1 else None))

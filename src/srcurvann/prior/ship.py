"""Ship the prior pipeline's file: copy ``prior/curvunet.pt`` onto the package's model, checked.

    python -m srcurvann.prior.ship              # after `dvc repro prior/dvc.yaml`

The shipped ``src/srcurvann/models/curvunet.pt`` must be the file ``prior/dvc.lock`` records as
the ``pack`` stage's output, byte for byte, so that the lock says which run made the weights the
package repairs with. This is a command rather than a stage of ``prior/dvc.yaml``: the main
pipeline (``dvc.yaml``) reads the shipped file, and a stage writing it would make every ``dvc
repro`` of the main pipeline depend on the prior's hours of training. The copy is refused, with
the reason, when the file is not the lock's, does not load as a CurvUNet file, records no
pipeline provenance, or was rendered otherwise than the package's params render.
"""
from __future__ import annotations

import argparse
import hashlib
import shutil
import sys
from pathlib import Path


class ShipError(ValueError):
    """A packed file that may not be shipped; the message names the file and the reason."""


def locked_md5(lock, stage: str, out: str) -> str:
    """The md5 that the DVC lock file ``lock`` records for output ``out`` of ``stage``."""
    import yaml

    stages = (yaml.safe_load(Path(lock).read_text()) or {}).get("stages", {})
    if stage not in stages:
        raise ShipError(f"{lock}: no record of stage '{stage}': run `dvc repro` to make it")
    for o in stages[stage].get("outs", []):
        if o.get("path") == out:
            return o["md5"]
    raise ShipError(f"{lock}: stage '{stage}' records no output '{out}'")


def file_md5(path) -> str:
    """The md5 of a file's bytes, as DVC records an output."""
    h = hashlib.md5()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 22), b""):
            h.update(chunk)
    return h.hexdigest()


def check_packed(packed, lock, cfg, *, out_in_lock: str = "prior/curvunet.pt") -> dict:
    """Check that ``packed`` may be shipped (module notes) and return its ``provenance``.

    Parameters
    ----------
    packed : path
        The pack stage's output.
    lock : path
        ``prior/dvc.lock``; its ``pack`` record must hold ``packed``'s md5.
    cfg : DictConfig
        The package's params; their render settings must equal the file's render contract.
    """
    from srcurvann.inpaint.modelfile import CheckpointError, read, render_contract
    from srcurvann.roi.image import RenderSettings
    from srcurvann.roi.source import render_mismatches

    want, have = locked_md5(lock, "pack", out_in_lock), file_md5(packed)
    if want != have:
        raise ShipError(f"{packed}: md5 {have}, but {lock} records {want} for the pack stage: "
                        f"not the file the pipeline's last run made (run `dvc repro prior/dvc.yaml`)")
    try:
        ck = read(packed, expect_arch="curvunet")
    except CheckpointError as exc:
        raise ShipError(str(exc)) from exc
    prov = ck.get("provenance")
    if not prov or prov.get("commit", "unknown") == "unknown":
        raise ShipError(f"{packed}: records no pipeline provenance (commit and params digest)")
    contract = render_contract(ck) or {}
    bad = render_mismatches(contract, RenderSettings.from_config(cfg))
    if not contract or bad:
        raise ShipError(f"{packed}: its render contract does not match the package's params "
                        f"({'; '.join(bad) or 'none recorded'})")
    return prov


def ship(packed, lock, out, cfg) -> dict:
    """Copy ``packed`` onto ``out`` atomically once :func:`check_packed` passes; returns the
    file's provenance."""
    from srcurvann.core.atomic import atomic_path

    prov = check_packed(packed, lock, cfg)
    with atomic_path(out) as tmp:
        shutil.copyfile(packed, tmp)
    return prov


def main(argv=None) -> int:
    from srcurvann.core.config import load_params, package_params

    repo = Path(__file__).resolve().parents[3]
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--packed", default=str(repo / "prior" / "curvunet.pt"))
    ap.add_argument("--lock", default=str(repo / "prior" / "dvc.lock"))
    ap.add_argument("--out", default=str(repo / "src" / "srcurvann" / "models" / "curvunet.pt"))
    a = ap.parse_args(argv)
    try:
        prov = ship(a.packed, a.lock, a.out, load_params(package_params(), []))
    except (ShipError, OSError) as exc:
        print(f"ship: {exc}", file=sys.stderr)
        return 2
    print(f"ship: {a.packed} -> {a.out} (commit {prov['commit']}, params {prov['params']}, "
          f"md5 {file_md5(a.out)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

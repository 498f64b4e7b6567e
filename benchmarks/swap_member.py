"""Take an ensemble file apart, or swap its large-hole member: the tool behind the model card's
"Retraining the large-hole member", where each retrained snapshot replaced ``prior-2025`` in the
shipped file with the same small-hole members and routing.

    python benchmarks/swap_member.py FILE.pt --unpack DIR      # DIR/member-K.pt, DIR/small-K.pt
    python benchmarks/swap_member.py FILE.pt --large NEW.pt [NEW2.pt] --out OUT.pt

``--large`` with several files makes them the averaged large-hole members. The output keeps the
file's small members, ``small_edges``, ``small_diameter`` and gains. Judge ``OUT.pt`` with
``benchmarks/repair_oracle.py --methods liepa curvunet@OUT.pt`` on the val split, never on dev.
"""
from __future__ import annotations

import argparse
import io
import tempfile
from pathlib import Path


def unpack(path, out_dir) -> dict:
    """Write each member of the ensemble file ``path`` as a model file of its own under
    ``out_dir`` (``member-K.pt``; ``small-K.pt`` for the small-hole members), the inverse of
    :func:`srcurvann.inpaint.ensemble.pack`. Returns the paths and the file's routing and gains:
    ``{"members", "small", "small_edges", "small_diameter", "gain", "small_gain"}``."""
    import torch

    from srcurvann.core.atomic import write_bytes

    ck = torch.load(path, map_location="cpu", weights_only=True)
    if "members" not in ck:
        raise ValueError(f"{path}: not an ensemble file (no 'members'); it is a model file")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    small = ck.get("small") or {}
    res = {"members": [], "small": [], "small_edges": int(ck.get("small_edges", 0)),
           "small_diameter": float(ck.get("small_diameter", 0.0)),
           "gain": float(ck.get("gain", 1.0)), "small_gain": float(small.get("gain", 1.0))}
    for kind, sds in (("member", ck["members"]), ("small", small.get("members", []))):
        for k, sd in enumerate(sds):
            obj = {"arch": ck["arch"], "generator": ck.get("generator"), "state_dict": sd}
            if kind == "member" and k == 0 and ck.get("step") is not None:
                obj["step"] = ck["step"]
            buf = io.BytesIO()
            torch.save(obj, buf)
            p = out_dir / f"{kind}-{k}.pt"
            write_bytes(p, buf.getvalue())
            res["members" if kind == "member" else "small"].append(p)
    return res


def swap_large(path, large, out) -> None:
    """``path`` with its large-hole members replaced by the model files ``large``."""
    from srcurvann.inpaint.ensemble import pack

    with tempfile.TemporaryDirectory() as tmp:
        got = unpack(path, tmp)
        pack(list(large), out, gain=got["gain"], small=got["small"] or None,
             small_edges=got["small_edges"], small_diameter=got["small_diameter"],
             small_gain=got["small_gain"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", type=Path,
                    help="an ensemble file, e.g. src/srcurvann/models/curvunet.pt")
    ap.add_argument("--unpack", type=Path, help="write the members here")
    ap.add_argument("--large", type=Path, nargs="+", help="model files to serve the large holes")
    ap.add_argument("--out", type=Path, help="the new ensemble file (with --large)")
    args = ap.parse_args()
    if args.unpack:
        for k, v in unpack(args.file, args.unpack).items():
            print(f"{k}: {v}")
    if args.large:
        if args.out is None:
            ap.error("--large needs --out")
        swap_large(args.file, args.large, args.out)
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

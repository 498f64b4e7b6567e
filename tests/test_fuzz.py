"""Fuzzing: hypothesis-drawn broken meshes through ``select`` and ``srcurvann repair``.

    pytest tests/test_fuzz.py                                    # CI: 30 cases (marked slow)
    SRCURVANN_FUZZ_CASES=1000 SRCURVANN_FUZZ_SEED=1 pytest tests/test_fuzz.py     # at scale

Each case draws up to three defects from :data:`DEFECTS` (NaN and infinite coordinates, huge
face indices, truncated binary PLY and OFF, pinched vertices, zero-area and duplicated faces,
flipped patches, unreferenced vertices, a lone triangle, non-manifold edges, holes, garbage and
empty files, a directory as input, bad output paths, the input as output) and of the CLI's
surfaces (:data:`SURFACES`: a folder of meshes repaired into an output folder, the hole-selection
flags ``--max-hole-edges``, ``--max-hole-diameter`` and ``--keep-border``, the probe gate's
``--probe`` (including a negative count, a usage error), a PLY with vertex colors) on a small sphere, writes the file, then runs ``select`` on it (``select_file``) and
``srcurvann repair`` (the CLI's ``main``, in this process). ``SRCURVANN_FUZZ_SEED`` picks
hypothesis's draw,
so a run with another seed tries cases the last one did not. It counts, and prints with the
case that caused it:

- **crashes**: an exception out of ``select_file``, exit code 3 (internal error) from the CLI,
  or any traceback on its stderr;
- **hangs**: a call past 60 seconds (SIGALRM);
- **partial files**: anything left under the case's folder that is a temporary or hidden file,
  an output written although the command failed, or a changed input file;
- **unclear errors**: a failure whose message does not name the file;
- **lost colors**: a repaired colored PLY whose original vertices do not keep their colors.

Every figure must be zero. About 0.5 s per case on 2 cores.
"""
from __future__ import annotations

import contextlib
import io
import os
import shutil
import signal
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

DEFECTS = ("nan", "inf", "huge_index", "truncated_ply", "truncated_off", "pinch", "zero_area",
           "duplicate_faces", "flip_patch", "unreferenced", "lone_triangle", "nonmanifold_edge",
           "hole", "garbage", "empty", "directory", "bad_output", "same_output", "huge_coords")
SURFACES = ("folder", "max_edges", "max_diameter", "keep_border", "colored", "probe")


def sphere(subdiv=2):
    import trimesh

    m = trimesh.creation.icosphere(subdiv)
    return np.asarray(m.vertices, np.float64), np.asarray(m.faces, np.int64)


def make_case(defects, seed, folder: Path):
    """Write the case's input; returns ``(input path, output path, extra CLI flags, the input
    colors or None)``."""
    from srcurvann.mesh.io import ply_bytes

    rng = np.random.default_rng(seed)
    V, F = sphere()
    if "hole" in defects or rng.random() < 0.5:
        keep = np.linalg.norm(V[F].mean(1) - V[rng.integers(len(V))], axis=1) > rng.uniform(0.2, 0.6)
        F = F[keep]
    if "lone_triangle" in defects:
        V, F = V[:3], np.array([[0, 1, 2]])
    if "duplicate_faces" in defects:
        F = np.vstack([F, F[rng.integers(len(F), size=3)]])
    if "zero_area" in defects:
        F = np.vstack([F, [[F[0, 0], F[0, 0], F[0, 1]]]])
    if "flip_patch" in defects:                       # a whole region wound the other way
        c = V[rng.integers(len(V))]
        near = np.linalg.norm(V[F].mean(1) - c, axis=1) < 0.5
        F[near] = F[near][:, ::-1]
    if "pinch" in defects:                             # a second sphere touching at one vertex
        k = int(np.argmin(V @ V[0]))                   # its antipode touches our vertex 0
        V2 = 0.5 * V + (V[0] - 0.5 * V[k])
        V, F = np.vstack([V, V2]), np.vstack([F, F + len(V)])
    if "nonmanifold_edge" in defects:
        V = np.vstack([V, [[3.0, 3.0, 3.0]]])
        F = np.vstack([F, [[F[0, 0], F[0, 1], len(V) - 1]]])
    if "unreferenced" in defects:
        V = np.vstack([V, rng.normal(size=(2, 3))])
    if "nan" in defects:
        V[rng.integers(len(V))] = np.nan
    if "inf" in defects:
        V[rng.integers(len(V)), rng.integers(3)] = np.inf
    if "huge_coords" in defects:
        V[rng.integers(len(V))] *= 1e300
    if "huge_index" in defects:
        F = np.vstack([F, [[0, 1, 2 ** 31 - 1]]])
    fmt = rng.choice(["ply", "obj", "off"])
    color = None
    if "colored" in defects:
        fmt = "ply"
        color = rng.integers(0, 256, size=(len(V), 4)).astype(np.uint8)
    if "truncated_ply" in defects:
        fmt = "ply"
    if "truncated_off" in defects:
        fmt = "off"
    if fmt == "ply":
        data = ply_bytes(V, np.clip(F, -2 ** 31, 2 ** 31 - 1),
                         {"color": color} if color is not None else None)
    elif fmt == "obj":
        data = ("".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in V) +
                "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F)).encode()
    else:
        if "truncated_off" in defects:               # binary OFF, then cut
            head = b"OFF BINARY\n" + np.array([len(V), len(F), 0], ">i4").tobytes()
            body = V.astype(">f4").tobytes() + np.c_[np.full(len(F), 3), F].astype(">i4").tobytes()
            data = head + body
        else:
            data = (f"OFF\n{len(V)} {len(F)} 0\n" + "".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in V)
                    + "".join(f"3 {a} {b} {c}\n" for a, b, c in F)).encode()
    if "truncated_ply" in defects or "truncated_off" in defects:
        data = data[: int(len(data) * rng.uniform(0.2, 0.95))]
    if "garbage" in defects:
        data = rng.integers(0, 256, size=int(rng.integers(1, 400)), dtype=np.uint8).tobytes()
    if "empty" in defects:
        data = b""
    src = folder / f"in{seed}.{fmt}"
    if "folder" in defects:                          # a folder: this case and an intact sphere
        (folder / "inputs").mkdir()
        src = folder / "inputs" / f"in{seed}.{fmt}"
        Vs, Fs = sphere(1)
        (folder / "inputs" / "good.obj").write_bytes(
            ("".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in Vs) +
             "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in Fs[2:])).encode())
    if "directory" in defects:
        src = src.parent / f"dir{seed}.obj"
        src.mkdir()
    else:
        src.write_bytes(data)
    out = folder / f"out{seed}.ply"
    if "bad_output" in defects:
        out = folder / rng.choice([f"out{seed}.stl", f"out{seed}", f"nodir/out{seed}.ply",
                                   f"in{seed}.{fmt}/x.ply"])
    if "same_output" in defects:
        out = src
    flags = []
    if "max_edges" in defects:
        flags += ["--max-hole-edges", str(int(rng.integers(0, 40)))]
    if "max_diameter" in defects:
        flags += ["--max-hole-diameter", f"{rng.uniform(-0.1, 1.2):.3g}"]
    if "keep_border" in defects:
        flags += ["--keep-border"]
    if "probe" in defects:
        flags += ["--probe", str(int(rng.integers(-1, 3)))]
    if "folder" in defects:
        return folder / "inputs", folder / rng.choice(["outdir", "outdir/nested", "x.ply"]), \
            flags, color
    return src, out, flags, color


class Hang(Exception):
    pass


@contextlib.contextmanager
def limit(seconds):
    def on_alarm(signum, frame):
        raise Hang()

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def leftovers(folder: Path, keep) -> list:
    return [p.name for p in folder.rglob("*") if p.name.startswith(".") or ".tmp" in p.name
            or (p.is_file() and p not in keep)]


def _outputs(out: Path, rc) -> set:
    """The files a folder repair may leave: ``summary.csv`` and each repaired mesh it lists."""
    import csv

    summary = out / "summary.csv"
    if not summary.is_file():
        return set()
    rows = list(csv.DictReader(open(summary)))
    return {summary} | {Path(r["output"]) for r in rows if r["status"] == "ok"}


def run_case(defects, seed, root: Path, timeout: float, stats: Counter, problems: list):
    from srcurvann.cli import main as cli_main
    from srcurvann.dataset.select import select_file
    from srcurvann.mesh.io import MeshError, load_mesh_data

    folder = Path(tempfile.mkdtemp(dir=root))
    src, out, flags, color = make_case(defects, seed, folder)
    inputs = sorted(p for p in src.rglob("*") if p.is_file()) if src.is_dir() and \
        "folder" in defects else [src]
    befores = {p: p.read_bytes() for p in inputs if p.is_file()}
    if "folder" in defects:
        src = next((p for p in inputs if p.name.startswith("in")), inputs[0])
    what = f"case seed={seed} defects={sorted(defects)}"
    stats["cases"] += 1
    # select
    try:
        with limit(timeout):
            row = select_file((src.stem, src), root=folder, out_dir=folder / "sel", min_faces=4,
                              max_faces=10 ** 6, keep_largest_component=False, repair_winding=True,
                              merge_tolerance=1e-9, min_face_area=1e-14)
        stats["select_accepted" if row["accepted"] else "select_rejected"] += 1
        if not row["accepted"] and (folder / "sel" / f"{src.stem}.ply").exists():
            stats["partial"] += 1
            problems.append(f"partial: select wrote a rejected mesh: {what}")
    except Hang:
        stats["hangs"] += 1
        problems.append(f"hang: select: {what}")
    except Exception as exc:  # noqa: BLE001 - counting them is the point
        stats["crashes"] += 1
        problems.append(f"crash: select: {type(exc).__name__}: {exc}: {what}")
    shutil.rmtree(folder / "sel", ignore_errors=True)
    # repair
    err = io.StringIO()
    try:
        with limit(timeout), contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            target = folder / "inputs" if "folder" in defects else src
            rc = cli_main(["repair", str(target), "-o", str(out), "--inpainter", "identity",
                           *flags])
    except Hang:
        stats["hangs"] += 1
        problems.append(f"hang: repair: {what}")
        return
    except SystemExit as exc:        # argparse
        rc = exc.code
    text = err.getvalue()
    stats[f"repair_rc{rc}"] += 1
    if rc == 3 or "Traceback" in text:
        stats["crashes"] += 1
        problems.append(f"crash: repair rc={rc}: {text.strip()[-300:]}: {what}")
    named = src.name in text or out.name in text or "inputs" in text or "argument --" in text
    if rc != 0 and not named:                    # (a bad flag's usage error names the flag)
        stats["unclear"] += 1
        problems.append(f"unclear: repair rc={rc}: {text.strip()[-200:]}: {what}")
    if any(p.read_bytes() != b for p, b in befores.items()):
        stats["partial"] += 1
        problems.append(f"partial: an input changed: {what}")
    if "folder" in defects:
        keep = set(inputs) | _outputs(out, rc)
        single_out = out / f"{src.stem}.ply"
    else:
        keep = set(inputs) | ({out} if rc == 0 else set())
        single_out = out
    ok_out = rc == 0 if "folder" not in defects else single_out in _outputs(out, rc)
    if color is not None and ok_out and single_out.is_file():
        # every output vertex at an input vertex's exact position keeps that vertex's color
        # (cleaning may drop and renumber vertices; welded duplicates keep the first's)
        try:
            d_in, d_out = load_mesh_data(src), load_mesh_data(single_out)
            got = d_out.attributes.get("color")
            first = {}
            for v, c in zip(map(bytes, d_in.V), color):
                first.setdefault(v, c)
            pairs = [(first[bytes(v)], g) for v, g in zip(d_out.V, got) if bytes(v) in first] \
                if got is not None else []
            lost = got is None or any(not np.array_equal(a, b) for a, b in pairs)
        except MeshError:
            lost = True
        if lost:
            stats["lost_colors"] += 1
            problems.append(f"lost colors: {single_out.name}: {what}")
    extra = leftovers(folder, keep)
    if extra:
        stats["partial"] += 1
        problems.append(f"partial: left {extra} (rc={rc}): {what}")
    shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.slow
def test_fuzzed_cases_give_no_crash_hang_partial_file_unclear_error_or_lost_color(tmp_path,
                                                                               monkeypatch):
    from hypothesis import HealthCheck, given, seed, settings
    from hypothesis import strategies as st

    cases = int(os.environ.get("SRCURVANN_FUZZ_CASES", "30"))
    stats, problems = Counter(), []
    monkeypatch.setenv("SRCURVANN_TIMINGS", str(tmp_path / "timings"))

    @seed(int(os.environ.get("SRCURVANN_FUZZ_SEED", "0")))
    @settings(max_examples=cases, deadline=None, derandomize=False, database=None,
              suppress_health_check=list(HealthCheck))
    @given(defects=st.sets(st.sampled_from(DEFECTS + SURFACES), max_size=3),
           case_seed=st.integers(0, 2 ** 20))
    def case(defects, case_seed):
        run_case(defects, case_seed, tmp_path, 60.0, stats, problems)

    case()
    assert stats["cases"] >= min(cases, 10)
    bad = {k: stats[k] for k in ("crashes", "hangs", "partial", "unclear", "lost_colors")}
    assert not any(bad.values()), (bad, problems[:10])

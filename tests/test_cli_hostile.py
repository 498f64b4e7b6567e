"""`srcurvann` against hostile input: one line naming the file and the reason, a documented exit
code, no traceback, nothing written (or left half-written) when it refuses; `check` and `repair`
agree; every repair output format keeps the original coordinates exactly."""
import os

import numpy as np
import pytest

from srcurvann.cli import main as cli_main
from srcurvann.mesh.io import load_mesh, save_mesh
from srcurvann.mesh import topology as topo
from conftest import SHARED, icosphere


def open_sphere(path, subdiv=3):
    """A sphere with one hole (the faces within 0.3 of a pole), coordinates needing 17 digits."""
    V, F = icosphere(subdiv)
    V = V * np.pi
    pole = V[np.argmax(V[:, 2])]
    keep = np.linalg.norm(V[F].mean(1) - pole, axis=1) > 0.3 * np.pi
    save_mesh(path, V, F[keep])
    return V


def run(capsys, *argv):
    rc = cli_main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return rc, err


@pytest.fixture
def mesh(tmp_path):
    p = tmp_path / "in.obj"
    open_sphere(p)
    return p


@pytest.mark.parametrize("out, why", [
    ("out.stl", "unsupported output format '.stl' (STL and GLB store float32"),
    ("out", "unsupported output format no extension"),
    ("out.xyz", "unsupported output format '.xyz'"),
])
def test_bad_output_extension_is_refused_before_the_repair(capsys, mesh, tmp_path, out, why):
    rc, err = run(capsys, "repair", mesh, "-o", tmp_path / out)
    assert rc == 2 and why in err and str(tmp_path / out) in err
    assert "image source" not in err                  # refused before any work started
    assert not (tmp_path / out).exists()


def test_output_paths_that_cannot_be_written(capsys, mesh, tmp_path):
    (tmp_path / "adir.ply").mkdir()
    (tmp_path / "afile").write_text("x")
    for out, why in [(tmp_path / "adir.ply", "is a directory"),
                     (tmp_path / "afile" / "x.ply", "is a file"),
                     (tmp_path / "nodir" / "x.ply", "does not exist"),
                     (mesh, "is the input file")]:
        before = mesh.read_bytes()
        rc, err = run(capsys, "repair", mesh, "-o", out)
        assert rc == 2 and why in err, err
        assert mesh.read_bytes() == before            # the input is never overwritten
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir.ply", "afile", "in.obj"]


def test_unwritable_folder_is_refused_before_the_repair(capsys, mesh, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    os.chmod(ro, 0o500)
    try:
        probe = ro / "p"
        try:
            probe.write_text("x")                     # root writes anyway: nothing to test
            pytest.skip("running with permission to write anywhere")
        except PermissionError:
            pass
        rc, err = run(capsys, "repair", mesh, "-o", ro / "x.ply")
        assert rc == 2 and "cannot write in" in err
    finally:
        os.chmod(ro, 0o700)


@pytest.mark.parametrize("case", ["nan", "inf"])
def test_faces_on_a_non_finite_vertex_become_a_hole(capsys, tmp_path, case):
    """A vertex at NaN or infinity: its faces are removed and their hole filled; a file whose
    every face touches one is refused with the reason."""
    V, F = icosphere(2)
    V[3] = np.nan if case == "nan" else np.inf
    path = tmp_path / f"{case}.obj"
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in V) +
                    "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F[3:]))
    rc, err = run(capsys, "repair", path, "-o", tmp_path / "out.ply", "--inpainter", "identity")
    assert rc == 0 and "non-finite" in err, err
    V2, F2 = load_mesh(tmp_path / "out.ply")
    assert np.isfinite(V2).all() and topo.topology_report(F2, len(V2)).closed_manifold
    bad = tmp_path / f"all-{case}.obj"
    bad.write_text(f"v {V[3][0]} 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    rc, err = run(capsys, "repair", bad, "-o", tmp_path / "out2.ply")
    assert rc == 2 and "NaN or infinite coordinates" in err and str(bad) in err, err
    assert not (tmp_path / "out2.ply").exists()


@pytest.mark.parametrize("case, why", [
    ("oob", "face indices outside the vertex list"),
    ("dir", "is a directory, not a mesh file"),
    ("missing", "no such file"),
    ("binary", "unreadable"),
])
def test_hostile_inputs_get_one_line(capsys, tmp_path, case, why):
    V, F = icosphere(2)
    path = tmp_path / f"{case}.obj"
    if case in ("nan", "inf"):
        V[3] = np.nan if case == "nan" else np.inf
        path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in V) +
                        "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F[3:]))
    elif case == "oob":
        save_mesh(path, V, F[3:])
        path.write_text(path.read_text() + "f 1 2 99999\n")
    elif case == "dir":
        path.mkdir()
    elif case == "binary":
        path = tmp_path / "b.ply"
        path.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 9\n" + bytes(range(256)))
    rc, err = run(capsys, "repair", path, "-o", tmp_path / "out.ply")
    assert rc == 2 and why in err and str(path) in err, err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out.ply").exists()


def test_single_triangle_says_what_is_wrong(capsys, tmp_path):
    p = tmp_path / "tri.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    rc, err = run(capsys, "repair", p, "-o", tmp_path / "out.ply")
    assert rc == 2 and "1 isolated face" in err and "tri.obj" in err and "CGAL changed" not in err
    assert not (tmp_path / "out.ply").exists()


def test_unreferenced_ply_vertex_is_dropped_like_obj(capsys, tmp_path):
    V, F = icosphere(2)
    p = tmp_path / "u.ply"
    save_mesh(p, np.vstack([V, [[5.0, 5.0, 5.0]]]), F[1:])
    rc, err = run(capsys, "repair", p, "-o", tmp_path / "out.ply")
    assert rc == 0 and "dropped 1 unreferenced vertices" in err
    V2, _ = load_mesh(tmp_path / "out.ply")
    assert np.array_equal(V2[: len(V)], V)


@pytest.mark.parametrize("ext", [".ply", ".obj", ".off"])
def test_every_output_format_keeps_the_originals_bit_for_bit(capsys, tmp_path, ext):
    src = tmp_path / "in.ply"
    V = open_sphere(src)
    rc, _ = run(capsys, "repair", src, "-o", tmp_path / f"out{ext}", "--inpainter", "identity")
    assert rc == 0
    from srcurvann.mesh.topology import remove_unreferenced

    Vu = remove_unreferenced(*load_mesh(src))[0]           # the pole's vertices lost their faces
    V2, F2 = load_mesh(tmp_path / f"out{ext}")
    assert np.array_equal(V2[: len(Vu)], Vu) and len(V2) > len(Vu)
    assert np.isin(Vu.view("V24"), V.view("V24")).all()      # the input's float64 values exactly


def test_check_works_outside_the_repository(capsys, tmp_path, monkeypatch):
    p = tmp_path / "in.obj"
    open_sphere(p)
    monkeypatch.chdir(tmp_path)
    rc = cli_main(["check", str(p)])
    out = capsys.readouterr().out
    assert rc == 0 and "not selectable (open: " in out and "srcurvann repair takes it" in out


@pytest.mark.shared
@pytest.mark.parametrize("name", ["lionstatue-winding.obj", "teapot-components.obj"])
def test_check_sends_the_shared_bad_meshes_to_repair(capsys, name):
    """``srcurvann check`` says the repair takes these (flipped winding, several components);
    that the repair then does is tests/test_defects.py's, on every shared bad mesh through the
    same command, with the fills checked for crossings."""
    if not SHARED.is_dir():
        pytest.skip("../shared/meshes is absent")
    assert cli_main(["check", str(SHARED / "bad" / name)]) == 0
    assert "srcurvann repair takes it" in capsys.readouterr().out


@pytest.mark.parametrize("cut", [3, 11, 13, 20, 40])
def test_truncated_binary_off_is_a_plain_error(capsys, tmp_path, cut):
    """Found by benchmarks/fuzz.py: a binary OFF cut inside its header raised numpy's
    'buffer is smaller than requested size' past the reader."""
    V, F = icosphere(1)
    data = (b"OFF BINARY\n" + np.array([len(V), len(F), 0], ">i4").tobytes()
            + V.astype(">f4").tobytes() + np.c_[np.full(len(F), 3), F].astype(">i4").tobytes())
    p = tmp_path / "cut.off"
    p.write_bytes(data[: len(b"OFF BINARY\n") + cut])
    rc, err = run(capsys, "repair", p, "-o", tmp_path / "out.ply")
    assert rc == 2 and "cut.off" in err and "truncated" in err, err
    from srcurvann.dataset.select import select_file

    row = select_file(("cut", p), root=tmp_path, out_dir=tmp_path / "sel", min_faces=4,
                      max_faces=10 ** 6, keep_largest_component=False, repair_winding=True,
                      merge_tolerance=1e-9, min_face_area=1e-14)
    assert not row["accepted"] and "truncated" in row["reason"]


def test_a_negative_probe_count_is_a_usage_error(capsys, mesh, tmp_path):
    out = tmp_path / "o.ply"
    with pytest.raises(SystemExit) as e:
        cli_main(["repair", str(mesh), "-o", str(out), "--probe", "-1"])
    assert e.value.code == 2 and "expected 0 or more, got -1" in capsys.readouterr().err
    assert not out.exists()
    rc, err = run(capsys, "repair", mesh, "-o", out, "--probes", "0")
    assert rc == 0 and out.exists()

import numpy as np
import pytest

from srcurvann.mesh.io import MeshError, load_mesh, ply_bytes, save_mesh, save_ply
from conftest import icosphere


def test_ply_round_trip_is_bit_exact(tmp_path):
    V, F = icosphere(2)
    V = V * np.pi + 1e-7  # values that float32 could not hold
    save_ply(tmp_path / "a.ply", V, F)
    V2, F2 = load_mesh(tmp_path / "a.ply")
    assert np.array_equal(V, V2) and np.array_equal(F, F2)
    assert ply_bytes(V, F) == (tmp_path / "a.ply").read_bytes()


@pytest.mark.parametrize("endian", ["<", ">"])
@pytest.mark.parametrize("colour_count", [False, True])
def test_binary_off(tmp_path, endian, colour_count):
    V, F = icosphere(1)
    cols = 5 if colour_count else 4
    rec = np.zeros((len(F), cols), dtype=endian + "i4")
    rec[:, 0] = 3
    rec[:, 1:4] = F
    data = (b"OFF BINARY\n" + np.array([len(V), len(F), 0], endian + "i4").tobytes()
            + V.astype(endian + "f4").tobytes() + rec.tobytes())
    p = tmp_path / "b.off"
    p.write_bytes(data)
    V2, F2 = load_mesh(p)
    assert np.allclose(V, V2, atol=1e-6) and np.array_equal(F, F2)
    p.write_bytes(data[:-7])
    with pytest.raises(MeshError, match="truncated"):
        load_mesh(p)


def test_ascii_off_polygons_are_triangulated(tmp_path):
    p = tmp_path / "q.off"
    p.write_text("OFF\n# a quad\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n")
    V, F = load_mesh(p)
    assert F.tolist() == [[0, 1, 2], [0, 2, 3]]


def test_truncated_ascii_off(tmp_path):
    p = tmp_path / "t.off"
    p.write_text("OFF\n4 2 0\n0 0 0\n1 0 0\n")
    with pytest.raises(MeshError, match="truncated"):
        load_mesh(p)


def test_obj_quads_are_triangulated(tmp_path):
    p = tmp_path / "q.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    V, F = load_mesh(p)
    assert len(V) == 4 and len(F) == 2


@pytest.mark.parametrize("content,reason", [(b"", "empty"), (b"\x00\xff garbage", "unreadable|no faces|no triangle"),
                                             (b"v 0 0 0\nv 1 0 0\n", "unreadable|no faces|no triangle")])
def test_bad_files_raise_named_errors(tmp_path, content, reason):
    p = tmp_path / "bad.obj"
    p.write_bytes(content)
    with pytest.raises(MeshError, match=reason) as err:
        load_mesh(p)
    assert "bad.obj" in str(err.value)


def test_missing_and_unsupported(tmp_path):
    with pytest.raises(MeshError, match="no such file"):
        load_mesh(tmp_path / "nope.ply")
    (tmp_path / "x.xyz").write_text("1 2 3\n")
    with pytest.raises(MeshError, match="unsupported"):
        load_mesh(tmp_path / "x.xyz")


@pytest.mark.parametrize("ext", ["obj", "off", "stl", "ply", "glb"])
def test_save_mesh_formats_reload(tmp_path, ext):
    V, F = icosphere(1)
    save_mesh(tmp_path / f"m.{ext}", V, F)
    V2, F2 = load_mesh(tmp_path / f"m.{ext}")
    assert len(F2) == len(F)

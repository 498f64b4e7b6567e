import numpy as np
import pytest

from srcurvann.dataset.clean import Rejected, clean_mesh
from srcurvann.mesh.normalize import normalize
from srcurvann.mesh import topology as topo
from conftest import grid_mesh, icosphere, torus

KW = dict(min_faces=10, max_faces=10**6, keep_largest_component=False, repair_winding=True,
          merge_tolerance=1e-9, min_face_area=1e-14)


def split_at_seam(V, F):
    """Give every face its own copies of the vertices with x > 0, as a UV seam would."""
    F = F.copy()
    extra = []
    for f in range(0, len(F), 2):
        for j in range(3):
            if V[F[f, j], 0] > 0:
                extra.append(V[F[f, j]])
                F[f, j] = len(V) + len(extra) - 1
    return np.vstack([V, extra]), F


def test_seam_split_sphere_is_welded_to_one_component():
    V, F = icosphere(2)
    Vs, Fs = split_at_seam(V, F)
    assert topo.topology_report(Fs, len(Vs)).boundary_edges > 0
    res = clean_mesh(Vs, Fs, **KW)
    assert len(res.V) == len(V) and res.genus == 0
    assert any("welded" in n for n in res.notes)


def test_inward_sphere_is_flipped_outward():
    V, F = icosphere(2)
    res = clean_mesh(V, F[:, ::-1], **KW)
    assert topo.signed_volume(res.V, res.F) > 0
    assert any("outward" in n for n in res.notes)


def test_inconsistent_winding_is_repaired_or_rejected():
    V, F = icosphere(2)
    F = F.copy()
    F[::7] = F[::7, ::-1]
    res = clean_mesh(V, F, **KW)
    assert topo.topology_report(res.F, len(res.V)).inconsistent_edges == 0
    with pytest.raises(Rejected, match="inconsistent winding"):
        clean_mesh(V, F, **{**KW, "repair_winding": False})


def test_open_mesh_rejected():
    V, F = grid_mesh(6)
    with pytest.raises(Rejected, match="open: 20 boundary edges in 1 loop"):
        clean_mesh(V, F, **KW)


def test_components_rejected_or_largest_kept():
    V1, F1 = icosphere(2)
    V2, F2 = icosphere(1)
    V = np.vstack([V1, V2 + 3])
    F = np.vstack([F1, F2 + len(V1)])
    with pytest.raises(Rejected, match="several components: 2"):
        clean_mesh(V, F, **KW)
    res = clean_mesh(V, F, **{**KW, "keep_largest_component": True})
    assert len(res.F) == len(F1)


def test_nan_and_degenerate_rejected():
    V, F = icosphere(1)
    Vn = V.copy()
    Vn[3] = np.nan
    with pytest.raises(Rejected, match="NaN"):
        clean_mesh(Vn, F, **KW)
    Vd = V.copy()
    a, b, c = F[0]
    Vd[c] = (Vd[a] + Vd[b]) / 2  # a zero-area face
    with pytest.raises(Rejected, match="zero-area"):
        clean_mesh(Vd, F, **KW)


def test_face_count_range():
    V, F = icosphere(1)
    with pytest.raises(Rejected, match="face count 80 outside"):
        clean_mesh(V, F, **{**KW, "min_faces": 100})
    with pytest.raises(Rejected, match="too many faces"):
        clean_mesh(V, F, **{**KW, "max_faces": 50})


def test_genus_recorded():
    V, F = torus()
    assert clean_mesh(V, F, **KW).genus == 1


def test_normalize_unit_diagonal_and_inverse():
    V, F = icosphere(2)
    V = V * [3, 1, 2] + [5, -1, 7]
    Vn, c, s = normalize(V)
    assert np.linalg.norm(Vn.max(0) - Vn.min(0)) == pytest.approx(1.0)
    assert np.allclose((Vn.max(0) + Vn.min(0)) / 2, 0)
    assert np.allclose(Vn / s + c, V)


def test_find_meshes_follows_folder_links_once_and_skips_hidden(tmp_path):
    from srcurvann.dataset.select import find_meshes

    real = tmp_path / "collection"
    (real / "sub").mkdir(parents=True)
    (real / "sub" / "a.ply").write_text("")
    (real / "b.OFF").write_text("")
    (real / ".cache").mkdir()
    (real / ".cache" / "c.ply").write_text("")
    (real / "notes.txt").write_text("")
    view = tmp_path / "view"
    view.mkdir()
    (view / "scans").symlink_to(real, target_is_directory=True)
    (real / "sub" / "loop").symlink_to(real, target_is_directory=True)    # a link loop ends
    got = find_meshes(view, [".ply", ".off"])
    assert [n for n, _ in got] == ["scans__b", "scans__sub__a"]

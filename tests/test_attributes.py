"""Per-vertex attributes through a repair: the originals keep theirs bit for bit, new vertices
get values harmonic from the hole's boundary (inside its range), new normals are the surface's;
the CLI reads and writes them in PLY, OBJ and OFF."""
import numpy as np
import pytest

from srcurvann.cli import main as cli_main
from srcurvann.mesh import topology as topo
from srcurvann.mesh.io import load_mesh_data, save_mesh
from srcurvann.repair.attributes import extend_attributes
from srcurvann.roi.fill import liepa_fill
from test_repair import bumpy_sphere, perforated


def colored_perforated():
    V, F = bumpy_sphere()
    p = perforated(V, F)
    z = (p.V[:, 2] - p.V[:, 2].min()) / np.ptp(p.V[:, 2])
    color = np.stack([np.rint(255 * z), np.rint(255 * (1 - z)), np.full(len(z), 40),
                      np.full(len(z), 255)], 1).astype(np.uint8)          # a gradient along z
    quality = (p.V[:, 0] * 10).astype(np.float32)
    normal = p.V / np.linalg.norm(p.V, axis=1, keepdims=True)
    return p, {"normal": normal, "color": color, "quality": quality}


def test_new_vertices_get_harmonic_values_inside_their_boundary_range():
    p, attrs = colored_perforated()
    fill = liepa_fill(p.V, p.F)
    out = extend_attributes(attrs, fill.V, fill.F, len(p.V))
    n = len(p.V)
    for k, a in attrs.items():
        assert out[k].dtype == a.dtype and len(out[k]) == len(fill.V)
        assert np.array_equal(out[k][:n], a)                                # bit for bit
    for h in fill.holes:
        loop, new = h["loops"][0], h["vertices"]
        c = out["color"][new].astype(int)
        assert (c >= attrs["color"][loop].min(0)).all() and (c <= attrs["color"][loop].max(0)).all()
        # a linear field (z) is nearly reproduced by the harmonic interpolation
        z_true = 255 * (fill.V[new, 2] - p.V[:, 2].min()) / np.ptp(p.V[:, 2])
        assert np.abs(c[:, 0] - z_true).max() < 12
    N = out["normal"][n:]
    assert np.allclose(np.linalg.norm(N, axis=1), 1.0)
    assert (np.einsum("ij,ij->i", N, fill.V[n:]) > 0).all()                 # outward


@pytest.mark.parametrize("ext", [".ply", ".obj", ".off"])
def test_cli_repair_keeps_colors_of_the_originals(tmp_path, capsys, ext):
    p, attrs = colored_perforated()
    src = tmp_path / f"in{ext}"
    notes = save_mesh(src, p.V, p.F, attrs)
    out = tmp_path / f"out{ext}"
    rc = cli_main(["repair", str(src), "-o", str(out), "--inpainter", "identity",
                   "--models", str(tmp_path / "none")])
    err = capsys.readouterr().err
    assert rc == 0, err
    d = load_mesh_data(out)
    n = len(p.V)
    assert np.array_equal(d.V[:n], p.V)
    assert topo.topology_report(d.F, len(d.V)).boundary_edges == 0
    c = d.attributes["color"]
    assert len(c) == len(d.V) and np.array_equal(c[:n, :3], attrs["color"][:, :3])
    if ext == ".ply":
        assert np.array_equal(d.attributes["quality"][:n], attrs["quality"])
        assert np.array_equal(d.attributes["normal"][:n], attrs["normal"])
        assert d.attributes["quality"].dtype == np.float32
    else:                                  # the format holds colors only, and says so
        assert len(notes) == 1 and f"{ext} keeps no per-vertex" in notes[0]
        assert "quality" in notes[0] and set(d.attributes) == {"color"}

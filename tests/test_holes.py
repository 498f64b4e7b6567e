"""Hole sizes and selection: known answers on a grid with square holes; `srcurvann holes` lists
them largest first; `srcurvann repair` leaves the holes the flags name open and reports them."""
import numpy as np

from srcurvann.cli import main as cli_main
from srcurvann.mesh import topology as topo
from srcurvann.mesh.io import load_mesh, save_mesh
from srcurvann.roi.holes import hole_table, select_holes
from conftest import grid_mesh


def holed_grid(n=21, holes=((5, 5, 2), (13, 12, 4))):
    """An open ``n x n`` grid (unit spacing) with square holes: the faces inside the square of
    side ``s`` at corner ``(i, j)`` removed, leaving a ``4 s``-edge hole."""
    V, F = grid_mesh(n)
    c = V[F].mean(1)
    gone = np.zeros(len(F), bool)
    for i, j, s in holes:
        gone |= (c[:, 0] > i) & (c[:, 0] < i + s) & (c[:, 1] > j) & (c[:, 1] < j + s)
    V2, F2, _ = topo.remove_unreferenced(V, F[~gone])
    return V2, F2


def test_hole_sizes_have_their_known_values():
    V, F = holed_grid()
    rows = hole_table(V, topo.boundary_loops(F))
    assert [r["edges"] for r in rows] == [80, 16, 8]          # the border, the 4x4, the 2x2
    border, big, small = rows
    assert np.isclose(border["perimeter"], 80) and np.isclose(big["perimeter"], 16)
    assert np.isclose(big["diameter"], 4 * 2 ** 0.5) and np.isclose(small["area"], 4.0)
    assert np.isclose(big["area"], 16.0) and np.isclose(border["area"], 400.0)
    diag = np.linalg.norm(np.ptp(V, 0))
    assert np.isclose(big["diameter_rel"], 4 * 2 ** 0.5 / diag)


def test_selection_by_edges_diameter_and_border():
    V, F = holed_grid()
    rows = hole_table(V, topo.boundary_loops(F))
    assert select_holes(rows) == ([0, 1, 2], {})
    fill, skip = select_holes(rows, keep_border=True, max_edges=10)
    assert fill == [2] and set(skip) == {0, 1}
    assert "--keep-border" in skip[0] and "max_hole_edges=10" in skip[1]
    fill, skip = select_holes(rows, max_diameter=0.2)
    assert fill == [1, 2] and "max_hole_diameter=0.2" in skip[0]


def test_holes_command_lists_every_hole_largest_first(tmp_path, capsys):
    V, F = holed_grid()
    save_mesh(tmp_path / "g.ply", V, F)
    assert cli_main(["holes", str(tmp_path / "g.ply")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].endswith("3 holes")
    assert [int(ln.split()[1]) for ln in out[2:]] == [80, 16, 8]
    assert cli_main(["holes", str(tmp_path / "missing.ply")]) == 1


def test_repair_leaves_the_border_and_big_holes_open(tmp_path, capsys):
    V, F = holed_grid()
    V = np.c_[V[:, :2], 0.02 * np.sin(V[:, 0]) * np.cos(V[:, 1])]     # not flat
    save_mesh(tmp_path / "g.ply", V, F)
    rc = cli_main(["repair", str(tmp_path / "g.ply"), "-o", str(tmp_path / "out.ply"),
                   "--keep-border", "--max-hole-edges", "10", "--inpainter", "identity"])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert "1 deformed" in err or "1 with the coarse fill kept" in err
    assert "2 left open" in err and "--keep-border" in err and "max_hole_edges=10" in err
    V2, F2 = load_mesh(tmp_path / "out.ply")
    assert np.array_equal(V2[: len(V)], V)
    assert sorted(map(len, topo.boundary_loops(F2))) == [16, 80]        # the 2x2 one is closed
    rc = cli_main(["repair", str(tmp_path / "g.ply"), "-o", str(tmp_path / "all.ply"),
                   "--keep-border", "--inpainter", "identity"])
    assert rc == 0
    assert [len(lp) for lp in topo.boundary_loops(load_mesh(tmp_path / "all.ply")[1])] == [80]

"""The practitioner's toolbox: reconstructed regions marked in every output (PLY properties, OBJ
groups and materials, ``--fill-color``, the API's masks), ``--inpainter none``, ``--holes-touching``,
``--report DIR``, the light install's missing-extra errors, progress lines for a front end, and
the Blender add-on's engine side (no ``bpy``: tests/test_blender.py has Blender itself)."""
from __future__ import annotations

import html.parser
import struct
from pathlib import Path
import sys
import zlib

import numpy as np
import pytest
import trimesh

import srcurvann
from srcurvann.blender import engine as eng
from srcurvann.cli import main as cli_main
from srcurvann.core import extras
from srcurvann.mesh import topology as topo
from srcurvann.mesh.io import FILL_GROUP, SCAN_GROUP, load_mesh, save_mesh
from srcurvann.repair.run import run_baseline
from srcurvann.repair.settings import RepairSettings
from test_repair import bumpy_sphere, perforated


@pytest.fixture(scope="module")
def holed(tmp_path_factory):
    V, F = bumpy_sphere(subdiv=3)
    p = perforated(V, F)
    path = tmp_path_factory.mktemp("in") / "scan.ply"
    save_mesh(path, p.V, p.F)
    return path, p


def ply_raw(path):
    m = trimesh.load(path, process=False)
    raw = m.metadata["_ply_raw"]
    return m, raw["vertex"]["data"], raw["face"]["data"]


def test_ply_output_marks_new_vertices_and_filled_faces(holed, tmp_path):
    src, p = holed
    out = tmp_path / "out.ply"
    assert cli_main(["repair", str(src), "-o", str(out), "--inpainter", "identity"]) == 0
    m, vd, fd = ply_raw(out)                              # read back by another library
    n, k = len(p.V), len(p.F)
    assert np.array_equal(m.vertices[:n], p.V)
    assert not vd["new"][:n].any() and vd["new"][n:].all() and len(m.vertices) > n
    filled = fd["filled"].astype(bool)
    assert not filled[:k].any() and filled[k:].all()
    # the filled faces are exactly those that close the holes: without them the input's loops
    loops = topo.boundary_loops(np.asarray(m.faces)[~filled])
    assert sorted(map(len, loops)) == sorted(map(len, topo.boundary_loops(p.F)))
    assert topo.topology_report(np.asarray(m.faces), len(m.vertices)).boundary_edges == 0


def test_obj_output_groups_the_fill_with_its_material(holed, tmp_path):
    src, p = holed
    out = tmp_path / "out.obj"
    assert cli_main(["repair", str(src), "-o", str(out), "--inpainter", "none",
                     "--fill-color", "10,200,30"]) == 0
    text = out.read_text()
    assert text.splitlines()[1] == "mtllib out.mtl"
    mtl = (tmp_path / "out.mtl").read_text()
    assert f"newmtl {FILL_GROUP}\nKd 0.0392157 0.784314 0.117647" in mtl
    scene = trimesh.load(out, process=False, group_material=False)     # one geometry per material
    faces = {g.visual.material.name: g for g in scene.geometry.values()}
    assert set(faces) == {FILL_GROUP, SCAN_GROUP}
    assert len(faces[SCAN_GROUP].faces) == len(p.F) and len(faces[FILL_GROUP].faces) > 0
    assert np.allclose(faces[FILL_GROUP].visual.material.main_color[:3], [10, 200, 30], atol=1)


def test_fill_color_paints_only_the_new_vertices(holed, tmp_path):
    src, p = holed
    out = tmp_path / "out.ply"
    assert cli_main(["repair", str(src), "-o", str(out), "--inpainter", "none",
                     "--fill-color", "255,0,128"]) == 0
    m, vd, _ = ply_raw(out)
    rgb = np.stack([vd["red"], vd["green"], vd["blue"]], 1)
    new = vd["new"].astype(bool)
    assert (rgb[new] == [255, 0, 128]).all()
    assert (rgb[~new] == 255).all()                        # an uncolored input: white
    for bad in ("255,0", "1,2,300", "a,b,c"):
        with pytest.raises(SystemExit):
            cli_main(["repair", str(src), "-o", str(out), "--fill-color", bad])


def test_the_api_returns_the_masks(holed, tmp_path):
    _, p = holed
    mesh = trimesh.Trimesh(p.V, p.F, process=False)
    out, report = srcurvann.repair(mesh, inpainter="none")
    n, k = len(p.V), len(p.F)
    assert np.array_equal(out.vertex_attributes["new"], np.arange(len(out.vertices)) >= n)
    assert np.array_equal(out.face_attributes["filled"], np.arange(len(out.faces)) >= k)
    out.export(Path(tmp_path) / "api.ply")                  # trimesh's own writer takes them
    (V2, F2), rep = srcurvann.repair((p.V, p.F), inpainter="none")
    assert rep.new_vertex.shape == (len(V2),) and rep.filled_face.shape == (len(F2),)
    assert rep.new_vertex.sum() == rep.new_vertices


def test_inpainter_none_is_the_coarse_fill_alone(holed, tmp_path):
    _, p = holed
    (V2, F2), report = srcurvann.repair((p.V, p.F), inpainter="none")
    assert report.source.startswith("none") and report.count("deformed") == 0
    assert report.count("filled") == len(topo.boundary_loops(p.F))
    assert report.checks["closed"] and report.checks["manifold"]
    Vl, Fl, _ = run_baseline("liepa", p.V, p.F, RepairSettings.defaults())
    assert np.array_equal(V2, Vl) and np.array_equal(F2, Fl)   # Liepa's row, the same bytes


def test_holes_touching_a_selection_repairs_only_those(holed, tmp_path):
    _, p = holed
    loops = topo.boundary_loops(p.F)
    sel = np.zeros(len(p.V), np.uint8)
    sel[loops[0][0]] = 1                                   # one vertex on the first hole
    src = tmp_path / "sel.ply"
    save_mesh(src, p.V, p.F, {"selected": sel})
    out = tmp_path / "out.ply"
    assert cli_main(["repair", str(src), "-o", str(out), "--inpainter", "none",
                     "--holes-touching", "selected"]) == 0
    V2, F2 = load_mesh(out)
    left = sorted(map(len, topo.boundary_loops(F2)))
    assert left == sorted(map(len, loops[1:]))
    _, vd, _ = ply_raw(out)
    assert "selected" not in vd.dtype.names                # not written back
    assert cli_main(["repair", str(src), "-o", str(out), "--holes-touching", "nope"]) == 2


def png_pixels(path):
    """Decode one of our own 8-bit RGB PNGs (filter 0 rows)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = struct.unpack(">II", data[16:24])
    idat, pos = b"", 8
    while pos < len(data):
        n = struct.unpack(">I", data[pos:pos + 4])[0]
        if data[pos + 4:pos + 8] == b"IDAT":
            idat += data[pos + 8:pos + 8 + n]
        pos += 12 + n
    raw = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(h, 1 + 3 * w)
    return raw[:, 1:].reshape(h, w, 3)


class Images(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.src = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.src.append(dict(attrs)["src"])


def test_report_pictures_every_hole_with_the_fill_where_the_hole_is(holed, tmp_path):
    src, p = holed
    rep = tmp_path / "rep"
    assert cli_main(["repair", str(src), "-o", str(tmp_path / "out.ply"), "--inpainter",
                     "identity", "--report", str(rep)]) == 0
    page = (rep / "report.html").read_text()
    imgs = Images()
    imgs.feed(page)
    holes = len(topo.boundary_loops(p.F))
    for h in range(holes):
        for kind in ("before", "after", "fill", "input", "inpainted"):
            assert f"hole{h:04d}_{kind}.png" in imgs.src
    for name in imgs.src:
        px = png_pixels(rep / name)
        assert px.std() > 5, name                          # not blank
    for h in range(holes):
        after = png_pixels(rep / f"hole{h:04d}_after.png").astype(int)
        before = png_pixels(rep / f"hole{h:04d}_before.png").astype(int)
        c = after[96:160, 96:160]                          # the middle: where the hole is
        magenta = (c[..., 0] > 60) & (c[..., 2] > 60) & (c[..., 1] < 0.3 * c[..., 0])
        assert magenta.mean() > 0.5, h
        b = before[96:160, 96:160]
        assert ((b[..., 1] < 0.3 * b[..., 0]) & (b[..., 2] > 60)).mean() < 0.05
    assert "edges" in page and "diameter" in page and "seconds" in page


def test_report_for_a_folder_has_a_row_per_mesh(holed, tmp_path):
    src, _ = holed
    rep, out = tmp_path / "rep", tmp_path / "out"
    bad = tmp_path / "in" / "broken.ply"
    bad.parent.mkdir()
    bad.write_bytes(b"ply\nnot really\n")
    (tmp_path / "in" / "scan.ply").write_bytes(src.read_bytes())
    assert cli_main(["repair", str(tmp_path / "in"), "-o", str(out), "--inpainter", "none",
                     "--report", str(rep)]) == 1                 # one failed, the other went on
    page = (rep / "report.html").read_text()
    assert page.count("<tr>") == 3                               # a header and a row per mesh
    assert "scan/report.html" in page and "broken.ply" in page
    assert (rep / "scan" / "report.html").is_file()
    assert (rep / "scan" / "hole0000_after.png").is_file()


def test_a_missing_extra_is_one_line_and_exit_2(holed, tmp_path, monkeypatch, capsys):
    src, _ = holed
    monkeypatch.setitem(sys.modules, "cv2", None)                # as if not installed
    assert cli_main(["repair", str(src), "-o", str(tmp_path / "o.ply"), "--inpainter",
                     "telea"]) == 2
    err = capsys.readouterr().err
    assert "pip install 'srcurvann[pipeline]'" in err and "Traceback" not in err
    monkeypatch.setitem(sys.modules, "dvc", None)
    assert cli_main(["select", "--src", str(tmp_path), "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err
    assert err.strip().endswith("pip install 'srcurvann[pipeline]'") and "dvc" in err
    assert extras.hint(ImportError("x", name="pymeshlab")).endswith(extras.INSTALL)
    assert extras.hint(ImportError("x", name="numpy")) is None


def test_progress_lines_for_a_front_end(holed, tmp_path, monkeypatch, capsys):
    src, _ = holed
    monkeypatch.setenv("SRCURVANN_PROGRESS", "lines")
    assert cli_main(["repair", str(src), "-o", str(tmp_path / "o.ply"), "--inpainter",
                     "identity"]) == 0
    seen = [eng.progress(ln) for ln in capsys.readouterr().err.splitlines()]
    seen = [s for s in seen if s]
    assert seen[0] == ("holes", 0, 3) and seen[-1] == ("holes", 3, 3)


# the Blender add-on's engine side: files, command and merge, without Blender

def quad_grid_with_hole(n=6):
    """An n x n grid of quads (z = 0) without its middle quad: vertices, quads, triangles and
    their quads (as Blender's loop triangles would give them)."""
    ij = np.stack(np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij"), -1)
    V = np.c_[ij.reshape(-1, 2).astype(float), np.zeros((n + 1) ** 2)]
    idx = lambda i, j: i * (n + 1) + j                     # noqa: E731
    quads = [(idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1))
             for i in range(n) for j in range(n) if (i, j) != (n // 2, n // 2)]
    tris, poly = [], []
    for k, (a, b, c, d) in enumerate(quads):
        tris += [(a, b, c), (a, c, d)]
        poly += [k, k]
    return V, np.array(quads), np.array(tris), np.array(poly)


def test_ply_round_trip_and_command(tmp_path):
    V, _, T, _ = quad_grid_with_hole()
    sel = (V[:, 0] > 2).astype(np.uint8)
    eng.write_ply(tmp_path / "a.ply", V.astype(np.float32), T, {eng.SELECTED: sel})
    V2, F2, vp, fp = eng.read_ply(tmp_path / "a.ply")
    assert np.array_equal(V2, V) and np.array_equal(F2, T) and np.array_equal(vp["selected"], sel)
    m = trimesh.load(tmp_path / "a.ply", process=False)     # another reader agrees
    assert np.array_equal(m.faces, T)
    opt = eng.Options(max_hole_edges=50, keep_border=True, inpainter="none", selected_only=True)
    cmd = eng.command("srcurvann", "in.ply", "out.ply", opt)
    assert cmd[:5] == ["srcurvann", "repair", "in.ply", "-o", "out.ply"]
    assert "--keep-border" in cmd and cmd[cmd.index("--holes-touching") + 1] == eng.SELECTED
    assert cmd[cmd.index("--max-hole-edges") + 1] == "50" and "--strict" not in cmd
    with pytest.raises(eng.EngineError, match="not found at"):
        eng.find_engine(str(tmp_path / "nothing"))
    assert eng.last_error("srcurvann-progress holes 1/2\nrepair: x: bad\n") == "repair: x: bad"


def test_merge_plan_keeps_polygons_and_adds_the_fill(tmp_path):
    V, quads, T, P = quad_grid_with_hole()
    # the engine's output: the input's triangles but the first quad's two (removed, as a
    # crossing's resolution would), and a fill of the hole around one new vertex
    n = len(V)
    hole = [24, 31, 32, 25]                                # the middle quad's corners (n = 6)
    centre = np.array([3.5, 3.5, 0.1])
    V2 = np.vstack([V, centre])
    fill = np.array([(hole[k], hole[(k + 1) % 4], n) for k in range(4)])
    F2 = np.vstack([T[2:], fill])                          # the first quad's triangles gone
    new = np.arange(len(V2)) >= n
    filled = np.arange(len(F2)) >= len(T) - 2
    plan = eng.merge_plan(V, T, P, V2, F2, new, filled)
    assert np.array_equal(plan.vmap[:n], np.arange(n)) and plan.vmap[n] == -1
    assert np.array_equal(plan.new_coords, [centre]) and list(plan.new_ids) == [n]
    assert list(plan.drop_polygons) == [0] and len(plan.flip_polygons) == 0
    assert np.array_equal(plan.add_faces[plan.add_filled], fill)
    assert len(plan.add_faces[~plan.add_filled]) == 0      # nothing of quad 0 is left
    # a moved vertex is refused
    V3 = V2.copy()
    V3[5, 2] += 1e-6
    with pytest.raises(eng.EngineError, match="moved vertex 5"):
        eng.merge_plan(V, T, P, V3, F2, new, filled)
    # a reversed quad (both its triangles turned) is flipped, not replaced
    F4 = F2.copy()
    F4[0:2] = F4[0:2, ::-1]
    plan = eng.merge_plan(V, T, P, V2, F4, new, filled)
    assert list(plan.flip_polygons) == [1] and list(plan.drop_polygons) == [0]


BLOCK = """
import importlib.abc, sys
BLOCKED = set(sys.argv[1].split(","))
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named '{name}' (blocked)", name=name)
sys.meta_path.insert(0, Block())
from srcurvann.cli import main
sys.exit(main(sys.argv[2:]))
"""


@pytest.mark.slow
def test_the_core_install_repairs_without_any_pipeline_package(holed, tmp_path):
    """``repair``, ``holes`` and ``check`` run with every package of the pipeline extra made
    unimportable (the light install); a stage then says how to install the extra."""
    import subprocess

    src, p = holed
    blocked = ",".join(extras.PIPELINE_MODULES)

    def run(*argv):
        return subprocess.run([sys.executable, "-c", BLOCK, blocked, *argv],
                              capture_output=True, text=True, cwd=tmp_path)

    out = tmp_path / "o.ply"
    for argv in (["repair", str(src), "-o", str(out), "--report", str(tmp_path / "rep")],
                 ["holes", str(src)], ["check", str(src)]):
        r = run(*argv)
        assert r.returncode in (0, 1) and "blocked" not in r.stderr + r.stdout, (argv, r.stderr)
    V2, F2 = load_mesh(out)
    assert np.array_equal(V2[: len(p.V)], p.V)
    assert topo.topology_report(F2, len(V2)).boundary_edges == 0
    r = run("perforate", "--src", str(tmp_path), "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and r.stderr.strip().endswith(extras.INSTALL), r.stderr
    r = run("repair", str(src), "-o", str(out), "--inpainter", "biharmonic")
    assert r.returncode == 2 and extras.INSTALL in r.stderr and "Traceback" not in r.stderr

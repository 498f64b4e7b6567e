"""Textured scans stay textured: the originals' corner UVs and materials kept bit for bit, the
fill charted (in the chart around it, or one of its own where a seam crosses the hole) and its
texels painted; OBJ with its MTL and images, PLY with texcoord lists; Spot from the GSO layout."""
from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image

from srcurvann.cli import main as cli_main
from srcurvann.mesh import topology as topo
from srcurvann.mesh.io import load_mesh_data, save_mesh
from srcurvann.mesh.texture import Material, Texture, image_names, mtl_text, obj_text
from conftest import SHARED


def checker(w=256, h=128, n=8):
    """A colored checkerboard: no two neighbouring squares alike, no blank texel."""
    y, x = np.mgrid[0:h, 0:w]
    i, j = x * n // w, y * (n // 2) // h
    r = (60 + 25 * i) % 256
    g = (40 + 50 * j) % 256
    b = np.where((i + j) % 2, 220, 30)
    return np.stack([r, g, b], -1).astype(np.uint8)


def png(a) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(a).save(buf, format="PNG")
    return buf.getvalue()


def latlong_sphere(nu=32, nv=16):
    """A sphere (poles and rings) with latitude-longitude UVs: one chart, one seam at u = 0/1
    (corners there get u = 1 on the seam's far side)."""
    th = np.linspace(0, np.pi, nv + 1)[1:-1]
    ph = np.linspace(0, 2 * np.pi, nu, endpoint=False)
    ring = np.stack([np.sin(th)[:, None] * np.cos(ph), np.sin(th)[:, None] * np.sin(ph),
                     np.cos(th)[:, None] * np.ones_like(ph)], -1).reshape(-1, 3)
    V = np.vstack([[0, 0, 1], ring, [0, 0, -1]])
    vid = lambda a, b: 1 + a * nu + (b % nu)            # noqa: E731
    F, C = [], []
    uvs = {}

    def uvi(u, v):
        return uvs.setdefault((round(u, 12), round(v, 12)), len(uvs))

    for b in range(nu):
        u0, u1 = b / nu, (b + 1) / nu
        F.append((0, vid(0, b), vid(0, b + 1)))
        C.append((uvi((u0 + u1) / 2, 1.0), uvi(u0, 1 - 1 / nv), uvi(u1, 1 - 1 / nv)))
        for a in range(nv - 2):
            va, vb = 1 - (a + 1) / nv, 1 - (a + 2) / nv
            p, q, r, s = vid(a, b), vid(a + 1, b), vid(a + 1, b + 1), vid(a, b + 1)
            F += [(p, q, r), (p, r, s)]
            C += [(uvi(u0, va), uvi(u0, vb), uvi(u1, vb)), (uvi(u0, va), uvi(u1, vb), uvi(u1, va))]
        last = len(V) - 1
        F.append((last, vid(nv - 2, b + 1), vid(nv - 2, b)))
        C.append((uvi((u0 + u1) / 2, 0.0), uvi(u1, 1 / nv), uvi(u0, 1 / nv)))
    uv = np.array(sorted(uvs, key=uvs.get), np.float64)
    return V, np.array(F), uv, np.array(C)


def capped_cylinder(nu=32, nv=12, r=0.5, h=2.0):
    """A closed cylinder: its side's UVs in ``v`` 0.3..1 with a seam at u = 0/1 along x > 0,
    each cap mapped flat into the bottom strip."""
    ph = np.linspace(0, 2 * np.pi, nu, endpoint=False)
    zs = np.linspace(-h / 2, h / 2, nv + 1)
    side = np.stack([r * np.cos(ph)[None].repeat(nv + 1, 0), r * np.sin(ph)[None].repeat(nv + 1, 0),
                     zs[:, None].repeat(nu, 1)], -1).reshape(-1, 3)
    V = np.vstack([side, [[0, 0, -h / 2], [0, 0, h / 2]]])
    bot, top = len(V) - 2, len(V) - 1
    vid = lambda a, b: a * nu + (b % nu)                # noqa: E731
    F, C, uv = [], [], []

    def add(u, v):
        uv.append((u, v))
        return len(uv) - 1

    for a in range(nv):
        for b in range(nu):
            u0, u1 = b / nu, (b + 1) / nu
            v0, v1 = 0.3 + 0.7 * a / nv, 0.3 + 0.7 * (a + 1) / nv
            p, q, s_, t = vid(a, b), vid(a, b + 1), vid(a + 1, b + 1), vid(a + 1, b)
            F += [(p, q, s_), (p, s_, t)]
            c = [add(u0, v0), add(u1, v0), add(u1, v1), add(u0, v1)]
            C += [(c[0], c[1], c[2]), (c[0], c[2], c[3])]
    for cap, a, cx, sign in ((bot, 0, 0.25, -1), (top, nv, 0.75, 1)):
        for b in range(nu):
            i, j = vid(a, b), vid(a, b + 1)
            F.append((cap, j, i) if sign < 0 else (cap, i, j))
            pu = lambda k: (cx + 0.12 * np.cos(ph[k % nu]), 0.15 + 0.12 * np.sin(ph[k % nu]))  # noqa: E731
            cc, ci, cj = add(cx, 0.15), add(*pu(b)), add(*pu(b + 1))
            C.append((cc, cj, ci) if sign < 0 else (cc, ci, cj))
    return V, np.array(F), np.array(uv, np.float64), np.array(C)


def write_textured(folder: Path, name, V, F, uv, C, keep, image):
    tex = Texture(uv, C[keep], np.zeros(int(keep.sum()), np.int64),
                  [Material("skin", ["Kd 1 1 1", "map_Kd skin.png"], {"map_Kd": ("skin.png", png(image))})])
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "skin.png").write_bytes(png(image))
    (folder / f"{name}.mtl").write_text(mtl_text(tex.materials, {}))
    (folder / f"{name}.obj").write_text(obj_text(V, F[keep], tex, mtllib=f"{name}.mtl"))
    return folder / f"{name}.obj"


def near(V, F, point, radius):
    return np.linalg.norm(V[F].mean(1) - point, axis=1) < radius


def corner_uv_by_position(V, F, tex):
    """{frozenset of corner positions: {position: uv}} of every face."""
    out = {}
    for f, c in zip(F, tex.fuv):
        pos = [tuple(V[i]) for i in f]
        out[frozenset(pos)] = {p: tuple(tex.uv[k]) for p, k in zip(pos, c)}
    return out


def check_textured_repair(src, out, *, expect):
    d0, d1 = load_mesh_data(src), load_mesh_data(out)
    t0, t1 = d0.texture, d1.texture
    assert t1 is not None
    rep = topo.topology_report(d1.F, len(d1.V))
    assert rep.boundary_edges == 0 and rep.nonmanifold_edges == 0      # closed, manifold
    raw = trimesh.load(out.with_suffix(".obj"), process=False, force="mesh") \
        if out.suffix == ".obj" else None
    # the originals: unmoved, every kept face's corners' UVs bit for bit
    before = corner_uv_by_position(d0.V, d0.F, t0)
    after = corner_uv_by_position(d1.V, d1.F, t1)
    kept = [k for k in after if k in before]
    assert len(kept) == len(d0.F)
    assert all(after[k] == before[k] for k in kept)
    # the fill: new UVs in [0, 1], no UV triangle flipped against its chart
    fill = np.array([frozenset(tuple(d1.V[i]) for i in f) not in before for f in d1.F])
    assert fill.any()
    fuv = t1.fuv[fill]
    assert (fuv >= 0).all()
    assert ((t1.uv[fuv] >= 0) & (t1.uv[fuv] <= 1)).all()
    a, b, c = (t1.uv[fuv[:, k]] for k in range(3))
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    assert (area > 0).all() or (area < 0).all()
    names = [m.name for m in t1.materials]
    assert (expect == "own") == ("srcurvann_fill" in [names[m] for m in t1.material[fill]])
    # the texels under the fill: neither blank nor one color
    for m in np.unique(t1.material[fill]):
        img = np.array(Image.open(io.BytesIO(t1.materials[m].diffuse)).convert("RGB"))
        sel = fill & (t1.material == m)
        from srcurvann.repair.texture import _raster

        r, cc, _ = _raster(img.shape, t1.uv[t1.fuv[sel]], None)
        px = img[r, cc].reshape(-1, 3).astype(int)
        assert len(px) > 0
        assert not (px.sum(1) == 0).all() and px.std(0).max() > 2
    if raw is not None:                                   # another reader: trimesh
        assert raw.visual.uv is not None and raw.visual.material.image is not None
    return d1, fill


@pytest.fixture
def sphere_files(tmp_path):
    V, F, uv, C = latlong_sphere()
    keep = ~near(V, F, np.array([-1.0, 0.0, 0.0]), 0.35)         # across from the seam
    return write_textured(tmp_path / "in", "sphere", V, F, uv, C, keep, checker()), tmp_path


def test_a_hole_inside_one_chart_gets_the_charts_uvs(sphere_files):
    src, tmp = sphere_files
    out = tmp / "out" / "sphere.obj"
    out.parent.mkdir()
    assert cli_main(["repair", str(src), "-o", str(out), "--inpainter", "none"]) == 0
    check_textured_repair(src, out, expect="shared")
    assert (tmp / "out" / "sphere_skin.png").is_file()           # the atlas copied beside it
    assert "map_Kd sphere_skin.png" in (tmp / "out" / "sphere.mtl").read_text()
    assert "g srcurvann_fill" in out.read_text()


def test_a_seam_through_the_hole_gives_the_fill_a_chart_of_its_own(tmp_path):
    V, F, uv, C = capped_cylinder()
    keep = ~near(V, F, np.array([0.5, 0.0, 0.0]), 0.4)          # on the seam (u = 0/1)
    src = write_textured(tmp_path / "in", "tube", V, F, uv, C, keep, checker())
    out = tmp_path / "out" / "tube.obj"
    out.parent.mkdir()
    assert cli_main(["repair", str(src), "-o", str(out), "--inpainter", "none"]) == 0
    d1, fill = check_textured_repair(src, out, expect="own")
    assert (tmp_path / "out" / "tube_srcurvann_fill.png").is_file()


def test_ply_keeps_texcoords_and_its_texture(sphere_files):
    src, tmp = sphere_files
    d = load_mesh_data(src)
    ply = tmp / "ply" / "sphere.ply"
    ply.parent.mkdir()
    save_mesh(ply, d.V, d.F, texture=d.texture)
    back = load_mesh_data(ply)
    assert np.array_equal(back.texture.uv[back.texture.fuv], d.texture.uv[d.texture.fuv])
    assert back.texture.materials[0].diffuse == d.texture.materials[0].diffuse
    out = tmp / "ply" / "fixed.ply"
    assert cli_main(["repair", str(ply), "-o", str(out), "--inpainter", "none"]) == 0
    check_textured_repair(ply, out, expect="shared")
    m = trimesh.load(out, process=False)                         # trimesh reads the texcoords
    assert m.metadata["_ply_raw"]["face"]["data"]["texcoord"] is not None


def test_a_folder_keeps_each_meshs_textures_apart(tmp_path):
    V, F, uv, C = latlong_sphere()
    keep = ~near(V, F, np.array([-1.0, 0.0, 0.0]), 0.35)
    a = write_textured(tmp_path / "in" / "a", "scan", V, F, uv, C, keep, checker())
    b = write_textured(tmp_path / "in" / "b", "scan", V, F, uv, C, keep, checker()[::-1].copy())
    assert cli_main(["repair", str(tmp_path / "in"), "-o", str(tmp_path / "out"), "--inpainter",
                     "none"]) == 0
    ia = (tmp_path / "out" / "a" / "scan_skin.png").read_bytes()
    ib = (tmp_path / "out" / "b" / "scan_skin.png").read_bytes()
    assert ia != ib
    del a, b


def test_names_of_copied_images_never_collide():
    mats = [Material("a", [], {"map_Kd": ("x/t.png", b"1")}), Material("b", [], {"map_Kd": ("y/t.png", b"2")}),
            Material("c", [], {"map_Kd": ("t.png", b"1")})]
    names = image_names("scan", mats)
    assert names[(0, "map_Kd")] == "scan_t.png" and names[(1, "map_Kd")] == "scan_t-2.png"
    assert names[(2, "map_Kd")] == "scan_t.png"                   # the same bytes: one file


@pytest.mark.shared
def test_spot_perforated_keeps_its_texture(tmp_path):
    spot = SHARED / "gso-layout" / "Spot_Cow_Figurine" / "meshes" / "model.obj"
    if not spot.is_file():
        pytest.skip("no ../shared/meshes/gso-layout")
    d = load_mesh_data(spot)
    keep = ~(near(d.V, d.F, d.V[100], 0.08) | near(d.V, d.F, d.V[2000], 0.08))
    t = d.texture
    folder = tmp_path / "Spot" / "meshes"
    folder.mkdir(parents=True)
    (tmp_path / "Spot" / "materials" / "textures").mkdir(parents=True)
    (tmp_path / "Spot" / "materials" / "textures" / "texture.png").write_bytes(t.materials[0].diffuse)
    (folder / "model.mtl").write_text(mtl_text(t.materials, {}))
    src = folder / "model.obj"
    src.write_text(obj_text(d.V, d.F[keep], Texture(t.uv, t.fuv[keep], t.material[keep],
                                                   t.materials), mtllib="model.mtl"))
    out = tmp_path / "out" / "model.obj"
    out.parent.mkdir()
    assert cli_main(["repair", str(src), "-o", str(out)]) == 0
    d1 = load_mesh_data(out)
    before = corner_uv_by_position(d.V, d.F[keep], Texture(t.uv, t.fuv[keep], t.material[keep]))
    after = corner_uv_by_position(d1.V, d1.F, d1.texture)
    assert all(after[k] == before[k] for k in before)            # every original corner kept
    assert topo.topology_report(d1.F, len(d1.V)).boundary_edges == 0
    fill = np.array([k not in before for k in after])
    assert fill.any() and ((d1.texture.uv[d1.texture.fuv[fill]] >= 0)
                           & (d1.texture.uv[d1.texture.fuv[fill]] <= 1)).all()


def test_fill_color_paints_the_fill_texels_flat_and_ply_names_both_textures(tmp_path):
    V, F, uv, C = capped_cylinder()
    keep = ~near(V, F, np.array([0.5, 0.0, 0.0]), 0.4)
    src = write_textured(tmp_path / "in", "tube", V, F, uv, C, keep, checker())
    out = tmp_path / "out" / "tube.ply"
    out.parent.mkdir()
    assert cli_main(["repair", str(src), "-o", str(out), "--inpainter", "none",
                     "--fill-color", "0,255,0"]) == 0
    head = out.read_bytes().split(b"end_header")[0].decode()
    assert "comment TextureFile tube_skin.png" in head
    assert "comment TextureFile tube_srcurvann_fill.png" in head and "texnumber" in head
    fill_png = np.array(Image.open(tmp_path / "out" / "tube_srcurvann_fill.png").convert("RGB"))
    assert (fill_png.reshape(-1, 3) == [0, 255, 0]).all(1).mean() > 0.5
    raw = trimesh.load(out, process=False).metadata["_ply_raw"]["face"]["data"]
    filled = raw["filled"].astype(bool)
    assert (raw["texnumber"][filled] == 1).all() and (raw["texnumber"][~filled] == 0).all()


NO_PILLOW = r"""
import sys
sys.path.insert(0, "tests")
import numpy as np
from pathlib import Path
from test_texture import capped_cylinder, near, Material, Texture, mtl_text, obj_text
sys.modules["PIL"] = None                                 # the light install: no Pillow
from srcurvann.cli import main
root = Path(sys.argv[1])
V, F, uv, C = capped_cylinder()
keep = ~near(V, F, np.array([0.5, 0, 0]), 0.4)
tex = Texture(uv, C[keep], np.zeros(int(keep.sum()), np.int64),
              [Material("skin", ["map_Kd skin.png"], {"map_Kd": ("skin.png", b"x")})])
(root / "skin.png").write_bytes(b"not decoded")
(root / "t.mtl").write_text(mtl_text(tex.materials, {}))
(root / "t.obj").write_text(obj_text(V, F[keep], tex, mtllib="t.mtl"))
sys.exit(main(["repair", str(root / "t.obj"), "-o", str(root / "o.obj"), "--inpainter", "none"]))
"""


def test_without_pillow_the_uvs_are_made_and_the_images_copied(tmp_path):
    import subprocess
    import sys

    from conftest import REPO

    r = subprocess.run([sys.executable, "-c", NO_PILLOW, str(tmp_path)], capture_output=True,
                       text=True, cwd=REPO)
    assert r.returncode == 0, r.stderr
    assert "pip install 'srcurvann[texture]'" in r.stderr
    assert (tmp_path / "o_skin.png").read_bytes() == b"not decoded"    # copied as it was
    fill = tmp_path / "o_srcurvann_fill.png"
    assert fill.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    d = load_mesh_data(tmp_path / "o.obj")
    assert (d.texture.fuv >= 0).all() and topo.topology_report(d.F, len(d.V)).boundary_edges == 0


def test_glb_in_glb_out_with_its_image_embedded(tmp_path):
    V, F, uv, C = latlong_sphere()
    keep = ~near(V, F, np.array([-1.0, 0.0, 0.0]), 0.35)
    # glTF's layout: a vertex per (position, UV) pair, float32 throughout
    corner = np.stack([F[keep], C[keep]], -1).reshape(-1, 2)
    pairs, inv = np.unique(corner, axis=0, return_inverse=True)
    m = trimesh.Trimesh(V[pairs[:, 0]].astype(np.float32), inv.reshape(-1, 3), process=False)
    m.visual = trimesh.visual.TextureVisuals(uv=uv[pairs[:, 1]].astype(np.float32),
                                             image=Image.fromarray(checker()))
    src = tmp_path / "scan.glb"
    src.write_bytes(m.export(file_type="glb"))
    out = tmp_path / "fixed.glb"
    assert cli_main(["repair", str(src), "-o", str(out), "--inpainter", "none"]) == 0
    d0, d1 = load_mesh_data(src), load_mesh_data(out)
    before = corner_uv_by_position(d0.V, d0.F, d0.texture)
    after = corner_uv_by_position(d1.V, d1.F, d1.texture)
    assert all(after[k] == before[k] for k in before)            # originals' corners, exactly
    assert len(after) > len(before)
    w = trimesh.Trimesh(d1.V, d1.F, process=False)
    w.merge_vertices(merge_tex=True, merge_norm=True)            # weld glTF's seam splits
    assert topo.topology_report(np.asarray(w.faces), len(w.vertices)).boundary_edges == 0
    scene = trimesh.load(out, process=False)
    assert {n.split("_")[1] for n in scene.geometry} == {"input", "fill"}
    assert all(g.visual.material.baseColorTexture is not None for g in scene.geometry.values())

"""Segmentation into disks, SDF segmentation, hole masks and rendering of the patches stage."""
import numpy as np
import pytest
import trimesh

from srcurvann.core.seeding import rng_for
from srcurvann.dataset.patches import mesh_patches
from srcurvann.images import sdf as S
from srcurvann.images import segment
from srcurvann.images.colormap import RAINBOW
from srcurvann.images.masks import hole_mask
from srcurvann.images.parametrize import parametrize
from srcurvann.images.render import BACKGROUND, load_image, render_curvature, save_image
from srcurvann.mesh import topology as topo
from conftest import icosphere, torus

PATCH_KW = dict(image_size=64, margin=3, param="harmonic", fps_seeds=[2, 5, 10],
                sdf=dict(enabled=True, rays=20, cone_angle=120.0, max_clusters=4, smoothing=0.5),
                min_faces=30, min_faces_fraction=0.0, max_split_depth=8,
                curvature=dict(transform="arctan", scale=8.0),
                masks=dict(center_sigma=0.25, min_fraction=0.1, max_fraction=0.3))


def dumbbell():
    """Two balls of radius 1 joined by a neck of radius 0.3 (marching cubes of the union's
    distance field): a mesh with two thick parts and a thin one."""
    from skimage.measure import marching_cubes

    h = 0.06
    x, y, z = np.meshgrid(np.arange(-3.0, 3.0 + h, h), np.arange(-1.3, 1.3 + h, h),
                          np.arange(-1.3, 1.3 + h, h), indexing="ij")
    balls = np.minimum(np.sqrt((x + 1.7) ** 2 + y ** 2 + z ** 2),
                       np.sqrt((x - 1.7) ** 2 + y ** 2 + z ** 2)) - 1.0
    neck = np.maximum(np.sqrt(y ** 2 + z ** 2) - 0.3, np.abs(x) - 1.7)
    verts, faces, _, _ = marching_cubes(np.minimum(balls, neck), 0.0, spacing=(h, h, h))
    verts = verts + [-3.0, -1.3, -1.3]
    faces = faces[:, ::-1]                          # outward for skimage's orientation
    m = trimesh.Trimesh(verts, faces)
    if m.volume < 0:
        m.invert()
    return np.asarray(m.vertices, float), np.asarray(m.faces, np.int64)


def test_fps_and_split_pieces_of_a_torus_are_disks_covering_every_face():
    V, F = torus(n_major=48, n_minor=24)
    solver = segment.HeatGeodesics(V, F)
    for k in (2, 5, 10):
        _, label = segment.fps_patches(V, F, k, first=0, solver=solver)
        covered = np.zeros(len(F), int)
        for piece in segment.region_pieces(F, segment.merge_small(F, label, 20)):
            disks, dropped = segment.disk_pieces(V, F, piece, min_faces=20, max_depth=8)
            for faces, _ in disks:
                _, Fs, _ = topo.remove_unreferenced(V, F[faces])
                assert segment.why_not_disk(Fs) is None
                _, Fs2, _ = topo.remove_unreferenced(V, F[faces])
                assert len(topo.boundary_loops(Fs2)) == 1
                covered[faces] += 1
            for faces, why in dropped:
                assert "sliver" in why or "not a disk" in why
                covered[faces] += 1
        assert (covered == 1).all(), k          # a partition: nothing lost, nothing twice


def test_a_tube_is_cut_lengthwise_into_two_disks():
    V, F = torus(n_major=48, n_minor=16)
    # keep a quarter of the torus: a tube with two boundary loops
    ang = np.arctan2(V[:, 1], V[:, 0])
    keep = (ang[F] > 0).all(1) & (ang[F] < np.pi / 2).all(1)
    Vs, Fs, _ = topo.remove_unreferenced(V, F[keep])
    assert "2 boundary loops" in segment.why_not_disk(Fs)
    disks, dropped = segment.disk_pieces(Vs, Fs, np.arange(len(Fs)), min_faces=10, max_depth=1)
    assert len(disks) == 2 and not dropped


def test_merge_small_absorbs_islands():
    V, F = icosphere(3)
    label = (V[F].mean(1)[:, 2] > 0).astype(int)
    island = np.flatnonzero(np.linalg.norm(V[F].mean(1) - [0, 0, 1], axis=1) < 0.15)
    label[island] = 2
    out = segment.merge_small(F, label, min_faces=len(island) + 1)
    assert set(out[island]) == {1}
    assert (out[label != 2] == label[label != 2]).all()


def test_sdf_separates_the_thin_neck_of_a_dumbbell():
    V, F = dumbbell()
    C = V[F].mean(1)
    neck = np.abs(C[:, 0]) < 0.5
    bulb = np.abs(C[:, 0]) > 2.0
    raw = S.shape_diameter(V, F, n_rays=20)
    assert np.nanmedian(raw[neck]) == pytest.approx(0.6, rel=0.25)    # the neck's diameter
    assert np.nanmedian(raw[bulb]) > 2.5 * np.nanmedian(raw[neck])
    seg = S.sdf_segment(V, F, n_rays=20, cone_angle=120.0, max_clusters=4, smoothing=0.5, seed=0)
    assert seg.k >= 2
    neck_label = np.bincount(seg.label[neck]).argmax()
    assert (seg.label[bulb] != neck_label).mean() > 0.95


def test_alpha_expansion_smooths_noise_and_never_raises_the_energy():
    rng = np.random.default_rng(0)
    n = 200
    truth = (np.arange(n) >= n // 2).astype(int)
    P = np.where(truth[:, None] == [0, 1], 0.7, 0.3)
    flip = rng.random(n) < 0.15
    P[flip] = P[flip][:, ::-1]
    unary = -np.log(P)
    pairs = np.stack([np.arange(n - 1), np.arange(1, n)], 1)
    w = np.full(n - 1, 2.0)
    lab = S.alpha_expansion(unary, pairs, w)

    def energy(x):
        return unary[np.arange(n), x].sum() + w[x[:-1] != x[1:]].sum()

    assert energy(lab) <= energy(unary.argmin(1))
    assert (lab == truth).mean() > 0.95


@pytest.mark.parametrize("seed", range(5))
def test_hole_mask_covers_more_than_the_minimum_and_stays_inside(seed):
    V, F = icosphere(4)
    keep = (V[F][:, :, 2] > 0.1).all(1)
    Vs, Fs, _ = topo.remove_unreferenced(V, F[keep])
    p = parametrize(Vs, Fs, size=64, margin=3)
    r = render_curvature(p.uv, Fs, np.ones(len(Vs)), 64, transform="arctan", scale=8.0)
    hm = hole_mask(p.uv, Fs, r.face, rng=rng_for(seed, "masks", "t"), center_sigma=0.25,
                   min_fraction=0.1, max_fraction=0.3)
    assert hm.fraction > 0.1 and len(hm.vertices) > 0.1 * len(Vs)
    assert hm.fraction <= 0.3 + 1.0 / len(Vs)
    assert (r.valid[hm.mask > 0] == 255).all()             # never outside the patch
    assert set(np.unique(hm.mask)) == {0, 255}
    # one connected hole: its faces form one edge-connected piece
    assert topo.face_components(Fs[hm.faces])[0] == 1


def test_render_keeps_pixels_on_the_colormap_and_png_round_trips(tmp_path):
    V, F = icosphere(3)
    keep = (V[F][:, :, 2] > 0).all(1)
    Vs, Fs, _ = topo.remove_unreferenced(V, F[keep])
    p = parametrize(Vs, Fs, size=48, margin=2)
    H = Vs[:, 0] * 20.0                                       # a ramp of curvature
    r = render_curvature(p.uv, Fs, H, 48, transform="arctan", scale=8.0)
    inside = r.valid > 0
    assert ((r.face >= 0) == inside).all()
    assert (r.rgb[~inside] == BACKGROUND).all()
    lut = {tuple(c) for c in RAINBOW}
    assert all(tuple(c) in lut for c in r.rgb[inside])
    save_image(tmp_path / "c.png", r.rgb)
    assert (load_image(tmp_path / "c.png") == r.rgb).all()


def test_mesh_patches_gives_17_fps_images_on_a_sphere_and_sdf_ones_on_a_dumbbell():
    V, F = icosphere(4)
    images, dropped = mesh_patches(V / np.sqrt(12), F, name="s", seed=0, **PATCH_KW)
    fps = [r for r, *_ in images if r["method"] == "fps"]
    assert len(fps) == 17 and not dropped
    for row, rgb, mask, valid in images:
        assert rgb.shape == (64, 64, 3) and mask.shape == valid.shape == (64, 64)
        assert row["flipped"] == 0
        assert row["mask_fraction"] > 0.1
    V, F = dumbbell()
    images, _ = mesh_patches(V, F, name="d", seed=0, **PATCH_KW)
    assert sum(r["method"] == "sdf" for r, *_ in images) >= 2


def test_mask_stream_is_independent_of_perforate():
    a = rng_for(0, "masks", "m", "fps", 2, 0).random(4)
    b = rng_for(0, "perforate", "m").random(4)
    assert not np.allclose(a, b)

import numpy as np
import pytest

from srcurvann.core.seeding import rng_for
from srcurvann.dataset.synthetic import synthetic_shape
from srcurvann.mesh import topology as topo
from srcurvann.mesh.io import ply_bytes


def shape(i, faces=1500, grid=40):
    return synthetic_shape(rng_for(0, "synthetic", i), faces=faces, grid=grid)


@pytest.mark.parametrize("i", range(4))
def test_shapes_are_closed_manifold_single_and_sized(i):
    V, F, info = shape(i)
    rep = topo.topology_report(F, len(V))
    assert rep.closed_manifold and rep.components == 1 and rep.unreferenced_vertices == 0
    assert info["genus"] == rep.genus
    assert abs(len(F) - 1500) <= 2
    assert topo.signed_volume(V, F) > 0


def test_deterministic_and_seed_dependent():
    a = ply_bytes(*shape(1)[:2])
    assert a == ply_bytes(*shape(1)[:2])
    assert a != ply_bytes(*shape(2)[:2])


def test_curvature_variety_and_handles():
    import igl

    genus = []
    spread = []
    for i in range(8):
        V, F, info = shape(i, faces=3000, grid=64)
        genus.append(info["genus"])
        L = igl.cotmatrix(V, F)
        M = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)
        Hn = -(L @ V) / M.diagonal()[:, None] / 2
        H = np.sum(Hn * igl.per_vertex_normals(V, F), 1) * np.linalg.norm(V.max(0) - V.min(0))
        spread.append((np.percentile(H, 5), np.percentile(H, 95)))
    assert max(genus) >= 1, "some shapes must have handles"
    # both convex and concave regions, not a near-sphere of constant curvature
    assert all(lo < 0 < hi and hi - lo > 3 for lo, hi in spread)


def test_stored_coordinates_are_quantized_so_ulp_noise_cannot_change_them():
    from srcurvann.dataset.synthetic import QUANTUM, quantize

    rng = np.random.default_rng(0)
    V = rng.uniform(-1.4, 1.4, size=(1000, 3))
    q = quantize(V)
    assert np.array_equal(q / QUANTUM, np.round(q / QUANTUM)) and np.abs(q - V).max() <= QUANTUM / 2
    noisy = V * (1 + rng.choice([-1, 1], size=V.shape) * 2.0 ** -52)   # one ULP of noise
    assert (quantize(noisy) != q).mean() < 1e-3


def test_remeshed_vertices_lie_on_the_level_set_with_even_triangles():
    from scipy import ndimage
    from skimage.measure import marching_cubes

    from srcurvann.dataset.synthetic import BOX, implicit_field, remesh_on_field

    f, h, _ = implicit_field(rng_for(0, "synthetic", 3), 48)
    V, F, _, _ = marching_cubes(f, level=0.0, spacing=(h, h, h), allow_degenerate=False)
    V, F = remesh_on_field(V - BOX, F.astype(np.int64), 2000, f, h)
    rep = topo.topology_report(F, len(V))
    assert rep.closed_manifold and abs(len(F) - 2000) <= 2
    level = ndimage.map_coordinates(f, ((V + BOX) / h).T, order=1, mode="nearest")
    assert np.abs(level).max() < 1e-3 * h
    e = np.linalg.norm(V[F] - V[np.roll(F, 1, axis=1)], axis=2)          # (m, 3) edge lengths
    assert np.percentile(e, 99) / np.percentile(e, 1) < 4.0               # even sizes


def test_more_faces_than_marching_cubes_gives_are_reached_by_subdivision():
    from skimage.measure import marching_cubes

    from srcurvann.dataset.synthetic import BOX, implicit_field, remesh_on_field

    f, h, _ = implicit_field(rng_for(0, "synthetic", 2), 24)
    V, F, _, _ = marching_cubes(f, level=0.0, spacing=(h, h, h), allow_degenerate=False)
    assert len(F) < 3000
    V, F = remesh_on_field(V - BOX, F.astype(np.int64), 3000, f, h)
    assert topo.topology_report(F, len(V)).closed_manifold and abs(len(F) - 3000) <= 2

import numpy as np
import pytest

from srcurvann.images.segment import HeatGeodesics, fps_patches, is_disk, region_pieces
from srcurvann.mesh import topology as topo
from conftest import icosphere, torus


def test_heat_geodesics_on_a_sphere_follow_great_circles():
    V, F = icosphere(4)
    d = HeatGeodesics(V, F).distance(0)
    exact = np.arccos(np.clip(V @ V[0], -1, 1))
    assert np.abs(d - exact).max() < 0.05 * np.pi


@pytest.mark.parametrize("k", [2, 5, 10])
def test_sphere_cells_are_balanced_disks(k):
    V, F = icosphere(4)
    seeds, label = fps_patches(V, F, k, first=0)
    assert len(set(seeds.tolist())) == k and set(label.tolist()) == set(range(k))
    pieces = region_pieces(F, label)
    assert len(pieces) == k
    for faces in pieces:
        _, Fp, _ = topo.remove_unreferenced(V, F[faces])
        assert is_disk(Fp)
    area = np.bincount(label, weights=topo.face_areas(V, F))
    assert area.max() / area.min() < 3.0


def test_is_disk_rejects_annulus_and_closed():
    V, F = torus()
    assert not is_disk(F)
    ring = (np.abs(V[F][:, :, 2]) < 0.2).all(1) & (V[F][:, :, 0] ** 2 + V[F][:, :, 1] ** 2 > 1.0).all(1)
    _, Fa, _ = topo.remove_unreferenced(V, F[ring])
    assert len(topo.boundary_loops(Fa)) == 2 and not is_disk(Fa)

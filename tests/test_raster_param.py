import numpy as np
import pytest

from srcurvann.images.parametrize import parametrize
from srcurvann.images.raster import rasterize
from srcurvann.mesh import topology as topo
from conftest import grid_mesh, icosphere


def cap(subdivisions=4, z0=0.3):
    """A spherical cap (a disk) cut from an icosphere."""
    V, F = icosphere(subdivisions)
    keep = (V[F][:, :, 2] > z0).all(1)
    V2, F2, _ = topo.remove_unreferenced(V, F[keep])
    return V2, F2


@pytest.mark.parametrize("method", ["harmonic", "lscm"])
def test_cap_maps_flip_free_inside_the_margin(method):
    V, F = cap()
    p = parametrize(V, F, method=method, size=128, margin=4)
    assert p.flipped == 0
    assert p.uv.min() >= 4 - 1e-9 and p.uv.max() <= 124 + 1e-9
    # the outside view is not mirrored
    a, b, c = p.uv[F[:, 0]], p.uv[F[:, 1]], p.uv[F[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    assert (cross < 0).all()  # counterclockwise on screen (rows grow downward), as seen from outside


def test_not_a_disk_is_rejected():
    V, F = icosphere(2)
    with pytest.raises(ValueError, match="one boundary loop"):
        parametrize(V, F)


def test_rasterize_interpolates_linear_fields_exactly():
    V, F = grid_mesh(9)
    uv = V[:, :2] * 12 + 10          # 96 x 96 pixels of a 128 image
    f = 0.3 * uv[:, 0] - 0.7 * uv[:, 1] + 2
    img, face = rasterize(uv, F, np.stack([f, np.ones(len(f))], 1), 128, background=-1)
    inside = face >= 0
    rows, cols = np.nonzero(inside)
    assert np.allclose(img[inside, 0], 0.3 * (cols + 0.5) - 0.7 * (rows + 0.5) + 2)
    assert np.allclose(img[inside, 1], 1.0) and np.all(img[~inside] == -1)
    assert inside.sum() == 96 * 96      # pixel centers inside [10, 106)^2


def test_rasterized_area_matches_triangle_area():
    V, F = cap()
    p = parametrize(V, F, size=128)
    _, face = rasterize(p.uv, F, np.zeros(len(V)), 128)
    a, b, c = p.uv[F[:, 0]], p.uv[F[:, 1]], p.uv[F[:, 2]]
    area = 0.5 * np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])).sum()
    assert abs((face >= 0).sum() - area) / area < 0.02

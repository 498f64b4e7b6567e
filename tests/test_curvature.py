import numpy as np
import pytest

from srcurvann.images.colormap import (RAINBOW, color_to_curvature, color_to_t, curvature_to_color,
                                       squash, unsquash)
from srcurvann.images.curvature import mean_curvature
from srcurvann.mesh import topology as topo
from conftest import icosphere


@pytest.mark.parametrize("r", [0.25, 1.0, 3.0])
def test_sphere_mean_curvature_is_one_over_r_and_positive(r):
    V, F = icosphere(4, r)
    H = mean_curvature(V, F)
    assert np.allclose(H, 1.0 / r, rtol=0.01)
    assert np.allclose(mean_curvature(V, F[:, ::-1]), -1.0 / r, rtol=0.01)  # inward: concave


def cylinder(r=0.5, h=4.0, n=64, rows=60):
    """An open cylinder with outward normals."""
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    z = np.linspace(-h / 2, h / 2, rows)
    A, Z = np.meshgrid(a, z, indexing="ij")
    V = np.stack([r * np.cos(A), r * np.sin(A), Z], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n), np.arange(rows - 1), indexing="ij")
    p = i * rows + j
    q = ((i + 1) % n) * rows + j
    F = np.concatenate([np.stack([p, q, q + 1], -1).reshape(-1, 3), np.stack([p, q + 1, p + 1], -1).reshape(-1, 3)])
    return V, F.astype(np.int64)


@pytest.mark.parametrize("r", [0.5, 2.0])
def test_cylinder_mean_curvature_is_one_over_2r(r):
    V, F = cylinder(r=r, h=8 * r)
    H = mean_curvature(V, F)
    interior = np.abs(V[:, 2]) < 2 * r
    assert np.allclose(H[interior], 1.0 / (2 * r), rtol=0.01)
    # boundary vertices borrow their interior neighbors' value instead of the biased formula
    B = np.unique(topo.boundary_halfedges(F))
    assert np.allclose(H[B], 1.0 / (2 * r), rtol=0.02)


@pytest.mark.parametrize("transform", ["arctan", "clip"])
def test_colormap_round_trip_within_one_step(transform):
    scale = 20.0
    H = np.linspace(-scale * 0.99, scale * 0.99, 5001)
    rgb = curvature_to_color(H, transform=transform, scale=scale)
    t = squash(-H, transform=transform, scale=scale)
    t_back = color_to_t(rgb)
    assert np.abs(t_back - t).max() <= 1.0 / 255 + 1e-9
    H_back = color_to_curvature(rgb, transform=transform, scale=scale)
    step = np.abs(unsquash(t + 1 / 255, transform=transform, scale=scale)
                  - unsquash(t, transform=transform, scale=scale))
    assert np.all(np.abs(H_back - H) <= step + 1e-9)


def test_colormap_convention_blue_convex_green_flat_red_concave():
    kw = dict(transform="arctan", scale=20.0)
    convex, flat, concave = curvature_to_color(np.array([200.0, 0.0, -200.0]), **kw)
    assert convex[2] > 200 and convex[0] < 30          # blue
    assert flat[1] == 255 and flat[0] < 5 and flat[2] < 5  # green
    assert concave[0] > 200 and concave[2] < 30        # red


def test_lut_is_a_monotone_rainbow_and_decodes_off_curve_colors():
    assert RAINBOW.shape == (256, 3) and RAINBOW.dtype == np.uint8
    assert np.array_equal(np.rint(color_to_t(RAINBOW) * 255), np.arange(256))
    # a color blended off the curve decodes to the nearest point on it
    assert color_to_t(np.array([10, 250, 12])) == pytest.approx(0.5, abs=0.02)


def test_unknown_transform_is_rejected():
    with pytest.raises(ValueError, match="unknown curvature transform"):
        squash([0.0], transform="log", scale=1.0)

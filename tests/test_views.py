"""Test-time dihedral views (the inverse transforms, the mean over views, routing, a repair) and
the fixed gain on the prior's correction."""
import numpy as np
import pytest

from srcurvann.data import dihedral
from srcurvann.inpaint import get_inpainter
from srcurvann.inpaint.base import Inpainter
from srcurvann.inpaint.ensemble import Ensemble
from srcurvann.inpaint.views import ORDER, DihedralViews, undo_dihedral
from srcurvann.mesh import topology as topo
from srcurvann.repair.core import repair_mesh, with_views
from srcurvann.roi.source import ImageInpainting
from conftest import settings
from test_adapt import _case, tiny_net
from test_repair import KW


class Ramp(Inpainter):
    """Fills every hole pixel with its column's position, 0 at the left, 1 at the right: as far
    from equivariant as a completion can be."""
    name, scalar = "ramp", True

    def _fill_t(self, t, hole, valid):
        W = t.shape[-1]
        return np.broadcast_to(np.arange(W) / (W - 1), t.shape).copy()


def _disk(size=16):
    y, x = np.mgrid[:size, :size] - (size - 1) / 2
    valid = x ** 2 + y ** 2 <= (size / 2) ** 2
    hole = valid & (x ** 2 + y ** 2 <= (size / 4) ** 2)
    t = np.random.default_rng(0).random((size, size))
    return t[None], hole[None], valid[None]


def test_undo_dihedral_inverts_every_transform_and_the_views_are_groups():
    a = np.random.default_rng(1).random((2, 5, 5))
    for k in range(8):
        assert np.array_equal(undo_dihedral(dihedral(a, k), k), a)
    assert sorted(ORDER) == list(range(8))
    # the first 2 and 4 views are closed under composition: a mean over them is invariant
    for n in (2, 4):
        views = {dihedral(a, k).tobytes() for k in ORDER[:n]}
        for k in ORDER[:n]:
            assert {dihedral(dihedral(a, j), k).tobytes() for j in ORDER[:n]} == views


def test_views_average_a_non_equivariant_completion_and_keep_known_pixels():
    t, hole, valid = _disk()
    one = Ramp().complete_t(t, hole, valid)
    two = DihedralViews(Ramp(), 2).complete_t(t, hole, valid)
    h = hole & valid
    assert np.ptp(one[h]) > 0.3                                  # the ramp across the hole
    assert np.allclose(two[h], 0.5)                              # its mirror cancels it
    assert np.array_equal(two[~h], t[~h])                        # known pixels untouched
    assert np.array_equal(DihedralViews(Ramp(), 1).complete_t(t, hole, valid), one)


def test_views_leave_an_equivariant_inpainter_as_it_is():
    t, hole, valid = _disk(24)
    inner = get_inpainter("biharmonic")
    a = inner.complete_t(t, hole, valid)
    b = DihedralViews(inner, 8).complete_t(t, hole, valid)
    assert np.abs(a - b).max() < 1e-6


def test_views_route_through_an_ensemble_and_refuse_what_they_cannot_view():
    large, small = tiny_net(0), tiny_net(1)
    ens = Ensemble([large], small=Ensemble([small]), small_edges=10)
    v = DihedralViews(ens, 4)
    assert v.routes and v.for_hole(100) is v
    routed = v.for_hole(5)
    assert isinstance(routed, DihedralViews) and routed.inner is ens.small and routed.views == 4
    with pytest.raises(ValueError, match="views must be one of"):
        DihedralViews(ens, 3)
    with pytest.raises(ValueError, match="scalar"):
        DihedralViews(Inpainter(), 2)                          # an RGB-only inpainter
    identity = ImageInpainting(get_inpainter("identity"))
    assert with_views(identity, 8) is identity
    with pytest.raises(ValueError, match="repair.views"):
        settings(views=3)


def test_a_repair_with_views_keeps_originals_and_closes_the_mesh():
    V, F, p = _case()
    s1 = settings(**KW, probe=0)
    s8 = settings(**KW, probe=0, views=8)
    r1 = repair_mesh(p.V, p.F, ImageInpainting(Ramp()), s1)     # (a fresh curvunet is the
    r8 = repair_mesh(p.V, p.F, ImageInpainting(Ramp()), s8)     # identity: no difference)
    assert np.array_equal(r8.V[:len(p.V)], p.V)
    rep = topo.topology_report(r8.F, len(r8.V))
    assert rep.boundary_edges == 0 and rep.nonmanifold_edges == 0 and rep.components == 1
    assert topo.signed_volume(r8.V, r8.F) > 0
    assert np.array_equal(r1.F, r8.F)                          # the same fill, other positions
    assert not np.array_equal(r1.V, r8.V)


def test_a_gain_of_zero_is_the_identity_and_a_gain_between_moves_between():
    V, F, p = _case()
    ident = repair_mesh(p.V, p.F, ImageInpainting(get_inpainter("identity")), settings(**KW, probe=0))
    full = repair_mesh(p.V, p.F, ImageInpainting(Ramp()), settings(**KW, probe=0))
    zero = repair_mesh(p.V, p.F, ImageInpainting(Ramp()), settings(**KW, probe=0, gain=0.0))
    half = repair_mesh(p.V, p.F, ImageInpainting(Ramp()), settings(**KW, probe=0, gain=0.5))
    assert np.array_equal(zero.V, ident.V) and not np.array_equal(full.V, ident.V)
    n = len(p.V)
    assert np.array_equal(half.V[:n], p.V)
    assert not np.array_equal(half.V, full.V) and not np.array_equal(half.V, ident.V)
    with pytest.raises(ValueError, match="repair.gain"):
        settings(gain=float("nan"))


def test_a_clipped_repair_keeps_originals_and_closes_the_mesh():
    V, F, p = _case()
    full = repair_mesh(p.V, p.F, ImageInpainting(Ramp()), settings(**KW, probe=0))
    tight = repair_mesh(p.V, p.F, ImageInpainting(Ramp()), settings(**KW, probe=0, clip=0.45))
    n = len(p.V)
    assert np.array_equal(tight.V[:n], p.V) and not np.array_equal(tight.V, full.V)
    rep = topo.topology_report(tight.F, len(tight.V))
    assert rep.closed_manifold and rep.components == 1
    assert topo.signed_volume(tight.V, tight.F) > 0
    with pytest.raises(ValueError, match="repair.clip"):
        settings(clip=0.5)

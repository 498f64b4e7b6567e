"""The flat-hole guard (``repair.flat_angle``): a hole whose surrounding faces lie in one plane
keeps Liepa's fill, that plane, whatever the prior predicts; a hole over an edge or on a curved
surface is deformed as before, and an original vertex never moves."""
import numpy as np
import trimesh

from conftest import settings
from srcurvann.mesh import topology as topo
from srcurvann.repair.core import repair_mesh
from srcurvann.roi.context import hole_flat_angle
from srcurvann.roi.fill import liepa_fill
from srcurvann.roi.image import RenderSettings
from srcurvann.roi.source import LearnedOffset
from test_offset import _Const, _cfg


def _box_with_holes(centres, radius=0.12):
    """A unit box (subdivided to 3,072 faces) with the faces whose centroids lie within
    ``radius`` of each of ``centres`` removed: one hole per centre."""
    box = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    V, F = np.asarray(box.vertices), np.asarray(box.faces)
    for _ in range(4):
        V, F = trimesh.remesh.subdivide(V, F)
    c = V[F].mean(1)
    gone = np.zeros(len(F), bool)
    for p in centres:
        gone |= np.linalg.norm(c - np.asarray(p), axis=1) < radius
    V2, F2, _ = topo.submesh(V, F, np.flatnonzero(~gone))
    return V2, F2


FACE_MIDDLE, EDGE_MIDDLE = (0.1, -0.05, 0.5), (0.5, 0.1, 0.5)


def test_the_flat_angle_of_a_hole_in_a_flat_face_is_zero_and_over_an_edge_large():
    V, F = _box_with_holes([FACE_MIDDLE, EDGE_MIDDLE])
    fill = liepa_fill(V, F)
    vf = topo.vertex_faces(fill.F, len(fill.V))
    by_centre = {}
    for h in fill.holes:
        loop = h["loops"][0]
        by_centre[tuple(np.round(V[loop].mean(0), 1))] = hole_flat_angle(
            fill.V, fill.F, vf, loop, fill.m_original)
    angles = sorted(by_centre.values())
    assert len(angles) == 2
    assert angles[0] < 1e-6                        # inside the top face: one plane
    assert 40 < angles[1] < 90                      # over the edge: faces at right angles
    no_faces = hole_flat_angle(fill.V, fill.F, vf, fill.holes[0]["loops"][0], 0)
    assert no_faces == float("inf")                # no original face: never flat


def test_a_flat_hole_keeps_liepas_plane_and_a_hole_over_an_edge_is_deformed():
    V, F = _box_with_holes([FACE_MIDDLE, EDGE_MIDDLE])
    render = RenderSettings.from_config(_cfg(64))
    kw = dict(image_size=64, margin=3, band_smooth_iters=0)
    liepa = repair_mesh(V, F, None, settings(**kw))
    off = repair_mesh(V, F, LearnedOffset(_Const(0.05), render), settings(**kw, flat_angle=0.0))
    on = repair_mesh(V, F, LearnedOffset(_Const(0.05), render),
                     settings(**kw, flat_angle=5.0))
    n = len(V)
    for r in (off, on):
        assert np.array_equal(r.V[:n], V) and np.array_equal(r.F, liepa.F)
        rep = topo.topology_report(r.F, len(r.V))
        assert rep.boundary_edges == 0 and rep.nonmanifold_edges == 0
    flat = [rec for rec in on.holes if not rec["deformed"]]
    assert len(flat) == 1 and flat[0]["reason"].startswith("flat:")
    assert sum(rec["deformed"] for rec in on.holes) == 1
    assert sum(rec["deformed"] for rec in off.holes) == 2
    new = np.arange(n, len(liepa.V))
    top = new[np.abs(liepa.V[new, 2] - 0.5) < 1e-6]                  # Liepa's fill of the face
    top = top[np.linalg.norm(liepa.V[top, :2] - FACE_MIDDLE[:2], axis=1) < 0.2]
    assert len(top) > 0
    assert np.allclose(on.V[top], liepa.V[top])                       # kept: the plane z = 0.5
    assert np.abs(off.V[top, 2] - 0.5).max() > 1e-3                   # without it: a dome
    moved = np.linalg.norm(on.V[new] - liepa.V[new], axis=1)
    assert moved.max() > 1e-3                                          # the edge's hole moved


def test_a_flat_angle_outside_0_to_90_degrees_is_refused_by_name():
    import pytest

    for bad in (-1.0, 90.0, float("nan")):
        with pytest.raises(ValueError, match="repair.flat_angle"):
            settings(flat_angle=bad)

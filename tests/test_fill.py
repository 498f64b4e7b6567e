"""The coarse fill, hole by hole on each hole's neighbourhood: the local helpers agree with whole-
mesh computations, a neighbourhood of two rings fills as the whole mesh does, selected holes stay
open with their reasons, and a giant hole that runs over its time limit stays open."""
import numpy as np
import scipy.sparse as sp

from srcurvann.mesh import topology as topo
from srcurvann.roi.fill import liepa_fill
from conftest import icosphere
from test_repair import bumpy_sphere, perforated


def open_cylinder(n=600, rows=8):
    """A tube of ``n`` segments, closed at the bottom by a fan: one ``n``-edge hole on top."""
    th = 2 * np.pi * np.arange(n) / n
    z = np.linspace(0.0, 1.0, rows)
    V = np.array([[np.cos(t), np.sin(t), zz] for zz in z for t in th])
    a = np.arange(rows - 1)[:, None] * n + np.arange(n)[None]
    b = np.arange(rows - 1)[:, None] * n + (np.arange(n)[None] + 1) % n
    F = np.concatenate([np.stack([a, b, b + n], -1).reshape(-1, 3),
                        np.stack([a, b + n, a + n], -1).reshape(-1, 3)])
    c = len(V)
    fan = np.stack([(np.arange(n) + 1) % n, np.arange(n), np.full(n, c)], 1)
    return np.vstack([V, [[0.0, 0.0, 0.0]]]), np.concatenate([F, fan]).astype(np.int64)


def test_local_neighbourhoods_match_the_whole_mesh_computation():
    V, F = icosphere(3)
    vf = topo.vertex_faces(F, len(V))
    A = sp.csr_matrix((np.ones(F.size), (F.reshape(-1), np.repeat(np.arange(len(F)), 3))),
                      shape=(len(V), len(F)))
    for v in (0, 17, 300):
        assert np.array_equal(topo.gather_rows(*vf, [v]), np.flatnonzero(A[v].toarray()[0]))
    start = np.array([5, 40])
    sel = np.zeros(len(F), bool)
    sel[start] = True
    for faces in topo.grow_faces(F, vf, start, 3)[1:]:
        sel = (A.T @ ((A @ sel.astype(float)) > 0).astype(float)) > 0     # sparse-product growth
        assert np.array_equal(faces, np.flatnonzero(sel))
    Vs, Fs, vid = topo.submesh(V, F, faces)
    V2, F2, kept = topo.remove_unreferenced(V, F[faces])
    assert np.array_equal(Vs, V2) and np.array_equal(Fs, F2) and np.array_equal(vid, kept)
    assert np.array_equal(topo.local_ids(vid, [vid[3], 10 ** 6]), [3, -1])


def test_a_two_ring_neighbourhood_fills_as_the_whole_mesh_does():
    V, F = bumpy_sphere()
    p = perforated(V, F)
    near, whole = liepa_fill(p.V, p.F), liepa_fill(p.V, p.F, rings=10 ** 4)
    assert np.array_equal(near.F, whole.F) and np.array_equal(near.V, whole.V)
    assert [h["loop_index"] for h in near.holes] == list(range(len(topo.boundary_loops(p.F))))


def test_the_fill_solves_cgals_fairing_and_repeats_to_the_bit():
    """``fill_local`` takes CGAL's refinement and solves its fairing itself: the new vertices are
    CGAL's ``triangulate_refine_and_fair_hole``'s to rounding, the faces the same, and repeated
    calls give the same bytes (CGAL's own moves by an ULP from call to call)."""
    import CGAL.CGAL_Polygon_mesh_processing as pmp
    from CGAL.CGAL_Kernel import Point_3
    from CGAL.CGAL_Polyhedron_3 import Polyhedron_3

    from srcurvann.roi.fill import _first_border_halfedge, fill_local

    V, F = bumpy_sphere()
    p = perforated(V, F)
    vf = topo.vertex_faces(p.F, len(p.V))
    for loop in topo.boundary_loops(p.F):
        Vs, Fs, vid = topo.submesh(p.V, p.F, topo.vertex_ring_faces(p.F, vf, loop, 2))
        loc = topo.local_ids(vid, loop)
        P = Polyhedron_3()
        pmp.polygon_soup_to_polygon_mesh([Point_3(*q) for q in Vs.tolist()], Fs.tolist(), P)
        for i, v in enumerate(P.vertices()):
            v.set_id(i)
        faces, verts = [], []
        pmp.triangulate_refine_and_fair_hole(P, _first_border_halfedge(P, loc), faces, verts,
                                             2 ** 0.5)
        theirs = np.array([[v.point().x(), v.point().y(), v.point().z()] for v in verts])
        runs = [fill_local(Vs, Fs, loc, 2 ** 0.5) for _ in range(3)]
        assert len(runs[0][0]) == len(theirs) > 0 and len(runs[0][1]) == len(faces)
        assert np.abs(runs[0][0] - theirs).max() < 1e-10
        assert all(np.array_equal(r[0], runs[0][0]) and np.array_equal(r[1], runs[0][1])
                   for r in runs)


def test_the_fill_hands_its_freed_heap_back_and_its_result_does_not_change():
    """``liepa_fill`` ends its loop over holes with :func:`srcurvann.core.heap.release_heap`
    (glibc's ``malloc_trim``, where there is one), and a fill with it gives the same bytes as
    one without."""
    import sys
    from unittest import mock

    import srcurvann.roi.fill as fill
    from srcurvann.core.heap import release_heap

    assert release_heap() is sys.platform.startswith("linux")
    V, F = bumpy_sphere()
    p = perforated(V, F)
    with mock.patch.object(fill, "release_heap", wraps=release_heap) as spy:
        a = fill.liepa_fill(p.V, p.F)
    assert spy.call_count == 1
    with mock.patch.object(fill, "release_heap", return_value=False):
        b = fill.liepa_fill(p.V, p.F)
    assert np.array_equal(a.V, b.V) and np.array_equal(a.F, b.F) and len(a.holes) > 0


def test_holes_not_selected_stay_open_with_their_reason():
    V, F = bumpy_sphere()
    p = perforated(V, F)
    loops = topo.boundary_loops(p.F)
    fill = liepa_fill(p.V, p.F, holes=[0], skip_reasons={1: "too big"})
    assert [h["loop_index"] for h in fill.holes] == [0]
    assert [(s["loop_index"], s["reason"]) for s in fill.skipped] == \
        [(1, "too big")] + [(i, "not selected") for i in range(2, len(loops))]
    left = topo.boundary_loops(fill.F)
    assert sorted(map(len, left)) == sorted(len(lp) for lp in loops[1:])
    assert np.array_equal(fill.V[: len(p.V)], p.V) and np.array_equal(fill.F[: len(p.F)], p.F)


def test_a_giant_hole_over_its_time_limit_stays_open_and_says_why():
    V, F = open_cylinder(600)
    fill = liepa_fill(V, F, guard_edges=100, time_limit_s=1e-3)
    assert not fill.holes and len(fill.skipped) == 1
    assert "600-edge hole ran over" in fill.skipped[0]["reason"] and fill.warnings
    assert np.array_equal(fill.F, F)
    ok = liepa_fill(V, F, guard_edges=100, time_limit_s=60)   # the guarded child fills it
    assert len(ok.holes) == 1 and topo.topology_report(ok.F, len(ok.V)).boundary_edges == 0
    assert np.array_equal(ok.F, liepa_fill(V, F).F)           # as the unguarded call does

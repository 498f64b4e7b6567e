"""The deep shape-completion baselines (SAL, Point2Mesh): they fit a sphere's points in the
input's own frame, close a hole, respect their time budget, and run as repair methods."""
import numpy as np
import pytest
import trimesh

from srcurvann.evaluate.metrics import sample_faces, surface_distance
from srcurvann.repair.completion import edge_topology, hull_sphere, point2mesh, sal

CENTER, RADIUS = np.array([3.0, -1.0, 2.0]), 2.0


def open_sphere():
    """A sphere of radius 2 off the origin, with a polar cap of 25 degrees removed."""
    m = trimesh.creation.icosphere(subdivisions=4)
    keep = m.vertices[m.faces].mean(1)[:, 2] < np.cos(np.radians(25))
    V = np.asarray(m.vertices) * RADIUS + CENTER
    F = np.asarray(m.faces)[keep]
    used = np.unique(F)
    remap = np.full(len(V), -1)
    remap[used] = np.arange(len(used))
    return V[used], remap[F]


def sphere_error(V, F):
    """Two-sided Hausdorff (max) and mean distance between ``(V, F)`` and the full sphere, over
    the sphere's radius."""
    pts = sample_faces(V, F, np.arange(len(F)), 4000, 0)
    to_sphere = np.abs(np.linalg.norm(pts - CENTER, axis=1) - RADIUS)
    u = np.random.default_rng(1).normal(size=(4000, 3))
    on = CENTER + RADIUS * u / np.linalg.norm(u, axis=1, keepdims=True)
    to_mesh = surface_distance(on, V, F)
    return max(to_sphere.max(), to_mesh.max()) / RADIUS, (to_sphere.mean() + to_mesh.mean()) / 2 / RADIUS


def test_edge_topology_neighbours_share_a_face_with_their_edge():
    m = trimesh.creation.icosphere(subdivisions=1)
    edges, nbr, fe = edge_topology(m.faces)
    assert len(edges) == 3 * len(m.faces) // 2 and nbr.shape == (len(edges), 4)
    faces_of = [set(np.nonzero((fe == e).any(1))[0]) for e in range(len(edges))]
    for e in range(len(edges)):
        f1, f2 = sorted(faces_of[e])
        pair = [set(np.nonzero((fe == n).any(1))[0]) for n in nbr[e]]
        assert ({f1} <= pair[0] and {f1} <= pair[1] and {f2} <= pair[2] and {f2} <= pair[3]) or \
               ({f2} <= pair[0] and {f2} <= pair[1] and {f1} <= pair[2] and {f1} <= pair[3])
    with pytest.raises(ValueError, match="closed and manifold"):
        edge_topology(m.faces[:-1])


def test_hull_sphere_lies_on_the_convex_hull():
    rng = np.random.default_rng(0)
    P = rng.normal(size=(500, 3)) * [3.0, 1.0, 0.5] + 7.0
    V, F = hull_sphere(P, 2)
    hull = trimesh.convex.convex_hull(P)
    assert np.abs(trimesh.proximity.signed_distance(hull, V)).max() < 1e-6
    m = trimesh.Trimesh(V, F)
    assert m.is_watertight and m.volume > 0.75 * hull.volume       # inscribed in the hull


def test_sal_fits_an_open_spheres_points_in_their_frame_and_closes_the_hole():
    V, F = open_sphere()
    V2, F2, info = sal(V, F, iters=250, width=64, depth=4, batch=2048, points=6000,
                       resolution=48, seed=0)
    haus, mean = sphere_error(V2, F2)
    assert haus < 0.08 and mean < 0.02, (haus, mean)
    m = trimesh.Trimesh(V2, F2)
    assert m.is_watertight and m.volume > 0 and info["iterations"] == 250 and not info["warnings"]


def test_point2mesh_fits_a_spheres_points_in_their_frame():
    m = trimesh.creation.icosphere(subdivisions=4)
    V, F = np.asarray(m.vertices) * RADIUS + CENTER, np.asarray(m.faces)
    V2, F2, info = point2mesh(V, F, levels=2, subdivisions=2, iters=60, width=64, blocks=2,
                              samples=1500, points=6000, seed=0)
    haus, mean = sphere_error(V2, F2)
    assert haus < 0.05 and mean < 0.01, (haus, mean)
    assert trimesh.Trimesh(V2, F2).is_watertight and info["iterations"] == 120
    assert len(V2) == 642 and [lv["vertices"] for lv in info["levels"]] == [162, 642]


def test_point2mesh_pulls_the_hull_into_a_concave_waist():
    """Two overlapping spheres: the hull bridges the waist; the fit must follow it."""
    a = trimesh.creation.icosphere(subdivisions=3)
    b = a.copy()
    a.apply_translation([-0.7, 0, 0])
    b.apply_translation([0.7, 0, 0])
    both = trimesh.util.concatenate([a, b])
    V, F = np.asarray(both.vertices), np.asarray(both.faces)
    waist = lambda V_, F_: surface_distance(np.array([[0.0, 0.0, np.sqrt(1 - 0.49)]]), V_, F_)[0]
    Vh, Fh = hull_sphere(sample_faces(V, F, np.arange(len(F)), 6000, 0), 3)
    V2, F2, _ = point2mesh(V, F, levels=1, subdivisions=3, iters=120, width=64, blocks=2,
                           samples=1500, points=6000, seed=0)
    r2 = np.linalg.norm(V2[:, 1:], axis=1)[np.abs(V2[:, 0]) < 0.05].max()
    rh = np.linalg.norm(Vh[:, 1:], axis=1)[np.abs(Vh[:, 0]) < 0.05].max()
    assert r2 < rh - 0.1, (r2, rh)                       # the waist moved in from the hull
    assert waist(V2, F2) < 0.1 < 0.25 < waist(Vh, Fh)


def test_a_zero_budget_stops_at_once_and_still_returns_a_closed_surface():
    V, F = open_sphere()
    for fit in (sal, point2mesh):
        V2, F2, info = fit(V, F, seconds=0.0, **({"resolution": 32} if fit is sal else {}))
        assert info["iterations"] == 0 and info["warnings"] and "time budget" in info["warnings"][0]
        assert trimesh.Trimesh(V2, F2).is_watertight
        # the unfitted starting surfaces still enclose the points' box centre
        assert np.linalg.norm(V2.mean(0) - CENTER) < RADIUS


def test_completion_methods_run_through_run_method(tmp_path):
    from omegaconf import OmegaConf

    from srcurvann.repair.run import run_method

    cfg = OmegaConf.create({"seed": 0, "repair": {
        "time_limit_s": 60, "completion_budget": 0.5,
        "sal": dict(iters=20, width=32, depth=3, batch=512, points=2000, knn=10, lr=1e-3,
                    resolution=24),
        "point2mesh": dict(levels=1, subdivisions=1, iters=5, width=8, blocks=1, samples=200,
                           points=2000, lr=1e-3, smooth=0.1, edge=1.0)}})
    V, F = open_sphere()
    for method in ("sal", "point2mesh"):
        V2, F2, info = run_method(method, V, F, cfg)
        assert info["method"] == method and info["seconds"] < 30 and info["holes"] == []
        assert trimesh.Trimesh(V2, F2).is_watertight


def test_the_same_seed_gives_the_same_surface():
    V, F = open_sphere()
    for fit, kw in ((sal, dict(iters=10, width=16, depth=2, batch=256, points=1000, resolution=20)),
                    (point2mesh, dict(levels=1, subdivisions=1, iters=5, width=8, blocks=1,
                                      samples=200, points=1000))):
        a, b, c = (fit(V, F, seed=s, **kw) for s in (3, 3, 4))
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
        assert a[0].shape != c[0].shape or not np.array_equal(a[0], c[0])

import numpy as np
import pytest

from srcurvann.mesh import topology as topo
from conftest import grid_mesh, icosphere, torus


def test_closed_sphere_and_torus_genus():
    V, F = icosphere(2)
    rep = topo.topology_report(F, len(V))
    assert rep.closed_manifold and rep.components == 1 and rep.genus == 0
    V, F = torus()
    rep = topo.topology_report(F, len(V))
    assert rep.closed_manifold and rep.genus == 1 and rep.euler == 0


@pytest.mark.parametrize("n", [3, 5, 9])
def test_grid_boundary_has_4n_minus_4_vertices(n):
    V, F = grid_mesh(n)
    loops = topo.boundary_loops(F)
    assert len(loops) == 1 and len(loops[0]) == 4 * (n - 1)
    # the loop follows the faces' orientation: consecutive pairs are boundary half-edges
    B = {tuple(h) for h in topo.boundary_halfedges(F).tolist()}
    lp = loops[0]
    assert all((int(a), int(b)) in B for a, b in zip(lp, np.roll(lp, -1)))


def test_flipped_face_counts_inconsistent_edges():
    V, F = icosphere(1)
    F = F.copy()
    F[0] = F[0, ::-1]
    rep = topo.topology_report(F, len(V))
    assert rep.inconsistent_edges == 3 and rep.boundary_edges == 0


def test_nonmanifold_edge_detected():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1.0]])
    F = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    assert topo.topology_report(F, len(V)).nonmanifold_edges == 1


def test_pinched_vertex_detected_and_split():
    V1, F1 = icosphere(1)
    V2 = V1 + np.array([2.0, 0, 0])
    # glue vertex 0 of the second sphere onto the first sphere's vertex that touches it
    touch = int(np.argmax(V1[:, 0]))
    other = int(np.argmin(V2[:, 0]))
    V2 = V2 - V2[other] + V1[touch]
    F2 = F1 + len(V1)
    F2[F2 == other + len(V1)] = touch
    V = np.vstack([V1, V2])
    F = np.vstack([F1, F2])
    V, F, _ = topo.remove_unreferenced(V, F)
    rep = topo.topology_report(F, len(V))
    assert rep.nonmanifold_vertices == 1 and rep.components == 2
    Vs, Fs, src = topo.split_nonmanifold_vertices(V, F)
    rep2 = topo.topology_report(Fs, len(Vs))
    assert rep2.nonmanifold_vertices == 0 and len(Vs) == len(V) + 1
    assert np.array_equal(Vs[: len(V)], V) and np.array_equal(Vs, V[src])


def fan(k, apex=0, first=1, z=1.0):
    """A cone of ``k`` triangles around vertex ``apex`` over a ring of vertices ``first ...``
    (open: the ring is its border): vertices (k+1,3) with the apex at index 0, faces (k,3)."""
    t = np.linspace(0, 2 * np.pi, k, endpoint=False)
    V = np.c_[np.cos(t), np.sin(t), np.zeros(k)]
    F = np.c_[np.full(k, apex), first + np.arange(k), first + (np.arange(k) + 1) % k]
    return np.vstack([[0, 0, z], V]), F


def test_fans_are_counted_where_cycles_paths_and_long_fans_meet_at_a_vertex():
    """Two cones glued at their apex (two cycles: 2 fans), an open wedge and a cone at one apex
    (a path and a cycle: 2), a bow tie (two paths: 2), and a cone of 200 triangles (one fan
    longer than a walk goes: 1) are counted the same whatever way the counting goes."""
    V1, F1 = fan(6)
    _, F2 = fan(5, first=7, z=-1.0)
    F2 = F2[:, [0, 2, 1]]
    two = np.vstack([F1, F2])
    assert topo.vertex_fans(two, 12)[0] == 2 and (topo.vertex_fans(two, 12)[1:] == 1).all()
    wedge = np.vstack([F1, F2[:3]])
    assert topo.vertex_fans(wedge, 12)[0] == 2
    bow = np.vstack([F1[:2], F2[:2]])
    assert topo.vertex_fans(bow, 12)[0] == 2
    _, big = fan(200)
    fans = topo.vertex_fans(big, 201)
    assert fans[0] == 1 and (fans[1:] == 1).all() and topo.WALK_MAX < 200
    assert topo.vertex_fans(np.vstack([big, big[:, [0, 2, 1]] + 0]), 201)[0] == 1   # (sheet+back)
    labels = topo._corner_fans(two)
    assert len(np.unique(labels[two.reshape(-1) == 0])) == 2


def test_face_components_split_at_shared_vertex_only():
    V, F = icosphere(1)
    F2 = np.vstack([F, F + len(V)])
    n, label = topo.face_components(F2)
    assert n == 2 and (label[: len(F)] == 0).all() and (label[len(F):] == 1).all()


def test_signed_volume_sign_and_value():
    V, F = icosphere(4)
    assert topo.signed_volume(V, F) == pytest.approx(4 / 3 * np.pi, rel=0.01)
    assert topo.signed_volume(V, F[:, ::-1]) < 0


def test_two_holes_touching_at_a_vertex_is_not_simple():
    V, F = grid_mesh(5)
    # remove two faces that share only the center vertex -> bow-tie boundary there
    centre = 12
    inc = np.flatnonzero((F == centre).any(1))
    f0 = inc[0]
    g = next(f for f in inc[1:] if len(set(F[f]) & set(F[f0])) == 1)
    keep = np.ones(len(F), bool)
    keep[[f0, g]] = False
    with pytest.raises(topo.LoopError):
        topo.boundary_loops(F[keep])

"""Parts that run through each other (a CAD soup) are joined by a boolean union so that a hole
another part passes through is closed (repair.join, repair.resolve)."""
import numpy as np
import pytest
import trimesh

from srcurvann.mesh import topology as topo
from srcurvann.repair.core import repair_mesh
from srcurvann.repair.join import (PART, TOUCH, JoinError, _paired, canonical_faces, outward,
                                   part_touches, split_touches, thicken, union_parts)
from srcurvann.repair.validate import FaceIndex, crossing_faces, crossing_pairs, output_checks
from conftest import icosphere, settings


def sphere_with_a_rod():
    """A unit sphere with its cap above z = 0.8 cut away (one hole of radius 0.6), and a closed
    rod of radius 0.15 standing in the sphere and out through the hole: every surface spanning
    the hole's loop meets the rod."""
    V, F = icosphere(3)
    F = F[V[F].mean(1)[:, 2] < 0.8]
    V, F, _ = topo.remove_unreferenced(V, F)
    rod = trimesh.creation.cylinder(radius=0.15, height=1.2, sections=12)
    Vr = np.asarray(rod.vertices) + [0.0, 0.0, 0.7]
    n = len(V)
    return np.vstack([V, Vr]), np.vstack([F, np.asarray(rod.faces) + n]), n, len(F)


def self_crossing(V, F) -> int:
    return len(crossing_faces(V, F, np.arange(len(F)), FaceIndex(V, F)))


def test_a_hole_a_rod_runs_through_is_closed_by_joining_the_parts():
    """With no rounds of removal allowed (or where they fail), the union is the last resort."""
    V, F, n_sphere, m_sphere = sphere_with_a_rod()
    assert self_crossing(V, F) == 0                       # the rod misses the sphere
    r = repair_mesh(V, F, None, settings(probe=0, resolve_rounds=0))
    assert not r.skipped
    assert any("joined by a boolean union" in h.get("reason", "") for h in r.holes)
    assert r.checks["manifold"] and r.checks["oriented"] and r.checks["closed"]
    assert r.checks == output_checks(r.V, r.F, 0)
    assert self_crossing(r.V, r.F) == 0
    assert topo.face_components(r.F)[0] == 1               # one solid: the rod grows out of the cap
    assert np.array_equal(r.V[:len(V)], V)                 # no original vertex moved
    inside = np.linalg.norm(V[n_sphere:], axis=1) < 1 - 1e-3
    used = np.zeros(len(r.V), bool)
    used[r.F.ravel()] = True
    assert not used[n_sphere:len(V)][inside[:]].any()      # the rod's part inside is gone
    filled = np.asarray(r.filled, bool)
    assert filled.sum() > 0 and (~filled[r.m_kept:]).any()  # fill faces, and the rod's pieces
    assert not filled[:r.m_kept].any()
    # the sphere's faces the union did not cut stay input faces, in order
    assert r.m_kept > 0.9 * m_sphere
    assert topo.rows_in(r.F[:r.m_kept], F).all()


def test_the_removal_comes_first_and_join_none_never_joins():
    """By default the rounds of removal cut the rod where the fill meets it (a band of its
    faces, both ends capped), as MeshFix does; with join none and no rounds the hole stays
    open with its reason. Either way nothing crosses and nothing moves."""
    V, F, _, _ = sphere_with_a_rod()
    r = repair_mesh(V, F, None, settings(probe=0))
    assert not r.skipped and not any(h.get("joined") for h in r.holes)
    assert r.removed_faces > 0 and r.checks["closed"]
    r0 = repair_mesh(V, F, None, settings(probe=0, resolve_rounds=0, join_parts="none"))
    assert len(r0.skipped) == 1 and "join the parts first" in r0.skipped[0]["reason"]
    for res in (r, r0):
        assert self_crossing(res.V, res.F) == 0
        assert res.checks["manifold"] and res.checks["oriented"]
        assert np.array_equal(res.V[:len(V)], V)


def test_the_union_of_two_overlapping_cubes_is_one_closed_manifold_that_crosses_nothing():
    a = trimesh.creation.box((1, 1, 1))
    b = trimesh.creation.box((1, 1, 1))
    b.apply_translation([0.5, 0.3, 0.2])
    V = np.vstack([a.vertices, b.vertices])
    F = np.vstack([a.faces, b.faces + len(a.vertices)])
    F[len(a.faces):] = F[len(a.faces):, ::-1]              # the second part wound inside out
    U = union_parts(V, F)
    assert U.flipped[len(a.faces):].all() and not U.flipped[:len(a.faces)].any()
    rep = topo.topology_report(U.F, len(U.V))
    assert rep.boundary_edges == rep.nonmanifold_edges == rep.inconsistent_edges == 0
    assert rep.components == 1
    touch = crossing_pairs(U.V, U.F, np.arange(len(U.F)), FaceIndex(U.V, U.F), touch=TOUCH)[0]
    assert not len(touch)             # (its vertices rounded to doubles may touch, within TOUCH)
    vol = topo.signed_volume(U.V, U.F)
    assert vol == pytest.approx(2 - 0.5 * 0.7 * 0.8)        # outward, and the union's volume
    assert ((U.birth >= 0) & (U.birth < len(F))).all()


def test_union_faces_come_in_one_order_whatever_order_the_boolean_gave():
    """The same faces shuffled and each rotated come out of canonical_faces row for row equal,
    each with its winding (its cyclic order) kept."""
    V, F = icosphere(2)
    key = np.arange(len(F)) % 7
    rng = np.random.default_rng(0)
    p = rng.permutation(len(F))
    r = rng.integers(0, 3, len(F))
    G = F[p][np.arange(len(F))[:, None], (r[:, None] + np.arange(3)) % 3]
    F1, k1 = canonical_faces(F, key)
    F2, k2 = canonical_faces(G, key[p])
    assert np.array_equal(F1, F2) and np.array_equal(k1, k2)
    assert topo.signed_volume(V, F1) == pytest.approx(topo.signed_volume(V, F))
    assert (F1[:, 0] < F1[:, 1:].min(1)).all() and (np.diff(k1) >= 0).all()


def test_two_sheets_a_union_left_touching_at_a_point_are_parted():
    """Two cones meeting apex to apex, each apex its own copy of one position (what the split
    of a union's pinch leaves): the copies move a thousandth of their edges into their own
    cones, so no face of one touches the other any more; nothing else moves."""

    t = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    ring = np.c_[np.cos(t), np.sin(t), np.ones(6)]
    V = np.vstack([[0, 0, 0], ring, [0, 0, 0], ring * [1, 1, -1]])
    up = np.c_[np.zeros(6, int), 1 + (np.arange(6) + 1) % 6, 1 + np.arange(6)]
    down = np.c_[np.full(6, 7), 8 + np.arange(6), 8 + (np.arange(6) + 1) % 6]
    F = np.vstack([up, down])
    touch = crossing_pairs(V, F, np.arange(len(F)), FaceIndex(V, F))[0]
    assert len(np.unique(touch)) == len(F)         # every face touches the other cone's apex
    W = part_touches(V, F, np.isin(np.arange(len(V)), [0, 7]))
    moved = np.flatnonzero((W != V).any(1))
    assert moved.tolist() == [0, 7]
    step = np.linalg.norm(W[moved] - V[moved], axis=1)
    assert np.allclose(step, PART * np.sqrt(2.0)) and W[0, 2] > 0 > W[7, 2]
    assert not len(crossing_pairs(W, F, np.arange(len(F)), FaceIndex(W, F))[0])


def test_a_solid_that_touches_itself_along_an_edge_is_cut_there_into_one_manifold():
    """Two posts touching along an edge, joined by a slab above and a slab below: one solid
    whose surface touches itself along the posts' edge between the slabs, where the sheets are
    one fan at both ends, so no vertex split parts them. The edge is cut at its midpoint, one
    midpoint per sheet, and the union is one closed manifold of the right volume."""
    def box(lo, hi):
        b = trimesh.creation.box(np.subtract(hi, lo))
        b.apply_translation(np.add(lo, hi) / 2)
        return b
    parts = [box((0, 0, 0), (1, 1, 2)), box((-1, -1, 0), (0, 0, 2)),
             box((-1, -1, 1.5), (1, 1, 2.5)), box((-1, -1, -0.5), (1, 1, 0.5))]
    m = trimesh.util.concatenate(parts)
    U = union_parts(np.asarray(m.vertices), np.asarray(m.faces))
    rep = topo.topology_report(U.F, len(U.V))
    assert rep.boundary_edges == rep.nonmanifold_edges == rep.nonmanifold_vertices == 0
    assert rep.inconsistent_edges == 0 and rep.components == 1
    assert topo.signed_volume(U.V, U.F) == pytest.approx(10.0)
    mids = np.flatnonzero((np.abs(U.V[:, :2]).max(1) == 0) & (U.V[:, 2] == 1.0))
    assert len(mids) == 2                              # the two sheets' midpoints, one position
    assert len(U.birth) == len(U.F) and (U.birth >= 0).all()
    W = part_touches(U.V, U.F, np.isin(np.arange(len(U.V)), mids))
    gap = np.linalg.norm(W[mids[0]] - W[mids[1]])
    assert 0 < gap < 2 * PART * 1.0
    touch = crossing_pairs(W, U.F, np.arange(len(U.F)), FaceIndex(W, U.F), touch=TOUCH)[0]
    assert not len(touch)


def test_an_edge_the_rounding_made_of_no_length_is_collapsed_and_its_two_faces_go():
    """A closed sphere whose edge ``a - b`` carries a vertex ``a'`` at ``a``'s position (what a
    union's rounding of a sliver leaves): collapsing the edge of no length gives back the
    sphere's faces, closed and manifold; nothing moves."""
    from srcurvann.repair.join import _collapse_zero_edges

    V, F = icosphere(1)
    a, b = F[0, 0], F[0, 1]
    g = np.flatnonzero(np.isin(F, [a, b]).sum(1) == 2)[1]          # the other face on a - b
    c, d = F[0, 2], [v for v in F[g] if v not in (a, b)][0]
    n = len(V)
    V2 = np.vstack([V, V[a]])
    F2 = np.vstack([np.delete(F, [0, g], 0), [[a, n, c], [n, b, c], [b, n, d], [n, a, d]]])
    flat = np.flatnonzero(topo.face_areas(V2, F2) == 0)
    assert len(flat) == 2
    G, J = _collapse_zero_edges(V2, F2, np.arange(len(F2)))
    rep = topo.topology_report(G, len(V2))
    assert len(G) == len(F) and rep.boundary_edges == rep.nonmanifold_edges == 0
    assert rep.inconsistent_edges == 0 and (topo.face_areas(V2, G) > 0).all()
    assert not (G == n).any() and np.array_equal(J, np.setdiff1d(np.arange(len(F2)), flat))


def test_an_open_part_is_refused_with_the_reason():
    V, F = icosphere(2)
    with pytest.raises(JoinError, match="open"):
        union_parts(V, F[1:])


def test_cubes_that_share_an_edge_get_a_sheet_each():
    """Two cubes meeting along one edge (four faces on it): the surface splits into two
    manifold sheets with copies of the edge's vertices, and nothing moves."""
    a = trimesh.creation.box((1, 1, 1))
    b = trimesh.creation.box((1, 1, 1))
    b.apply_translation([1, 1, 0])
    m = trimesh.util.concatenate([a, b])
    m.merge_vertices()
    V, F = np.asarray(m.vertices), np.asarray(m.faces)
    assert topo.topology_report(F, len(V)).nonmanifold_edges == 1
    V2, F2, rows = split_touches(V, F)
    assert np.array_equal(rows, np.arange(len(F)))
    rep = topo.topology_report(F2, len(V2))
    assert rep.nonmanifold_edges == 0 and rep.nonmanifold_vertices == 0
    assert rep.boundary_edges == 0 and rep.inconsistent_edges == 0 and rep.components == 2
    assert len(V2) == len(V) + 2 and np.array_equal(V2[:len(V)], V)
    assert np.array_equal(V2[F2], V[F])                    # every corner where it was


def test_outward_reverses_only_inside_out_parts():
    V, F = icosphere(1)
    V2 = np.vstack([V, V + 3])
    F2 = np.vstack([F, F[:, ::-1] + len(V)])
    Fo, flipped = outward(V2, F2)
    assert not flipped[:len(F)].any() and flipped[len(F):].all()
    assert np.array_equal(Fo[:len(F)], F) and np.array_equal(Fo[len(F):], F + len(V))


def grid_sheet(n=6, hole=None):
    """A flat n x n grid of unit squares in z = 0, normals up, the square ``hole`` left out."""
    x, y = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0), indexing="ij")
    V = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], 1)
    F = []
    for i in range(n):
        for j in range(n):
            if (i, j) == hole:
                continue
            a = i * (n + 1) + j
            F += [[a, a + n + 1, a + n + 2], [a, a + n + 2, a + 1]]
    return V, np.array(F)


def test_thicken_makes_a_closed_plate_behind_the_sheet_and_keeps_its_holes():
    V, F = grid_sheet(hole=(2, 3))
    assert topo.signed_volume(V, np.r_[F, F[:, ::-1]]) == 0
    P, W = thicken(V, F, 0.1)
    VV, FF = np.r_[V, P], np.r_[F, W]
    rep = topo.topology_report(FF, len(VV))
    assert not (rep.boundary_edges or rep.nonmanifold_edges or rep.nonmanifold_vertices
                or rep.inconsistent_edges)
    assert topo.signed_volume(VV, FF) == pytest.approx(35 * 0.1)    # outward, area x thickness
    assert np.allclose(P, V - [0, 0, 0.1])                          # behind: against the normals
    assert len(VV) - len(topo.unique_edges(FF)[0]) + len(FF) == 0   # a hole through it: genus 1
    assert self_crossing(VV, FF) == 0


def test_pairing_around_an_edge_pairs_every_face_when_rounding_swapped_two():
    assert sorted(_paired([10, 11, 12, 13], [False, True, False, True])) == [(11, 10), (13, 12)]
    got = _paired([10, 11, 12, 13], [False, False, True, True])      # two swapped
    assert sorted(got) == [(12, 11), (13, 10)]


def test_a_flat_sheet_is_closed_as_a_plate_and_nothing_moves():
    """Every fill of a flat sheet's border (a decal beside a sphere) lies on the sheet: the sheet
    is given a thickness (repair.sheet_thickness of the diagonal) instead, its faces kept as
    the plate's front."""
    Vs, Fs = icosphere(2)
    Vg, Fg = grid_sheet(4)
    V, F = np.r_[Vs, Vg * 0.25 + [2, 0, 0]], np.r_[Fs, Fg + len(Vs)]
    r = repair_mesh(V, F, None, settings(probe=0))
    assert not r.skipped
    assert r.checks["manifold"] and r.checks["oriented"] and r.checks["closed"]
    assert self_crossing(r.V, r.F) == 0
    assert np.array_equal(r.V[:len(V)], V) and np.array_equal(r.F[:len(F)], F)
    t = 0.001 * np.linalg.norm(np.ptp(V, 0))
    sphere = topo.signed_volume(Vs, Fs)
    assert topo.signed_volume(r.V, r.F) - sphere == pytest.approx(1.0 * t, rel=1e-6)
    assert "given a thickness" in r.holes[0]["reason"]
    off = repair_mesh(V, F, None, settings(probe=0, sheet_thickness=0.0))
    assert off.skipped and "encloses no volume" not in off.skipped[0]["reason"]


def test_a_sheet_folded_onto_itself_is_made_one_plate_by_its_union():
    """A triangle folded onto itself (two faces on one side of their shared edge, nothing
    between) beside a sphere: the two halves' plates overlap, and their union is one thin solid
    that crosses nothing; nothing moves and the output is closed."""
    Vs, Fs = icosphere(2)
    n = len(Vs)
    Q = np.array([[3, 0, 0], [4, 0, 0], [3.5, 1, 0], [3.6, 0.9, 0.0]])
    V, F = np.r_[Vs, Q], np.r_[Fs, np.array([[0, 1, 2], [0, 2, 3]]) + n]
    r = repair_mesh(V, F, None, settings(probe=0))
    assert not r.skipped
    assert r.checks["manifold"] and r.checks["oriented"] and r.checks["closed"]
    assert self_crossing(r.V, r.F) == 0
    assert np.array_equal(r.V[:len(V)], V)
    assert np.array_equal(r.F[:r.m_kept], Fs)           # the fold's faces cut by the union
    t = 0.001 * np.linalg.norm(np.ptp(V, 0))
    extra = topo.signed_volume(r.V, r.F) - topo.signed_volume(Vs, Fs)
    assert 0.4 * t < extra < 2 * 0.5 * t                 # one plate over the larger half
    assert "given a thickness" in r.holes[0]["reason"]


def folded_sphere():
    """An icosphere with one vertex dragged along the surface past its ring, so that its fan
    folds over the faces beside it: a closed manifold that crosses itself locally, as a union
    rounded at a grazing seam does."""
    V, F = icosphere(3)
    v = 0
    ring = np.unique(F[(F == v).any(1)])
    w = ring[ring != v][0]
    V = V.copy()
    V[v] = V[v] + 2.5 * (V[w] - V[v])
    return V, F


def test_whole_mesh_crossings_by_cgal_are_those_of_the_index():
    """self_crossing_pairs (CGAL's candidates, the shrunk test) finds the pairs the face index
    finds over every face: on a folded sphere, two spheres through each other, a clean one."""
    from srcurvann.repair.validate import self_crossing_pairs

    Va, Fa = icosphere(2)
    two = (np.vstack([Va, Va * 0.8 + [0.9, 0.1, 0.0]]), np.vstack([Fa, Fa + len(Va)]))
    for V, F, some in [(*folded_sphere(), True), (*two, True), (*icosphere(2), False)]:
        a, b = crossing_pairs(V, F, np.arange(len(F)), FaceIndex(V, F), touch=TOUCH)
        want = {tuple(sorted(p)) for p in zip(a.tolist(), b.tolist())}
        c, d = self_crossing_pairs(V, F, TOUCH)
        assert (c < d).all()
        assert set(zip(c.tolist(), d.tolist())) == want
        assert bool(want) == some


def test_a_union_folded_at_a_seam_is_mended_where_it_crosses_and_nothing_moves():
    """mend_union removes the crossing faces with a ring and fills the loop by its triangulation:
    closed, manifold, oriented, crossing nothing; every vertex kept is where it was."""
    from srcurvann.repair.join import mend_union
    from srcurvann.repair.validate import self_crossing_pairs

    V, F = folded_sphere()
    a, b = self_crossing_pairs(V, F, TOUCH)
    J = np.arange(len(F)) * 10
    W, G, K = mend_union(V, F, J, np.r_[a, b])
    rep = topo.topology_report(G, len(W))
    assert rep.boundary_edges == rep.nonmanifold_edges == rep.inconsistent_edges == 0
    assert rep.nonmanifold_vertices == 0 and rep.components == 1
    assert not len(self_crossing_pairs(W, G, TOUCH)[0])
    assert (topo.face_areas(W, G) > 0).all()
    assert topo.signed_volume(W, G) == pytest.approx(topo.signed_volume(V, F), rel=0.05)
    orig = {tuple(p) for p in V.tolist()}
    assert sum(tuple(p) in orig for p in W.tolist()) >= len(W) - 1   # (a fan's centre at most)
    assert len(K) == len(G) and np.isin(K, J).all()
    assert len(G) < len(F) and len(G) > 0.9 * len(F)             # a local mend
    key = {tuple(np.round(V[f].ravel(), 15)): i for i, f in enumerate(F)}
    kept = [key.get(tuple(np.round(W[g].ravel(), 15)), -1) for g in G]
    k = int(np.argmin(np.r_[np.array(kept) >= 0, False]))        # the faces it left come first,
    assert k > 0.9 * len(F) and (np.diff(kept[:k]) > 0).all()     # in order, with their births
    assert np.array_equal(K[:k], J[kept[:k]])


def test_a_flat_closed_part_in_a_join_group_stays_beside_the_union():
    """The sphere whose hole the rod runs through also runs through a closed part of no
    volume (a flat tetrahedron across its bottom): the union of the solids would delete it, so
    it is left out of the union and kept as it was; the hole is still closed by the union of
    the sphere and the rod."""
    V, F, n_sphere, m_sphere = sphere_with_a_rod()
    flat = np.array([[-0.5, -0.3, -0.95], [0.5, -0.3, -0.95], [0.0, 0.5, -0.95],
                     [0.0, 0.0, -0.95]])
    tet = np.array([[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]]) + len(V)
    V2, F2 = np.vstack([V, flat]), np.vstack([F, tet])
    r = repair_mesh(V2, F2, None, settings(probe=0, resolve_rounds=0))
    assert not r.skipped
    assert any("joined by a boolean union" in h.get("reason", "") for h in r.holes)
    assert topo.rows_in(F2[-4:], r.F).all()                       # the flat part, as it was
    assert np.array_equal(r.V[:len(V2)], V2)
    assert r.checks["manifold"] and r.checks["oriented"] and r.checks["closed"]


def test_a_site_whose_fill_crosses_nothing_any_more_is_closed_by_it():
    """After a last resort changed what a failing fill crossed (a sheet removed or made a plate
    for another hole), the fill, still in place, closes its hole; a fill that still crosses
    stays a failing site."""
    from srcurvann.repair.resolve import _settled
    from srcurvann.repair.surface import Surface

    V, F = icosphere(2)
    cap = np.flatnonzero(V[F].mean(1)[:, 2] > 0.9)                 # the "fill": a cap of faces
    order = np.r_[np.setdiff1d(np.arange(len(F)), cap), cap]
    F = F[order]
    m0 = len(F) - len(cap)
    fill = np.arange(m0, len(F))
    rod = trimesh.creation.cylinder(radius=0.05, height=0.6)       # a part through the cap
    S = Surface(V, F, m0, [{"faces": fill}], 1e-9)
    site = {"holes": {0}, "fills": [fill], "loops": [], "removed": np.zeros(0, np.int64)}
    records = [{"loop_index": 0, "edges": 5}]
    warnings = []
    assert _settled(S, [site], records, warnings, "something happened") == []
    assert records[0]["resolved"] and "crosses nothing now" in records[0]["reason"]
    ids = S.add(np.asarray(rod.vertices) + [0, 0, 0.95], -1 - np.asarray(rod.faces), -1,
                snap=False)                                        # (new vertex i as -1 - i)
    assert len(S.crossing(fill)[0])                                # now the fill crosses the rod
    records = [{"loop_index": 0, "edges": 5}]
    assert _settled(S, [site], records, warnings, "x") == [site] and "resolved" not in records[0]
    S.index.kill(ids)
    assert _settled(S, [site], records, warnings, "x") == []


def test_a_sliver_sheet_of_no_volume_may_go_whole_in_the_mend():
    """A closed sheet of no volume whose every face is bad (a sliver of the rounding) is
    removed whole, leaving no loop to fill; the solid beside it is kept as it was."""
    from srcurvann.repair.join import mend_union

    V, F = icosphere(2)
    flat = np.array([[3, 0, 0], [4, 0, 0], [3.5, 1, 0], [3.5, 0.3, 0]], float)
    tet = np.array([[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]]) + len(V)
    V2, F2 = np.vstack([V, flat]), np.vstack([F, tet])
    W, G, K = mend_union(V2, F2, np.arange(len(F2)), np.arange(len(F), len(F2)))
    assert np.array_equal(W, V) and np.array_equal(G, F) and np.array_equal(K, np.arange(len(F)))
    with pytest.raises(JoinError, match="mending it would remove"):   # never a solid whole
        mend_union(V, F, np.arange(len(F)), np.arange(len(F)))

"""Any triangle mesh in, a closed manifold mesh out: each kind of defect, made in code, becomes a
hole that is filled, and no fill adds a defect (repair.defects, repair.validate)."""
import numpy as np
import pytest

from srcurvann.cli import main as cli_main
from srcurvann.mesh import topology as topo
from srcurvann.mesh.io import load_mesh, save_mesh
from srcurvann.repair.core import repair_mesh
from srcurvann.repair.defects import make_repairable
from srcurvann.repair.run import repair_arrays
from srcurvann.repair.validate import FaceIndex, crossing_faces, output_checks, triangles_intersect
from srcurvann.roi.fill import cap_frame
from srcurvann.roi.source import ImageInpainting
from srcurvann.inpaint import get_inpainter
from conftest import SHARED, icosphere, settings

CLEAN = dict(merge_tolerance=1e-9, min_face_area=1e-14)


def assert_clean(V, F, open_loops=0):
    """Closed but for ``open_loops`` loops, edge- and vertex-manifold, consistently oriented."""
    rep = topo.topology_report(F, len(V))
    assert rep.nonmanifold_edges == 0 and rep.nonmanifold_vertices == 0, rep
    assert rep.inconsistent_edges == 0, rep
    loops = topo.boundary_loops(F) if rep.boundary_edges else []
    assert len(loops) == open_loops, (len(loops), open_loops)


def self_crossing(V, F) -> int:
    """How many faces cross another (not across a shared vertex or edge)."""
    return len(crossing_faces(V, F, np.arange(len(F)), FaceIndex(V, F)))


def fill_crossings(V, F, V2, F2) -> int:
    """How many faces of the output that the input does not have (the fills) cross another face
    of the output: a fill that adds a self-intersection, counted without testing the input's own
    faces against each other."""
    key = lambda V_, F_: {tuple(sorted(map(tuple, np.round(V_[f], 12)))) for f in F_}  # noqa: E731
    old = key(V, F)
    new = np.array([i for i, f in enumerate(F2)
                    if tuple(sorted(map(tuple, np.round(V2[f], 12)))) not in old], np.int64)
    if not len(new):
        return 0
    return len(crossing_faces(V2, F2, new, FaceIndex(V2, F2)))


def repaired(V, F, **kw):
    """The repair's one path on a fixture; no face it adds crosses the output's other faces."""
    s = settings(probe=0, **kw)
    src = ImageInpainting(get_inpainter("identity"))
    V2, F2, _, rep = repair_arrays(V, F, src, s, name="fixture")
    assert fill_crossings(np.asarray(V, float), np.asarray(F), V2, F2) == 0
    assert rep.checks == output_checks(V2, F2, rep.count("skipped"))   # local = whole-mesh check
    return V2, F2, rep


def holed_sphere(subdiv=3):
    V, F = icosphere(subdiv)
    keep = V[F].mean(1)[:, 2] < 0.85                    # a cap removed: one hole
    return V, F[keep]


def test_the_triangle_test_separates_touching_from_crossing():
    A = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], float)
    pierce = np.array([[[0.2, 0.2, -1], [0.2, 0.2, 1], [0.3, 0.3, 1]]], float)
    above = np.array([[[0, 0, 1], [1, 0, 1], [0, 1, 1]]], float)
    inside = np.array([[[0.1, 0.1, 0], [0.5, 0.1, 0], [0.1, 0.5, 0]]], float)   # coplanar
    apart = np.array([[[2, 2, 0], [3, 2, 0], [2, 3, 0]]], float)
    got = triangles_intersect(np.repeat(A, 4, 0), np.concatenate([pierce, above, inside, apart]))
    assert got.tolist() == [True, False, True, False]
    V, F = icosphere(3)
    assert self_crossing(V, F) == 0                        # neighbours touch; none crosses


def test_the_triangle_test_does_not_depend_on_how_a_face_lists_its_corners():
    """A sliver (two corners one rounding step apart: its own normal is noise) lying coplanar
    beside a triangle, 0.2 away: disjoint in every rotation of either, and either way round."""
    A = np.array([[0.0, -0.2, 0.7], [0.19999999999999996, -0.2, 0.5], [0.5, -0.2, 0.5]])
    B = np.array([[0.5, -0.2, 0.19999999999999998], [1.0, -0.2, 0.7], [0.5, -0.2, 0.2]])
    rot = lambda T: np.stack([np.roll(T, k, 0) for k in range(3)])       # noqa: E731
    TA, TB = np.repeat(rot(A), 3, 0), np.tile(rot(B), (3, 1, 1))
    assert not triangles_intersect(TA, TB).any() and not triangles_intersect(TB, TA).any()
    touching = np.array([[0.5, -0.2, 0.5], [1.0, -0.2, 0.7], [0.6, -0.2, 0.2]])   # a corner of A
    hit = triangles_intersect(np.repeat(rot(A), 3, 0), np.tile(rot(touching), (3, 1, 1)))
    assert hit.all()                                         # (closed sets: a shared corner)


def test_a_non_manifold_fin_is_removed_and_its_surface_kept():
    V, F = icosphere(2)
    a, b = F[0, 0], F[0, 1]
    tip = (V[a] + V[b]) / 2 * 1.5                          # a fin standing on edge (a, b)
    V2 = np.vstack([V, tip])
    F2 = np.vstack([F, [a, b, len(V)]])
    r = make_repairable(V2, F2, **CLEAN)
    assert r.removed == {"non-manifold edge": 1} and len(r.F) == len(F)
    assert_clean(r.V, r.F)
    Vout, Fout, rep = repaired(V2, F2)
    assert_clean(Vout, Fout) and rep.removed == {"non-manifold edge": 1}
    assert np.array_equal(Vout[: len(V)], V)               # every kept vertex, bit for bit


def test_a_bow_tie_vertex_is_split_and_both_sheets_repaired():
    V, F = holed_sphere(2)                                  # its hole is at the top
    low = int(np.argmin(V[:, 2]))                           # an inner vertex, far from it
    W = V * np.array([1, 1, -1]) + np.array([0, 0, 2 * V[low, 2]])   # mirrored below it
    V2 = np.vstack([V, W])
    F2 = np.vstack([F, F[:, ::-1] + len(V)])
    F2[F2 == len(V) + low] = low                             # the two meet at that one vertex
    Vout, Fout, rep = repaired(V2, F2)
    assert any("pinched" in n for n in rep.notes)
    assert_clean(Vout, Fout)
    assert topo.face_components(Fout, len(Vout))[0] == 2


def test_a_zero_area_sliver_and_a_duplicate_face_are_removed():
    V, F = holed_sphere()
    a, b = F[5, 0], F[5, 1]
    V2 = np.vstack([V, (V[a] + V[b]) / 2])                 # a collinear sliver on edge (a, b)
    F2 = np.vstack([F, [a, len(V), b], F[7]])              # ... and face 7 twice
    r = make_repairable(V2, F2, **CLEAN)
    assert r.removed == {"zero-area": 1, "duplicate": 1}
    Vout, Fout, rep = repaired(V2, F2)
    assert_clean(Vout, Fout)
    assert rep.removed == {"zero-area": 1, "duplicate": 1}


def test_a_flipped_patch_is_re_oriented_without_losing_a_face():
    V, F = holed_sphere()
    F2 = F.copy()
    patch = V[F].mean(1)[:, 0] > 0.6
    F2[patch] = F2[patch][:, ::-1]
    r = make_repairable(V, F2, **CLEAN)
    assert r.removed == {} and len(r.F) == len(F)
    assert_clean(r.V, r.F, open_loops=1)
    assert topo.signed_volume(r.V, r.F) * topo.signed_volume(V, F) > 0   # the majority's way
    Vout, Fout, _ = repaired(V, F2)
    assert_clean(Vout, Fout)


def mobius(n=24, w=0.3):
    """A triangulated Möbius strip: open, non-orientable."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    V = []
    for s in (-w, w):
        V.append(np.c_[(1 + s * np.cos(t / 2)) * np.cos(t), (1 + s * np.cos(t / 2)) * np.sin(t),
                       s * np.sin(t / 2)])
    V = np.vstack(V)
    F = []
    for i in range(n):
        j = (i + 1) % n
        a, b, c, d = i, j, n + i, n + j
        if j == 0:                                          # the half twist
            b, d = d, b
        F += [[a, b, d], [a, d, c]]
    return V, np.array(F)


def test_a_mobius_strip_loses_the_smallest_set_that_orients_it():
    V, F = mobius()
    assert topo.topology_report(F, len(V)).inconsistent_edges > 0
    r = make_repairable(V, F, **CLEAN)
    assert 0 < r.removed["inconsistent winding"] <= 2
    assert topo.topology_report(r.F, len(r.V)).inconsistent_edges == 0
    Vout, Fout, rep = repaired(V, F)                        # its border may stay open: its fill
    assert_clean(Vout, Fout, open_loops=rep.count("skipped"))     # would cross the strip
    assert rep.checks["manifold"] and rep.checks["oriented"] and rep.checks["closed"]


def card_in_opening():
    """A sphere with a cap removed and a card (two triangles) standing in the opening: every
    fill of the sphere's hole crosses the card."""
    V, F = holed_sphere(3)
    z = V[np.unique(topo.boundary_loops(F)[0])][:, 2].mean()
    sheet = np.array([[-0.2, 0, z - 0.3], [0.2, 0, z - 0.3], [0.2, 0, z + 0.3], [-0.2, 0, z + 0.3]])
    n = len(V)
    return np.vstack([V, sheet]), np.vstack([F, [[n, n + 1, n + 2], [n, n + 2, n + 3]]])


def test_a_fill_that_crosses_a_nearby_sheet_takes_the_faces_it_crosses_and_closes():
    V2, F2 = card_in_opening()
    assert self_crossing(V2, F2) == 0
    r = repair_mesh(V2, F2, None, settings(probe=0))
    assert not r.skipped
    assert r.removed_faces == 2 and r.m_kept == len(F2) - 2         # the card, and only it
    assert r.removed_area == pytest.approx(0.4 * 0.6)
    assert np.array_equal(r.F[:r.m_kept], F2[:-2])                  # the sphere's faces, kept
    assert self_crossing(r.V, r.F) == 0
    assert r.checks["manifold"] and r.checks["oriented"] and r.checks["closed"]
    assert r.checks == output_checks(r.V, r.F, 0)
    assert np.array_equal(r.V[:len(V2)], V2)                        # no vertex moved
    assert any("input faces around the crossing removed" in h.get("reason", "") for h in r.holes)


def test_with_no_rounds_the_card_is_given_a_thickness_and_joined_to_the_sphere():
    """The card encloses no volume (every fill of its border lies on it): it becomes a plate,
    joined to the sphere by a union, and every hole closes with nothing crossing."""
    V2, F2 = card_in_opening()
    r = repair_mesh(V2, F2, None, settings(probe=0, resolve_rounds=0))
    assert not r.skipped
    assert self_crossing(r.V, r.F) == 0
    assert r.checks["manifold"] and r.checks["oriented"] and r.checks["closed"]
    assert np.array_equal(r.V[:len(V2)], V2)                        # no vertex moved
    reasons = [h.get("reason", "") for h in r.holes]
    assert any("a sheet" in w and "given a thickness" in w and "boolean union" in w
               for w in reasons)
    V, F = icosphere(3)
    assert topo.signed_volume(r.V, r.F) > 0.95 * topo.signed_volume(V, F)   # a solid, outward


def test_a_crossing_that_would_take_too_much_of_the_input_leaves_it_whole():
    """With no rounds and no sheet thickness the hole stays open, with its reason, and every
    input face stays."""
    V2, F2 = card_in_opening()
    r = repair_mesh(V2, F2, None, settings(probe=0, resolve_rounds=0, sheet_thickness=0.0))
    assert r.removed_faces == 0 and r.m_kept == len(F2)
    assert np.array_equal(r.F[:len(F2)], F2)
    assert any("crosses another part" in s["reason"] and "encloses no volume" in s["reason"]
               for s in r.skipped)                  # (the card: a sheet, never joined)
    assert self_crossing(r.V, r.F) == 0
    assert r.checks["manifold"] and r.checks["oriented"] and r.checks["closed"]


def test_a_hole_merged_into_a_site_that_fails_is_closed_alone():
    """A site fails as a whole when one of its fills keeps crossing (the card's opening, with no
    rounds and no sheet thickness); a hole merged into it whose own fill crosses nothing once
    the other fill is gone is closed by that fill, and the other stays open."""
    from srcurvann.repair.resolve import _alone
    from srcurvann.repair.surface import Surface
    from srcurvann.roi.fill import FILL_QUANTUM, liepa_fill

    V2, F2 = card_in_opening()
    low = int(np.argmin(V2[:, 2]))                                  # a second hole, far below:
    F3 = F2[~(F2 == low).any(1)]                                    # the lowest vertex's fan
    fill = liepa_fill(V2, F3)
    S = Surface(fill.V, fill.F, len(F3), fill.holes, FILL_QUANTUM * 2.0)
    for h in fill.holes:
        S.index.kill(np.asarray(h["faces"]))
    z = [V2[h["loops"][0], 2].mean() for h in fill.holes]
    far, opening = int(np.argmin(z)), int(np.argmax([len(h["loops"][0]) for h in fill.holes]))
    records = [{"loop_index": h["loop_index"], "edges": len(h["loops"][0])} for h in fill.holes]
    closed = _alone(S, [{"holes": set(range(len(fill.holes)))}], fill.holes, records, [],
                    2 ** 0.5, 10.0)
    assert far in closed and opening not in closed       # the card's opening stays open
    kept = np.asarray(fill.holes[far]["faces"])
    assert S.alive[kept].all() and not len(S.crossing(kept)[0])
    assert "closed alone by its first fill" in records[far]["reason"]


def terrain(n=40, relief=0.15, seed=0):
    """A height field over the unit square, normals up: one border loop."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n), indexing="ij")
    z = sum(relief / k * np.sin(2 * np.pi * k * (rng.normal() * x + rng.normal() * y) + rng.normal())
            for k in range(1, 5))
    V = np.stack([x.ravel(), y.ravel(), z.ravel()], 1)
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return V, np.r_[np.stack([a, b, c], 1), np.stack([a, c, d], 1)]


def test_a_terrain_border_is_capped_by_walls_and_a_floor_that_cross_nothing():
    V, F = terrain()
    assert len(topo.boundary_loops(F)) == 1
    r = repair_mesh(V, F, None, settings(probe=0))
    assert not r.skipped and r.removed_faces == 0
    assert "floor" in r.holes[0]["reason"]
    assert r.checks["manifold"] and r.checks["oriented"] and r.checks["closed"]
    assert self_crossing(r.V, r.F) == 0
    assert topo.signed_volume(r.V, r.F) > 0                         # a solid, outward
    d = cap_frame(V[topo.boundary_loops(F)[0]])[0]                   # the cap's direction
    assert d[2] < -0.9                                               # down, about
    h = r.V[len(V):] @ d
    floor = np.isclose(h, h.max(), rtol=0, atol=1e-9)
    assert floor.sum() > 4 and h.max() > (V @ d).max()               # a floor past it all
    assert np.array_equal(r.V[:len(V)], V)


def test_keep_border_leaves_a_terrain_open_and_untouched():
    V, F = terrain()
    r = repair_mesh(V, F, None, settings(probe=0, keep_border=True))
    assert len(r.skipped) == 1 and "--keep-border" in r.skipped[0]["reason"]
    assert np.array_equal(r.V, V) and np.array_equal(r.F, F)


def test_an_open_shell_is_capped_across_its_border():
    """A hemisphere: CGAL's fill of its rim is replaced by a cap when it crosses, else kept;
    either way the shell comes out closed, oriented and free of crossings."""
    V, F = icosphere(3)
    keep = V[F].mean(1)[:, 2] > 0
    F = F[keep]
    r = repair_mesh(V, F, None, settings(probe=0))
    assert not r.skipped
    assert r.checks["manifold"] and r.checks["oriented"] and r.checks["closed"]
    assert self_crossing(r.V, r.F) == 0
    assert topo.signed_volume(r.V, r.F) > 0


def test_a_lone_triangle_is_dropped_and_the_other_hole_still_filled(tmp_path, capsys):
    V, F = holed_sphere()
    n = len(V)
    V2 = np.vstack([V, [[3, 0, 0], [4, 0, 0], [3, 1, 0]]])
    F2 = np.vstack([F, [[n, n + 1, n + 2]]])
    save_mesh(tmp_path / "in.ply", V2, F2)
    rc = cli_main(["repair", str(tmp_path / "in.ply"), "-o", str(tmp_path / "out.ply"),
                   "--inpainter", "identity", "--probe", "0"])
    err = capsys.readouterr().err
    assert rc == 0 and "isolated face" in err
    Vo, Fo = load_mesh(tmp_path / "out.ply")
    assert_clean(Vo, Fo)
    # the fill alone leaves such a hole open instead of failing the mesh
    r = repair_mesh(V2, F2, None, settings(probe=0))
    assert any("repeat an input face" in s["reason"] for s in r.skipped)
    assert r.checks["closed"]


def test_strict_keeps_the_refusal_and_check_says_what_repair_will_do(tmp_path, capsys):
    V, F = icosphere(2)
    a, b = F[0, 0], F[0, 1]
    V2 = np.vstack([V, (V[a] + V[b]) * 0.75])
    F2 = np.vstack([F, [a, b, len(V)]])
    save_mesh(tmp_path / "fin.ply", V2, F2)
    assert cli_main(["check", str(tmp_path / "fin.ply")]) == 0
    out = capsys.readouterr().out
    assert "srcurvann repair takes it: removes 1 non-manifold edge faces, then fills 0 holes" in out
    assert cli_main(["check", "--strict", str(tmp_path / "fin.ply")]) == 1
    assert "refuses it" in capsys.readouterr().out
    rc = cli_main(["repair", str(tmp_path / "fin.ply"), "-o", str(tmp_path / "o.ply"),
                   "--strict", "--inpainter", "identity"])
    assert rc == 2 and "non-manifold edges" in capsys.readouterr().err
    assert not (tmp_path / "o.ply").exists()


def test_a_point_set_says_how_to_make_a_surface(tmp_path, capsys):
    pts = np.random.default_rng(0).random((50, 3))
    p = tmp_path / "scan.ply"
    p.write_text("ply\nformat ascii 1.0\nelement vertex 50\nproperty float x\nproperty float y\n"
                 "property float z\nend_header\n" + "\n".join(" ".join(map(str, r)) for r in pts)
                 + "\n")
    rc = cli_main(["repair", str(p), "-o", str(tmp_path / "o.ply")])
    err = capsys.readouterr().err
    assert rc == 2 and "scan.ply" in err and "point set" in err and "screened Poisson" in err


def test_min_component_faces_drops_small_islands():
    V, F = holed_sphere()
    n = len(V)
    V2 = np.vstack([V, V[:4] * 0.1 + 3.0])
    tet = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]]) + n
    F2 = np.vstack([F, tet])
    Vo, Fo, rep = repaired(V2, F2, min_component_faces=10)
    assert rep.removed == {"small component": 4}
    assert topo.face_components(Fo, len(Vo))[0] == 1
    Vk, Fk, rep = repaired(V2, F2)                           # default: every component kept
    assert topo.face_components(Fk, len(Vk))[0] == 2 and rep.removed == {}


BAD = sorted((SHARED / "bad").iterdir()) if (SHARED / "bad").is_dir() else []


@pytest.mark.shared
@pytest.mark.skipif(not BAD, reason="../shared/meshes/bad is absent")
@pytest.mark.parametrize("path", BAD, ids=lambda p: p.name)
def test_a_shared_broken_mesh_is_repaired_by_the_command_and_its_fills_cross_nothing(
        path, tmp_path, capsys):
    """Through ``srcurvann repair`` as a user runs it (probe gate off: it is not what is tested):
    a readable mesh comes out manifold, oriented, closed but for holes the summary says were
    left open, and no face the repair added crosses another; an unreadable one gets an error
    naming the file and no output."""
    from srcurvann.mesh.io import MeshError

    try:
        V, F = load_mesh(path)
    except MeshError:
        V = F = None
    if F is not None and len(F) > 70000:                # the large ones: benchmarks/defects.py
        pytest.skip(f"{path.name}: {len(F)} faces, measured by benchmarks/defects.py")
    out = tmp_path / f"{path.stem}.ply"
    rc = cli_main(["repair", str(path), "-o", str(out), "--inpainter", "identity", "--probe", "0"])
    err = capsys.readouterr().err
    if F is None:
        assert rc != 0 and path.name in err and not out.exists(), err
        return
    assert rc == 0, err
    Vo, Fo = load_mesh(out)
    rep = topo.topology_report(Fo, len(Vo))
    assert rep.nonmanifold_edges == 0 and rep.nonmanifold_vertices == 0, (path.name, rep)
    assert rep.inconsistent_edges == 0, (path.name, rep)
    assert rep.boundary_edges == 0 or "left open" in err, (path.name, err)
    assert fill_crossings(V, F, Vo, Fo) == 0, path.name

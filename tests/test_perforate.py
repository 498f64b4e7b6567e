import json

import numpy as np
import pytest

from srcurvann.core.seeding import rng_for
from srcurvann.dataset.perforate import (PerforationError, farthest_point_sampling, perforate,
                                         perforate_file)
from srcurvann.mesh import topology as topo
from srcurvann.mesh.io import load_mesh, save_ply
from conftest import icosphere, torus

KW = dict(n_holes=5, min_fraction=0.02, max_fraction=0.1, max_retries=10)


def test_fps_picks_extremes_first():
    V = np.stack([np.linspace(0, 1, 11), np.zeros(11), np.zeros(11)], 1)
    idx = farthest_point_sampling(V, 3, first=0)
    assert idx.tolist() == [0, 10, 5]


def check_invariants(V, F, p, max_fraction=0.1):
    # one component, every hole a simple loop, nothing non-manifold
    rep = topo.topology_report(p.F, len(p.V))
    assert rep.components == 1 and rep.nonmanifold_vertices == 0 and rep.nonmanifold_edges == 0
    loops = topo.boundary_loops(p.F)
    recorded = [lp for h in p.holes for lp in h["loops"]]
    assert sorted(map(tuple, recorded)) == sorted(tuple(lp.tolist()) for lp in loops)
    assert 1 <= len(p.holes) <= 5
    # indexing: the perforated mesh is the ground truth's surviving part, untouched
    assert np.array_equal(p.V, V[p.kept])
    keep_faces = np.setdiff1d(np.arange(len(F)), p.removed_faces)
    assert np.array_equal(p.kept[p.F], F[keep_faces])
    assert np.array_equal(np.sort(np.r_[p.kept, p.removed_vertices]), np.arange(len(V)))
    assert p.fraction < max_fraction
    # each hole's loops lie on the ground truth's removed faces of that hole
    for h in p.holes:
        ring = set(np.unique(F[h["faces"]]).tolist())
        assert all(set(lp) <= ring for lp in h["loops_gt"])
        assert all(np.array_equal(p.kept[lp], lg) for lp, lg in zip(h["loops"], h["loops_gt"]))


@pytest.mark.parametrize("mesh", ["sphere", "torus"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_perforation_invariants(mesh, seed):
    V, F = icosphere(4) if mesh == "sphere" else torus(n_major=80, n_minor=30)
    p = perforate(V, F, rng=rng_for(seed, "perforate", mesh), **KW)
    check_invariants(V, F, p)
    assert len(p.holes) == 5  # far-apart seeds on a smooth surface never merge


def test_tiny_mesh_is_rejected_with_reason():
    V, F = icosphere(0)  # 12 vertices
    with pytest.raises(PerforationError, match="too small"):
        perforate(V, F, rng=np.random.default_rng(0), **KW)


def test_perforate_file_byte_identical_rerun(tmp_path):
    V, F = icosphere(3)
    save_ply(tmp_path / "s.ply", V, F)
    outs = []
    for run in ("a", "b"):
        out = tmp_path / run
        (out / "meshes").mkdir(parents=True)
        (out / "holes").mkdir()
        row = perforate_file(("s", tmp_path / "s.ply"), out_dir=out, seed=7, **KW)
        outs.append(((out / "meshes" / "s.ply").read_bytes(), (out / "holes" / "s.json").read_bytes()))
        assert row["ok"] and row["holes"] >= 1
    assert outs[0] == outs[1]
    rec = json.loads(outs[0][1])
    Vp, Fp = load_mesh(tmp_path / "a" / "meshes" / "s.ply")
    kept = np.setdiff1d(np.arange(len(V)), rec["removed_vertices"])
    assert np.array_equal(Vp, V[kept])
    assert len(topo.boundary_loops(Fp)) == sum(len(h["loops"]) for h in rec["holes"])


def _box():
    """A cube whose six faces are finely triangulated (inner vertices on every face) and meet
    at sharp edges: the faces a planar perforation takes from."""
    import trimesh

    b = trimesh.creation.box(extents=(1, 1, 1)).subdivide().subdivide().subdivide()
    return np.asarray(b.vertices), np.asarray(b.faces)


def test_planar_holes_lie_inside_flat_faces_and_a_ball_has_none():
    V, F = _box()
    p = perforate(V, F, rng=rng_for(0, "perforate", "box"), **KW, planar_angle=5.0)
    check_invariants(V, F, p)
    cross = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    n = cross / np.linalg.norm(cross, axis=1, keepdims=True)
    for h in p.holes:                   # every removed face of a hole in one plane: a flat truth
        nf = n[h["faces"]]
        assert np.allclose(nf, nf[0], atol=1e-9)
    assert len({tuple(np.round(n[h["faces"][0]], 6)) for h in p.holes}) == len(p.holes)
    Vs, Fs = icosphere(4)               # finely curved everywhere: no plane, however flat locally
    with pytest.raises(PerforationError, match="no planar face"):
        perforate(Vs, Fs, rng=rng_for(0, "perforate", "ball"), **KW, planar_angle=5.0)

"""Mesh repair: coarse fill, guarantees, the curvature-guided deformation, the CLI on real inputs."""
import numpy as np
import pytest

from srcurvann.cli import main as cli_main
from srcurvann.core.seeding import rng_for
from srcurvann.dataset.perforate import perforate
from srcurvann.evaluate.metrics import hole_distance
from srcurvann.inpaint import get_inpainter
from srcurvann.mesh import topology as topo
from srcurvann.mesh.io import load_mesh, save_mesh
from srcurvann.mesh.normalize import normalize
from srcurvann.repair.core import repair_mesh
from srcurvann.repair.run import BASELINES, run_baseline
from srcurvann.roi.fill import liepa_fill
from srcurvann.roi.source import ImageInpainting, OffsetOracle, Oracle
from conftest import SHARED, FnSource, icosphere, settings

KW = dict(image_size=64, margin=3, param="harmonic", transform="arctan", scale=8.0, context=1.0,
          max_rings=6, fair_iters=4, damping=0.01, normal_only=True, band_smooth_iters=0)


def bumpy_sphere(subdiv=4, bumps=6, seed=0):
    """A unit sphere with Gaussian bumps along the normal: curved, with detail to recover."""
    V, F = icosphere(subdiv)
    rng = np.random.default_rng(seed)
    centers = rng.normal(size=(bumps, 3))
    centers /= np.linalg.norm(centers, axis=1, keepdims=True)
    h = sum(0.12 * np.exp(-np.sum((V - c) ** 2, 1) / 0.04) for c in centers)
    return V * (1 + h)[:, None], F


def perforated(V, F, seed=1, n_holes=3):
    p = perforate(V, F, rng=rng_for(seed, "test"), n_holes=n_holes, min_fraction=0.03,
                  max_fraction=0.06, max_retries=10)
    return p


def test_liepa_fill_keeps_every_original_vertex_and_closes_the_mesh():
    V, F = bumpy_sphere()
    p = perforated(V, F)
    fill = liepa_fill(p.V, p.F)
    assert (fill.V[: len(p.V)] == p.V).all()
    assert (fill.F[: len(p.F)] == p.F).all()
    rep = topo.topology_report(fill.F, len(fill.V))
    assert rep.boundary_edges == 0 and rep.nonmanifold_edges == 0 and rep.components == 1
    assert rep.genus == 0
    assert len(fill.holes) == len(topo.boundary_loops(p.F))
    assert all(len(h["vertices"]) > 0 for h in fill.holes)


@pytest.mark.parametrize("deform", ["fairing", "paper"])
def test_repair_never_moves_an_original_vertex_and_is_watertight(deform):
    V, F = bumpy_sphere()
    p = perforated(V, F)
    r = repair_mesh(p.V * 3.0 + 1.0, p.F, ImageInpainting(get_inpainter("biharmonic")), settings(deform=deform, **KW))
    assert np.array_equal(r.V[: len(p.V)], p.V * 3.0 + 1.0)        # exactly, in the input frame
    rep = topo.topology_report(r.F, len(r.V))
    assert rep.boundary_edges == 0 and rep.nonmanifold_edges == 0 and rep.components == 1
    assert topo.signed_volume(r.V, r.F) > 0                        # still outward
    assert any(h["deformed"] for h in r.holes)


def test_oracle_fairing_moves_the_fill_toward_the_truth_over_a_bump():
    V, F = bumpy_sphere(subdiv=5, bumps=4, seed=3)
    p = perforated(V, F, seed=2, n_holes=3)
    liepa = repair_mesh(p.V, p.F, None, settings())
    oracle = Oracle(V, F, p.kept, p.removed_faces, settings(image_size=96, margin=3).render)
    r = repair_mesh(p.V, p.F, oracle, settings(deform="fairing", **KW | {"image_size": 96}))
    e0 = hole_distance(V, F, p.removed_faces, liepa.V, liepa.F)["mean"]
    e1 = hole_distance(V, F, p.removed_faces, r.V, r.F)["mean"]
    assert e1 < 0.8 * e0, (e0, e1)
    # coarse to fine: deform a coarser fill first, carry it to the fine fill, deform again
    c2f = repair_mesh(p.V, p.F, oracle, settings(deform="fairing", **KW | {"image_size": 96, "coarse_density": 0.8}))
    assert np.array_equal(c2f.V[: len(p.V)], p.V) and np.array_equal(c2f.F, r.F)
    assert hole_distance(V, F, p.removed_faces, c2f.V, c2f.F)["mean"] < 0.8 * e0
    # the offset target's ceiling: the fill moved along its normals onto the truth, closer still
    off = OffsetOracle(V, F, p.kept, p.removed_faces, settings(image_size=96, margin=3).render)
    ro = repair_mesh(p.V, p.F, off, settings(deform="fairing", **KW | {"image_size": 96}))
    assert np.array_equal(ro.V[: len(p.V)], p.V) and np.array_equal(ro.F, r.F)
    assert hole_distance(V, F, p.removed_faces, ro.V, ro.F)["mean"] < 0.5 * e1
    assert all(h.get("iterations") == 0 for h in ro.holes if h.get("deformed"))
    # a zero-curvature target is plain fairing: it cannot recover the bump
    flat = repair_mesh(p.V, p.F, FnSource(lambda img: np.full_like(img.rgb, (0, 255, 0))),
                       settings(**KW))
    assert hole_distance(V, F, p.removed_faces, flat.V, flat.F)["mean"] > e1


def test_hole_too_large_or_without_interior_keeps_the_coarse_fill_with_a_warning():
    V, F = bumpy_sphere(subdiv=3)
    p = perforated(V, F)
    r = repair_mesh(p.V, p.F, ImageInpainting(get_inpainter("biharmonic")), settings(**KW | {"max_hole_fraction": 0.001}))
    assert r.warnings and all("coarse fill only" in w for w in r.warnings)
    assert not any(h["deformed"] for h in r.holes)
    assert topo.topology_report(r.F, len(r.V)).boundary_edges == 0


def test_holes_with_few_new_vertices_keep_liepas_fill_exactly():
    V, F = bumpy_sphere(subdiv=4)
    p = perforated(V, F)
    src = ImageInpainting(get_inpainter("biharmonic"))
    fill = liepa_fill(*normalize(p.V)[:1], p.F)           # the repair's own fill (its frame)
    sizes = sorted(len(h["vertices"]) for h in fill.holes)
    cut = sizes[len(sizes) // 2]                          # the smaller holes fall under it
    liepa = repair_mesh(p.V, p.F, None, settings())
    r = repair_mesh(p.V, p.F, src, settings(**KW | {"min_new_vertices": cut}))
    assert np.array_equal(r.F, liepa.F)
    for h, rec in zip(fill.holes, r.holes):
        idx = np.asarray(h["vertices"])
        if len(idx) < cut:
            assert not rec["deformed"] and "min_new_vertices" in rec["reason"]
            assert np.array_equal(r.V[idx], liepa.V[idx])  # Liepa's positions, bit for bit
    assert any(rec["deformed"] for rec in r.holes)        # the larger ones still deform
    assert np.array_equal(r.V[: len(p.V)], p.V)


def test_closed_mesh_passes_through_unchanged():
    V, F = icosphere(2)
    r = repair_mesh(V, F, ImageInpainting(get_inpainter("biharmonic")), settings(**KW))
    assert np.array_equal(r.V, V) and np.array_equal(r.F, F) and not r.holes


@pytest.mark.parametrize("name", BASELINES)
def test_baselines_close_the_holes(name):
    V, F = bumpy_sphere(subdiv=3)
    p = perforated(V, F)
    V2, F2, _ = run_baseline(name, p.V, p.F, settings())
    assert len(topo.boundary_halfedges(F2)) == 0, name


def _cli_round_trip(tmp_path, inpainter, src, out, *extra):
    """A perforated bumpy sphere saved as ``src``, repaired by the CLI with ``inpainter`` into
    ``out``: ``(rc, perforated mesh, repaired V, F)``."""
    V, F = bumpy_sphere(subdiv=3)
    p = perforated(V, F)
    save_mesh(tmp_path / src, p.V, p.F)
    rc = cli_main(["repair", str(tmp_path / src), "-o", str(tmp_path / out),
                   "--inpainter", inpainter, *extra])
    V2, F2 = load_mesh(tmp_path / out) if rc == 0 else (None, None)
    return rc, p, V2, F2


def test_cli_repair_round_trip_and_clear_errors(tmp_path, capsys):
    rc, p, V2, F2 = _cli_round_trip(tmp_path, "telea", "in.obj", "out.off")
    assert rc == 0
    assert topo.topology_report(F2, len(V2)).boundary_edges == 0
    assert np.allclose(V2[: len(p.V)], p.V, atol=1e-12)
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2 7\n")
    assert cli_main(["repair", str(tmp_path / "bad.obj"), "-o", str(tmp_path / "x.ply")]) == 2
    assert "bad.obj" in capsys.readouterr().err
    assert not (tmp_path / "x.ply").exists()


def test_cli_repair_with_a_named_network_uses_its_shipped_weights(tmp_path, capsys, monkeypatch):
    """The shipped weights, whatever the working directory holds (a ``models/aot`` there is not
    read); a ``--models`` folder without the network is an error naming the file."""
    (tmp_path / "models" / "aot").mkdir(parents=True)
    (tmp_path / "models" / "aot" / "model.pt").write_bytes(b"not a model")
    monkeypatch.chdir(tmp_path)
    rc, p, V2, F2 = _cli_round_trip(tmp_path, "aot", "in.ply", "out.ply")
    assert rc == 0
    assert "shipped weights" in capsys.readouterr().err
    assert topo.topology_report(F2, len(V2)).boundary_edges == 0
    assert np.array_equal(V2[: len(p.V)], p.V)
    rc, *_ = _cli_round_trip(tmp_path, "aot", "in.ply", "out2.ply", "--models", "none")
    err = capsys.readouterr().err
    assert rc == 2 and "none/aot/model.pt" in err and not (tmp_path / "out2.ply").exists()


REAL_HOLES = sorted((SHARED / "real-holes").iterdir()) if (SHARED / "real-holes").is_dir() else []


@pytest.mark.shared
@pytest.mark.skipif(not REAL_HOLES, reason="../shared/meshes/real-holes is absent")
@pytest.mark.parametrize("path", REAL_HOLES, ids=lambda p: p.name)
def test_real_holes_are_repaired(path, tmp_path):
    """Genuine holes through the command (probe gate off: not what is tested): closed, the
    original vertices bit for bit."""
    Vin, Fin = load_mesh(path)
    out = tmp_path / f"{path.stem}.ply"
    assert cli_main(["repair", str(path), "-o", str(out), "--inpainter", "biharmonic",
                     "--probe", "0"]) == 0
    V, F = load_mesh(out)
    assert topo.topology_report(F, len(V)).boundary_edges == 0
    assert np.abs(V[: len(Vin)] - Vin).max() < 1e-12


@pytest.mark.parametrize("seed", [1, 2])
def test_identity_source_is_neutral_in_both_modes(seed):
    """The identity is the method's neutral element: with the residual target the repair is
    Liepa's fill exactly in both modes; with the absolute target it stays near the fill, no worse
    than Liepa, and coarse to fine (displacement transfer) adds little to the fine-only move."""
    V, F = bumpy_sphere(seed=seed)
    p = perforated(V, F, seed=seed)
    liepa = repair_mesh(p.V, p.F, None, settings())
    src = ImageInpainting(get_inpainter("identity"))
    e0 = hole_distance(V, F, p.removed_faces, liepa.V, liepa.F)["mean"]
    moved = {}
    for target in ("residual", "absolute"):
        for density in (None, 0.8):
            r = repair_mesh(p.V, p.F, src, settings(target=target, coarse_density=density, **KW))
            assert np.array_equal(r.F, liepa.F) and np.array_equal(r.V[: len(p.V)], p.V)
            assert any(h["deformed"] for h in r.holes)
            moved[target, density] = float(np.abs(r.V - liepa.V).max())
            e = hole_distance(V, F, p.removed_faces, r.V, r.F)["mean"]
            assert e <= e0 * (1 + 1e-6), (target, density, e, e0)    # float32 distances
    scale = float(np.ptp(V, 0).max())
    assert moved["residual", None] < 1e-12 * scale and moved["residual", 0.8] < 1e-12 * scale
    # the identity moves the c2f result no farther than twice the fine-only one (placing the fine
    # fill on the coarse surface, the former transfer, moved it 3 to 7 times farther)
    assert 0 < moved["absolute", 0.8] < 2.0 * moved["absolute", None], moved


def test_carry_coarse_adds_the_coarse_displacement_to_the_fine_fill():
    from srcurvann.mesh import topology as tp
    from srcurvann.repair.hole import carry_coarse
    from srcurvann.roi.context import hole_context

    V, F = bumpy_sphere()
    p = perforated(V, F)
    coarse, fine = liepa_fill(p.V, p.F, density=0.8), liepa_fill(p.V, p.F)
    vc, vf = tp.vertex_faces(coarse.F, len(coarse.V)), tp.vertex_faces(fine.F, len(fine.V))
    by_loop = {h["loop_index"]: h for h in coarse.holes}
    checked = 0
    for h in fine.holes:
        if h["loop_index"] not in by_loop or not len(h["vertices"]):
            continue
        cc = hole_context(coarse, coarse.V, by_loop[h["loop_index"]], vc, 4)
        fc = hole_context(fine, fine.V, h, vf, 4)
        assert np.array_equal(carry_coarse(cc, cc.V.copy(), fc), fc.V)     # nothing moved
        Vk = cc.V.copy()
        Vk[cc.free] += [0.0, 0.0, 0.01]                 # every new coarse vertex up by 0.01
        out = carry_coarse(cc, Vk, fc)
        fixed = np.setdiff1d(np.arange(len(fc.V)), fc.free)
        assert np.array_equal(out[fixed], fc.V[fixed])
        dz = out[fc.free, 2] - fc.V[fc.free, 2]
        assert np.allclose(out[fc.free, :2], fc.V[fc.free, :2])
        assert (dz >= -1e-12).all() and (dz <= 0.01 + 1e-12).all() and dz.max() > 0.009
        checked += 1
    assert checked >= 3


def test_identity_is_a_repair_method_and_needs_no_model(tmp_path):
    from srcurvann.repair.run import make_source

    src = make_source("identity", settings().render, models=tmp_path)    # no models/identity/model.pt needed
    assert src.name == "identity"


def test_liepa_fill_is_byte_reproducible():
    """CGAL's fairing moves new vertices by about one ULP from call to call; the fill rounds
    them to a fine grid, so a repair (and the repair stage's outputs) reproduce bit for bit."""
    V, F = bumpy_sphere()
    p = perforated(V, F)
    fills = [liepa_fill(p.V, p.F, density=d) for d in (2 ** 0.5, 2 ** 0.5, 2 ** 0.5, 0.8, 0.8)]
    for f in fills[1:3]:
        assert np.array_equal(f.V, fills[0].V) and np.array_equal(f.F, fills[0].F)
    assert np.array_equal(fills[3].V, fills[4].V)
    a = repair_mesh(p.V, p.F, ImageInpainting(get_inpainter("identity")), settings(coarse_density=0.8, **KW))
    b = repair_mesh(p.V, p.F, ImageInpainting(get_inpainter("identity")), settings(coarse_density=0.8, **KW))
    assert np.array_equal(a.V, b.V)


def test_the_coarse_pass_takes_its_own_fairing_steps():
    """``coarse_fair_iters`` sets the coarse pass's steps and ``fair_iters`` the fine pass's;
    None gives the coarse pass the fine pass's count, the same repair as naming it. Either
    way the originals stay put and the coarse steps change where the new vertices land."""
    V, F = bumpy_sphere()
    p = perforated(V, F)
    src = ImageInpainting(get_inpainter("biharmonic"))
    # every step taken (the acceptance test may refuse the later ones on this target)
    kw = KW | {"coarse_density": 0.8, "fair_iters": 6, "fair_accept": False}
    a = repair_mesh(p.V, p.F, src, settings(coarse_fair_iters=2, **kw))
    deformed = [h for h in a.holes if h["deformed"]]
    assert deformed and all(h["iterations"] == 6 and h["coarse"]["iterations"] == 2
                            for h in deformed)
    b = repair_mesh(p.V, p.F, src, settings(coarse_fair_iters=None, **kw))
    c = repair_mesh(p.V, p.F, src, settings(coarse_fair_iters=6, **kw))
    assert all(h["coarse"]["iterations"] == 6 for h in b.holes if h["deformed"])
    assert np.array_equal(b.V, c.V)
    n = len(p.V)
    assert np.array_equal(a.V[:n], p.V) and np.array_equal(b.V[:n], p.V)
    assert np.abs(a.V[n:] - b.V[n:]).max() > 1e-6


def test_per_hole_work_is_local_and_exact():
    """No whole-mesh pass inside the loop over holes: every curvature, parametrization and solve
    of a repair reads one hole's surroundings; and the curvature a ROI is rendered with on its
    context equals the whole mesh's (two rings of context suffice)."""
    import srcurvann.repair.hole as hole_mod
    import srcurvann.roi.image as image_mod
    from srcurvann.images.curvature import mean_curvature
    from srcurvann.roi.context import RoiSettings, hole_rois

    V, F = bumpy_sphere(subdiv=5, bumps=8)
    p = perforate(V, F, rng=rng_for(0, "local"), n_holes=20, min_fraction=0.01,
                  max_fraction=0.02, max_retries=10)
    sizes = []

    def spy(fn):
        def wrapped(Vx, Fx, *a, **k):
            sizes.append(len(Vx))
            return fn(Vx, Fx, *a, **k)
        return wrapped

    fill = liepa_fill(p.V, p.F)
    H = mean_curvature(fill.V, fill.F)                      # once, the whole mesh
    render = settings(image_size=48, margin=3).render
    n_roi = 0
    for rec, roi in hole_rois(fill, fill.V, len(p.V), RoiSettings(1.0, 6, 0.25)):
        if roi is None:
            continue
        n_roi += 1
        a = image_mod.roi_image(roi, fill.V, render, H=H)
        b = image_mod.roi_image(roi, fill.V, render)          # curvature on the context alone
        assert np.allclose(a.t, b.t, atol=1e-6) and np.array_equal(a.mask, b.mask)
    assert n_roi >= 15
    old = (hole_mod.mean_curvature, image_mod.parametrize)
    try:
        hole_mod.mean_curvature = spy(hole_mod.mean_curvature)
        image_mod.parametrize = spy(image_mod.parametrize)
        r = repair_mesh(p.V, p.F, ImageInpainting(get_inpainter("identity")), settings(coarse_density=0.8, **KW | {"image_size": 48}))
    finally:
        hole_mod.mean_curvature, image_mod.parametrize = old
    assert sum(h["deformed"] for h in r.holes) >= 15
    assert len(sizes) >= 2 * 15 and max(sizes) < 0.05 * len(p.V), (max(sizes), len(p.V))


def test_the_fairings_acceptance_test_never_lets_the_fit_get_worse():
    """``accept``: each step is kept only if the curvature fit's residual falls, so the residual
    after k steps never rises with k (the plain steps carry no such guarantee), and the vertices
    that are not free never move."""
    from srcurvann.repair import deform as dfm

    V, F = icosphere(3)
    cap = F[V[F].mean(1)[:, 2] > 0.4]                        # a disk-shaped cap of the sphere
    Vc, Fc, _ = topo.remove_unreferenced(V, cap)
    ring = np.unique(np.concatenate(topo.boundary_loops(Fc)))
    free = np.setdiff1d(np.arange(len(Vc)), ring)
    rows = np.arange(len(Vc))
    rng = np.random.default_rng(0)
    V0 = Vc.copy()
    V0[free] += rng.normal(0, 0.02, (len(free), 3))         # a rough start
    H = np.full(len(rows), 6.0)                             # more curved than the sphere (1)

    def cost(X):
        L, A, N = dfm._operators(X, Fc)
        r = L[rows] @ X + 2.0 * H[:, None] * A[rows, None] * N[rows]
        return float((r * r).sum())

    costs = [cost(dfm.fair_to_curvature(V0, Fc, free, rows, H, iters=k, damping=0.01,
                                        accept=True)) for k in range(9)]
    assert all(b <= a for a, b in zip(costs, costs[1:])) and costs[-1] < costs[0]
    out = dfm.fair_to_curvature(V0, Fc, free, rows, H, iters=8, damping=0.01, accept=True)
    assert np.array_equal(out[ring], V0[ring])
    plain = dfm.fair_to_curvature(V0, Fc, free, rows, H, iters=8, damping=0.01)
    assert np.array_equal(plain[ring], V0[ring]) and np.isfinite(plain).all()


def test_the_fairings_own_operators_are_libigls_and_its_normal_equations_the_sparse_ones():
    """The fit's cotangent weights, mixed Voronoi areas and normals (numpy) equal libigl's on a
    mesh with obtuse and needle triangles, and its laid-out Laplacian rows, ``J^T J`` and
    ``J^T r`` (damped) equal the ones assembled from ``igl.cotmatrix`` with sparse matrices."""
    import igl
    import scipy.sparse as sp

    from srcurvann.images.curvature import vertex_normals
    from srcurvann.repair import deform as dfm

    V, F = bumpy_sphere(2)
    rng = np.random.default_rng(1)
    V = V + rng.normal(0, 0.1, V.shape)                     # obtuse corners and needles
    C, A, N = dfm._cot_areas_normals(V, F)
    Ai = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI).diagonal()
    assert np.allclose(C, igl.cotmatrix_entries(V, F), rtol=1e-9, atol=1e-12)
    assert np.allclose(A, Ai, rtol=1e-9, atol=1e-15) and (C < 0).any() and (C > 2).any()
    assert np.allclose(N, vertex_normals(V, F), atol=1e-12)
    free = np.flatnonzero(V[:, 2] > 0.3)
    rows = np.flatnonzero(V[:, 2] > 0.1)
    fit = dfm._Fit(F, len(V), rows, free)
    vals, _, _ = fit.operators(V)
    LR = igl.cotmatrix(V, F).tocsr()[rows]
    assert np.allclose(fit.times(vals, V), LR @ V, atol=1e-12)
    r = rng.normal(size=(len(rows), 3))
    LRf = LR[:, free]
    for normal_only in (True, False):
        J = (sp.vstack([LRf @ sp.diags(N[free, c]) for c in range(3)]) if normal_only
             else sp.block_diag([LRf] * 3))
        M, g = fit.normal_system(vals, N, r, normal_only, 0.01)
        JtJ = (J.T @ J).toarray()
        mu = 0.01 * JtJ.diagonal().mean()
        assert np.allclose(M.toarray(), JtJ + mu * np.eye(len(JtJ)), atol=1e-10)
        assert np.allclose(g, J.T @ r.T.reshape(-1), atol=1e-10)


def test_the_fairings_solver_matches_lu_and_falls_back_where_there_is_no_cholesky():
    """``solve_spd`` (LAPACK's dense Cholesky on a small system, Eigen's sparse one on a large
    one) gives the LU's answer on a damped normal-equation system of a mesh Laplacian, and an
    indefinite matrix, which has no Cholesky, still gets its answer, on both paths."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import spsolve

    from srcurvann.repair import deform as dfm

    for subdiv in (2, 3):                               # 161 and 641 unknowns
        V, F = icosphere(subdiv)
        L, _, _ = dfm._operators(V, F)
        J = L[:, 1:]                                    # one vertex fixed: full column rank
        M = (J.T @ J + 1e-3 * sp.identity(J.shape[1])).tocsc()
        b = np.random.default_rng(0).normal(size=M.shape[0])
        assert np.allclose(dfm.solve_spd(M, b), spsolve(M, b), rtol=1e-9, atol=1e-12)
    for n in (dfm.DENSE_MAX, dfm.DENSE_MAX + 1):
        d = np.ones(n)
        d[1] = -1.0
        ind = sp.diags(d).tocsc()
        assert np.allclose(dfm.solve_spd(ind, np.ones(len(d))), 1.0 / d)


def test_the_library_defaults_are_the_params():
    """``repair_mesh`` called without settings runs what the command and ``dvc repro`` run: the
    package's ``params.yaml``, every key (there is no second set of defaults)."""
    import dataclasses

    from srcurvann.core.config import load_params
    from srcurvann.repair.settings import RepairSettings

    cfg = load_params("params.yaml")
    d = RepairSettings.defaults()
    for f in dataclasses.fields(RepairSettings):
        if f.name in ("render", "clean"):
            continue
        want = cfg.repair[f.name]
        got = getattr(d, f.name)
        assert (list(got) if isinstance(got, tuple) else got) == want, f.name
    assert d.render.image_size == cfg.patches.image_size and d.render.scale == cfg.curvature.scale
    with pytest.raises(ValueError, match="repair.probe_margin"):
        dataclasses.replace(d, probe_margin=float("nan"))
    with pytest.raises(TypeError, match="probes"):
        d.replace(probes=0)



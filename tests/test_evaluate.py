"""Hausdorff evaluation: known distances, hole metrics, tables listing every method."""
import csv
import json

import numpy as np
import pytest
import trimesh

from srcurvann.core.atomic import write_json
from srcurvann.evaluate.hausdorff import evaluate_repair
from srcurvann.evaluate.stage import evaluate_dataset
from srcurvann.mesh import topology as topo
from srcurvann.mesh.io import save_ply
from srcurvann.repair.core import repair_mesh
from conftest import icosphere, settings

EV = dict(samples=4000, hole_samples=2000)


def box(n=12):
    m = trimesh.creation.box(extents=(1, 1, 1))
    for _ in range(3):
        m = m.subdivide()
    return np.asarray(m.vertices, float), np.asarray(m.faces, np.int64)


def punch(V, F, center, radius):
    """Remove the faces near ``center``: ``(V', F', removed_faces)`` with ground-truth vertex ids
    kept in order, as the perforate stage does."""
    C = V[F].mean(1)
    removed = np.flatnonzero(np.linalg.norm(C - center, axis=1) < radius)
    keep = np.setdiff1d(np.arange(len(F)), removed)
    V2, F2, _ = topo.remove_unreferenced(V, F[keep])
    return V2, F2, removed


def test_distance_to_itself_is_zero_and_to_a_translated_copy_is_the_translation():
    V, F = icosphere(4)
    m = evaluate_repair(V, F, np.arange(10), V, V, F, **EV)
    assert m["hausdorff_max"] < 1e-9 and m["hausdorff_mean"] < 1e-9 and m["hole_gt_mean"] < 1e-9
    t = np.array([0.05, 0.0, 0.0])
    m = evaluate_repair(V, F, np.arange(10), V, V + t, F, **EV)
    diag = np.linalg.norm(np.ptp(V, 0))
    assert m["hausdorff_max"] * diag == pytest.approx(0.05, rel=0.03)


def test_coarse_fill_hole_error_is_positive_on_a_sphere_and_zero_on_a_plane():
    V, F = icosphere(4)
    Vp, Fp, removed = punch(V, F, np.array([0, 0, 1.0]), 0.35)
    r = repair_mesh(Vp, Fp, None, settings())
    m = evaluate_repair(V, F, removed, Vp, r.V, r.F, **EV)
    assert m["hole_gt_mean"] > 1e-5 and m["hole_new_mean"] > 1e-5       # fairing is not a sphere
    V, F = box()
    Vp, Fp, removed = punch(V, F, np.array([0, 0, 0.5]), 0.3)
    r = repair_mesh(Vp, Fp, None, settings())
    m = evaluate_repair(V, F, removed, Vp, r.V, r.F, **EV)
    assert m["hole_gt_mean"] < 1e-6 and m["hole_new_mean"] < 1e-6
    assert m["hole_normal_deg"] < 1e-3


def test_every_method_appears_in_the_tables_and_failures_are_counted(tmp_path):
    V, F = icosphere(3)
    Vp, Fp, removed = punch(V, F, np.array([0, 0, 1.0]), 0.3)
    kept = np.setdiff1d(np.arange(len(V)), np.unique(F[removed]))
    for name in ("a", "b"):
        save_ply(tmp_path / "sel" / "meshes" / f"{name}.ply", V, F)
        save_ply(tmp_path / "perf" / "meshes" / f"{name}.ply", Vp, Fp)
        write_json(tmp_path / "perf" / "holes" / f"{name}.json",
                   {"removed_faces": removed.tolist(),
                    "removed_vertices": np.setdiff1d(np.arange(len(V)), kept).tolist()})
    r = repair_mesh(Vp, Fp, None, settings())
    rows = []
    for m in ("liepa", "broken"):
        for name in ("a", "b"):
            ok = m == "liepa" or name == "a"
            if ok:
                save_ply(tmp_path / "rep" / m / f"{name}.ply", r.V, r.F)
            rows.append({"method": m, "name": name, "ok": ok, "seconds": 0.1,
                         "reason": "" if ok else "boom"})
    with open(tmp_path / "rep" / "runs.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["method", "name", "ok", "seconds", "reason"])
        w.writeheader()
        w.writerows(rows)
    s = evaluate_dataset(tmp_path / "perf", tmp_path / "sel", tmp_path / "rep",
                         tmp_path / "m.json", tmp_path / "rp", seed=0,
                         evaluate=dict(EV, table_models=1, figures=1))
    assert s["liepa"]["models"] == 2 and s["liepa"]["failures"] == 0
    assert s["broken"]["models"] == 1 and s["broken"]["failures"] == 1
    md = (tmp_path / "rp" / "hausdorff.md").read_text()
    assert "| liepa |" in md and "| broken |" in md and "fail" in md
    assert json.loads((tmp_path / "m.json").read_text())["liepa"]["hole_gt_mean_mean"] > 0
    assert (tmp_path / "rp" / "figures" / "a.png").stat().st_size > 1000
    assert (tmp_path / "rp" / "hausdorff_box.png").is_file()


def test_a_new_vertex_shot_out_of_the_surface_is_the_spike_the_hole_error_misses():
    """The hole error runs from the truth to the repair: one new vertex pushed out along its
    normal barely moves it, and the spike (new vertex to truth, in diagonals) is that offset."""
    from srcurvann.evaluate.metrics import hole_distance, new_vertex_spike

    V, F = icosphere(3)
    Vp, Fp, removed = punch(V, F, np.array([0, 0, 1.0]), 0.5)
    r = repair_mesh(Vp, Fp, None, settings())
    n = r.n_original
    assert len(r.V) > n + 3
    diag = float(np.linalg.norm(V.max(0) - V.min(0)))
    base = new_vertex_spike(V, F, r.V, n)
    assert 0 < base < 0.05                              # Liepa's flat fill of a sphere's cap
    Vs = r.V.copy()
    i = n + int(np.argmin(np.linalg.norm(r.V[n:] - [0, 0, 1.0], axis=1)))   # the fill's middle
    Vs[i] *= 1.0 + 0.5 / np.linalg.norm(Vs[i])          # 0.5 out along the sphere's normal
    spike = new_vertex_spike(V, F, Vs, n)
    assert abs(spike * diag - (np.linalg.norm(Vs[i]) - 1.0)) < 1e-2     # its offset (facets: 1e-2)
    e0 = hole_distance(V, F, removed, r.V, r.F)["mean"]
    e1 = hole_distance(V, F, removed, Vs, r.F)["mean"]
    assert spike > 5 * base and e1 < 1.5 * e0           # the hole error barely sees it
    assert new_vertex_spike(V, F, V, len(V)) == 0.0     # no new vertices


def test_learning_curve_judges_checkpoints_by_repair_quality_and_picks_one(tmp_path, capsys):
    """`srcurvann curve`: each checkpoint's median ratio to Liepa on perforated meshes, and the
    best one copied out; an untrained CurvUNet (zero head) is exactly the identity source (with
    the probe gate off: the gate's margin rejects a source no better than the identity)."""
    import json

    import torch

    from srcurvann.cli import main as cli_main
    from srcurvann.core.atomic import write_json
    from srcurvann.inpaint.nets import build
    from srcurvann.mesh.io import save_ply
    from test_repair import bumpy_sphere, perforated

    data = tmp_path / "val"
    for i in range(2):
        V, F = bumpy_sphere(subdiv=3, seed=i)
        p = perforated(V, F, seed=i)
        save_ply(data / "selected" / "meshes" / f"m{i}.ply", V, F)
        save_ply(data / "perforated" / "meshes" / f"m{i}.ply", p.V, p.F)
        write_json(data / "perforated" / "holes" / f"m{i}.json",
                   {"removed_vertices": p.removed_vertices.tolist(),
                    "removed_faces": p.removed_faces.tolist()})
    G, _, _, gkw = build("curvunet", {"ch": 4, "max_ch": 8, "levels": 2})
    snaps = tmp_path / "snapshots"
    snaps.mkdir()
    torch.save({"arch": "curvunet", "generator": gkw, "state_dict": G.state_dict()},
               snaps / "step-000001.pt")
    rc = cli_main(["curve", str(snaps), "--data", str(data), "--workers", "1", "--modes", "fine",
                   "--mode", "fine", "--json", str(tmp_path / "curve.json"),
                   "--pick", str(tmp_path / "best.pt"), "--set", "patches.image_size=48",
                   "--set", "repair.probe=0"])
    assert rc == 0, capsys.readouterr().err
    res = json.loads((tmp_path / "curve.json").read_text())
    assert res["names"] == ["m0", "m1"] and len(res["curve"]) == 1
    ident = res["per_mesh"]["m0"]["err"]["identity/fine"]
    assert res["per_mesh"]["m0"]["err"][f"curvunet@{snaps / 'step-000001.pt'}/fine"] == ident
    spikes = res["per_mesh"]["m0"]["spike"]
    assert 0 < spikes["liepa"] < 0.2 and spikes[f"curvunet@{snaps / 'step-000001.pt'}/fine"] == \
        spikes["identity/fine"]
    assert (tmp_path / "best.pt").read_bytes() == (snaps / "step-000001.pt").read_bytes()

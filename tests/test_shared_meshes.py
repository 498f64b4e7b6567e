"""The real meshes in ../shared/meshes (skipped when that folder is absent)."""
import csv

import numpy as np
import pytest

from srcurvann.core.config import load_params, to_kwargs
from srcurvann.core.seeding import rng_for
from srcurvann.dataset.perforate import perforate
from srcurvann.dataset.select import select_dataset
from srcurvann.mesh import topology as topo
from srcurvann.mesh.io import load_mesh
from conftest import REPO

pytestmark = [pytest.mark.shared, pytest.mark.slow]

EXPECTED_BAD = {
    "bad__beetle-holes": "open",
    "bad__camelhead-open": "open",
    "bad__face-open-boundary": "open",
    "bad__cube-soup": "non-manifold edges",
    "bad__lionstatue-winding": "inconsistent",  # winding repaired, then open
    "bad__suzanne-components": "several components",
    "bad__teapot-components": "several components",
    "real-holes__plane_holes": "open",
    "real-holes__tower_holes": "open",
}


@pytest.fixture(scope="module")
def selected(tmp_path_factory):
    from conftest import SHARED

    if not SHARED.is_dir():
        pytest.skip("../shared/meshes is absent")
    cfg = load_params(REPO / "params.yaml")
    out = tmp_path_factory.mktemp("sel")
    view = out / "view"                 # the collections these tests read, as links (not train-real)
    view.mkdir()
    for name in ("dev", "bad", "real-holes", "gso-layout"):
        (view / name).symlink_to(SHARED / name, target_is_directory=True)
    rows = select_dataset(view, out / "selected", out / "reports", select=to_kwargs(cfg.select),
                          split=to_kwargs(cfg.split), seed=0, workers=2)
    return out / "selected", {r["name"]: r for r in rows}


def test_every_dev_mesh_accepted(selected):
    _, rows = selected
    dev = {k: v for k, v in rows.items() if k.startswith("dev__")}
    assert len(dev) == 21
    assert all(r["accepted"] for r in dev.values()), {k: r["reason"] for k, r in dev.items() if not r["accepted"]}
    assert rows["dev__fertility"]["genus"] == 4 and rows["dev__3holes"]["genus"] == 3
    assert rows["dev__rocker-arm"]["genus"] == 1


def test_bad_meshes_rejected_with_reason(selected):
    _, rows = selected
    for name, reason in EXPECTED_BAD.items():
        assert not rows[name]["accepted"], name
        assert reason in rows[name]["reason"], (name, rows[name]["reason"])
    # binary OFF is read and is a valid closed mesh
    assert rows["bad__amo-binary"]["accepted"]


def test_gso_layout_models_accepted_without_seam_splits(selected):
    """Spot's textured OBJ is read as its file's ``v`` list (2,930 vertices), not split at its
    UV seams (trimesh's 3,225, which the cleaning used to weld back)."""
    out, rows = selected
    homer, spot = rows["gso-layout__Homer_Figure"], rows["gso-layout__Spot_Cow_Figurine"]
    assert homer["accepted"] and spot["accepted"]
    assert "welded" not in spot["notes"] and int(spot["V"]) == 2930
    V, F = load_mesh(out / "meshes" / "gso-layout__Spot_Cow_Figurine.ply")
    rep = topo.topology_report(F, len(V))
    assert rep.components == 1 and rep.closed_manifold


def test_manifest_written(selected):
    out, rows = selected
    text = list(csv.DictReader(open(out / "manifest.csv")))
    assert len(text) == len(rows)


@pytest.mark.parametrize("name", ["dev__bunny", "dev__fertility", "dev__fandisk", "dev__camel_b"])
def test_perforating_real_meshes(selected, name):
    out, _ = selected
    V, F = load_mesh(out / "meshes" / f"{name}.ply")
    p = perforate(V, F, rng=rng_for(0, "perforate", name), n_holes=5, min_fraction=0.02,
                  max_fraction=0.1, max_retries=10)
    rep = topo.topology_report(p.F, len(p.V))
    assert rep.components == 1 and rep.nonmanifold_vertices == 0
    assert len(topo.boundary_loops(p.F)) == sum(len(h["loops"]) for h in p.holes)
    assert p.fraction < 0.1 and np.array_equal(p.V, V[p.kept])


@pytest.mark.parametrize("name", ["dev__3holes", "dev__camel_b", "dev__spot", "dev__fertility"])
def test_the_local_coarse_fill_is_cgals_whole_mesh_fill(selected, name):
    """Each hole filled on its own neighbourhood gives what CGAL's
    ``triangulate_refine_and_fair_hole`` gives on the whole mesh: the same new vertices, the
    same faces, and so the same error against the truth (benchmarks/coarse_fill.py measures
    every dev mesh)."""
    from srcurvann.evaluate.metrics import hole_distance
    from srcurvann.roi.fill import liepa_fill, whole_mesh_fill

    out, _ = selected
    V, F = load_mesh(out / "meshes" / f"{name}.ply")
    p = perforate(V, F, rng=rng_for(0, "perforate", name), n_holes=5, min_fraction=0.02,
                  max_fraction=0.1, max_retries=10)
    local = liepa_fill(p.V, p.F)
    Vw, Fw = whole_mesh_fill(p.V, p.F)
    assert len(local.V) == len(Vw) and len(local.F) == len(Fw)
    e_local = hole_distance(V, F, p.removed_faces, local.V, local.F)["mean"]
    e_whole = hole_distance(V, F, p.removed_faces, Vw, Fw)["mean"]
    assert abs(e_local / e_whole - 1) < 0.01, (e_local, e_whole)

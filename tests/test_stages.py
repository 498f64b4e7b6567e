import csv
import json

import numpy as np

from srcurvann.cli import main as cli_main
from srcurvann.mesh import topology as topo
from srcurvann.mesh.io import load_mesh
from stages import augment, generate, patches, perforate, roi_pairs, select
from conftest import tree_digest
from srcurvann.dataset.patches import read_index


def run_pipeline(root, params, *overrides, synthetic=None, pairs=True):
    """Every data stage into ``root``; with ``synthetic`` (a generated folder), select from a
    copy of it instead of generating; ``pairs=False`` stops before ``roi_pairs``."""
    import shutil

    p = ["--params", str(params), *overrides]
    if synthetic is None:
        assert generate.main(["--out", str(root / "synthetic"), *p]) == 0
    else:
        shutil.copytree(synthetic, root / "synthetic")
    assert select.main(["--src", str(root / "synthetic"), "--out", str(root / "selected"),
                        "--reports", str(root / "reports"), *p]) == 0
    assert perforate.main(["--src", str(root / "selected"), "--out", str(root / "perforated"), *p]) == 0
    assert patches.main(["--src", str(root / "selected"), "--out", str(root / "patches"),
                         "--reports", str(root / "reports"), *p]) == 0
    assert augment.main(["--src", str(root / "patches"), "--out", str(root / "shards"), *p]) == 0
    if pairs:
        assert roi_pairs.main(["--src", str(root / "selected"), "--out", str(root / "roi_pairs"),
                               *p, "roi_pairs.perforations=1"]) == 0


def test_tiny_pipeline_outputs_and_byte_identical_rerun(tmp_path, tiny_params):
    run_pipeline(tmp_path / "a", tiny_params)
    a = tmp_path / "a"
    rows = list(csv.DictReader(open(a / "selected" / "manifest.csv")))
    assert len(rows) == 3 and all(r["accepted"] == "True" for r in rows)
    assert {r["split"] for r in rows} <= {"train", "val", "test"}
    test_models = [r["name"] for r in rows if r["split"] == "test"]
    assert len(test_models) == 1
    assert sorted(p.stem for p in (a / "perforated" / "meshes").glob("*.ply")) == test_models
    for r in rows:
        V, F = load_mesh(a / "selected" / "meshes" / f"{r['name']}.ply")
        assert np.linalg.norm(V.max(0) - V.min(0)) == np.float64(1.0) or abs(
            np.linalg.norm(V.max(0) - V.min(0)) - 1) < 1e-12
        assert int(r["F"]) == len(F)
    name = test_models[0]
    Vp, Fp = load_mesh(a / "perforated" / "meshes" / f"{name}.ply")
    rec = json.loads((a / "perforated" / "holes" / f"{name}.json").read_text())
    assert len(topo.boundary_loops(Fp)) == sum(len(h["loops"]) for h in rec["holes"])
    assert (a / "reports" / "polygons.png").stat().st_size > 1000
    # no staging leftovers
    assert not list(a.glob(".*"))
    run_pipeline(tmp_path / "b", tiny_params)
    idx = read_index(a / "patches" / "index.parquet")
    assert set(idx["model"]) == {r["name"] for r in rows}
    assert set(idx.groupby("model")["split"].nunique()) == {1}
    for key in idx["key"]:
        for sub in ("curv", "mask", "valid"):
            assert (a / "patches" / sub / f"{key}.png").is_file()
    assert (a / "reports" / "contact.png").stat().st_size > 1000
    stats = json.loads((a / "shards" / "stats.json").read_text())
    assert sum(s["patches"] for s in stats["splits"].values()) == len(idx)
    pairs = json.loads((a / "roi_pairs" / "stats.json").read_text())
    train_models = {r["name"] for r in rows if r["split"] in ("train", "val")}
    assert {m for s in pairs["splits"].values() for m in s["model_names"]} <= train_models
    for sub in ("synthetic", "selected", "perforated", "patches", "shards", "roi_pairs", "reports"):
        assert tree_digest(a / sub) == tree_digest(tmp_path / "b" / sub), sub


def test_overrides_and_config_errors(tmp_path, tiny_params, capsys):
    rc = generate.main(["--out", str(tmp_path / "s"), "--params", str(tiny_params),
                        "data.synthetic.n=1"])
    assert rc == 0 and len(list((tmp_path / "s").glob("*.ply"))) == 1
    rc = generate.main(["--out", str(tmp_path / "t"), "--params", str(tiny_params),
                        "data.synthetic.n=lots"])
    assert rc == 2 and "data.synthetic.n" in capsys.readouterr().err
    assert not (tmp_path / "t").exists()


def test_every_stage_run_records_its_wall_time(tmp_path, tiny_params, capsys, monkeypatch):
    import time

    monkeypatch.setenv("SRCURVANN_TIMINGS", str(tmp_path / "timings"))
    t0 = time.time()
    assert generate.main(["--out", str(tmp_path / "s"), "--params", str(tiny_params),
                          "data.synthetic.n=1"]) == 0
    rec = json.loads((tmp_path / "timings" / "stage-generate.json").read_text())
    assert rec["stage"] == "generate" and rec["rc"] == 0
    assert 0 < rec["seconds"] <= time.time() - t0 + 1e-3 and rec["started"] >= t0 - 1e-3
    # a failed stage is recorded with its exit code
    (tmp_path / "empty").mkdir()
    assert select.main(["--src", str(tmp_path / "empty"), "--out", str(tmp_path / "sel"),
                        "--reports", str(tmp_path / "rep"),
                        "--params", str(tiny_params)]) != 0
    capsys.readouterr()
    assert cli_main(["times", "--since", str(t0), "--total", "12.5"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[1].split()[0] == "generate" and out[2].split()[0] == "select"
    assert out[2].split()[-1] != "0" and out[-1].split()[-2] == "12.5"
    assert cli_main(["times", "--since", str(time.time() + 60)]) == 0
    assert capsys.readouterr().out.strip() == "no stage ran"


def test_select_keeps_going_over_bad_files(tmp_path, tiny_params):
    src = tmp_path / "src"
    src.mkdir()
    generate.main(["--out", str(src / "good"), "--params", str(tiny_params), "data.synthetic.n=1"])
    (src / "empty.obj").write_bytes(b"")
    (src / "junk.ply").write_bytes(b"ply\nformat nonsense\n")
    (src / "open.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    rc = select.main(["--src", str(src), "--out", str(tmp_path / "sel"), "--reports",
                      str(tmp_path / "rep"), "--params", str(tiny_params)])
    assert rc == 0
    rows = {r["name"]: r for r in csv.DictReader(open(tmp_path / "sel" / "manifest.csv"))}
    assert rows["good__synth-0000"]["accepted"] == "True"
    assert "empty file" in rows["empty"]["reason"]
    assert rows["junk"]["reason"].startswith("unreadable")
    assert "open" in rows["open"]["reason"]


def test_cli_check(tmp_path, tiny_params, capsys):
    (tmp_path / "open.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert cli_main(["check", str(tmp_path / "open.obj"), "--params", str(tiny_params)]) == 1
    assert "rejected: open" in capsys.readouterr().out


def test_polygon_histogram_uses_the_papers_inclusive_bins(tmp_path):
    from srcurvann.dataset.select import polygon_histogram

    polygon_histogram([4000, 4001, 8000, 8001, 40001, 2_000_000], tmp_path / "h.png", tmp_path / "h.csv")
    rows = dict(line.split(",") for line in (tmp_path / "h.csv").read_text().splitlines()[1:])
    assert rows["0-4000"] == "1" and rows["4001-8000"] == "2" and rows["8001-12000"] == "1"
    assert rows["40001-2000000"] == "2"

"""The Python API (`srcurvann.repair`), batch repairs of files and folders, and the wheel: an
installed package repairs from any folder with its bundled defaults."""
import csv
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest
import trimesh

import srcurvann
from srcurvann.cli import main as cli_main
from srcurvann.mesh import topology as topo
from srcurvann.mesh.io import load_mesh, save_mesh
from conftest import REPO
from test_attributes import colored_perforated
from test_repair import bumpy_sphere, perforated


def test_repair_a_trimesh_keeps_its_kind_its_originals_and_colors():
    p, attrs = colored_perforated()
    mesh = trimesh.Trimesh(p.V, p.F, vertex_colors=attrs["color"], process=False)
    mesh.vertex_attributes["quality"] = attrs["quality"]
    out, report = srcurvann.repair(mesh, inpainter="identity")
    assert isinstance(out, trimesh.Trimesh) and out.is_watertight
    n = len(p.V)
    assert np.array_equal(out.vertices[:n], p.V)
    assert np.array_equal(out.visual.vertex_colors[:n], attrs["color"])
    assert np.array_equal(out.vertex_attributes["quality"][:n], attrs["quality"])
    assert len(report.holes) == 3 and report.count("deformed") == 3
    assert report.new_vertices == len(out.vertices) - n and report.source == "identity"


def test_repair_arrays_with_options_and_a_report_per_hole():
    V, F = bumpy_sphere()
    p = perforated(V, F)
    loops = topo.boundary_loops(p.F)
    limit = len(loops[-1])                               # the smallest hole's size
    big = [len(lp) for lp in loops if len(lp) > limit]
    assert big
    (V2, F2), report = srcurvann.repair((p.V, p.F), max_hole_edges=limit)
    assert isinstance(V2, np.ndarray) and np.array_equal(V2[: len(p.V)], p.V)
    skipped = [h for h in report.holes if h["status"] == "skipped"]
    assert [h["edges"] for h in skipped] == big
    assert all(f"max_hole_edges={limit}" in h["reason"] for h in skipped)
    assert report.filled == len(loops) - len(big)
    assert [len(lp) for lp in topo.boundary_loops(F2)] == big
    with pytest.raises(TypeError, match="unknown option"):
        srcurvann.repair((p.V, p.F), max_edges=3)
    # the probe gate is off by default (the prior's cross-validation); probe=3 runs and reports it
    assert report.probe is None
    (V3, _), on = srcurvann.repair((p.V, p.F), max_hole_edges=limit, probe=3)
    assert on.probe is not None and on.probe["probes"] > 0 and np.array_equal(V3[: len(p.V)], p.V)
    assert on.probe["gain"] in (None, 0.0, 1.0)


def test_defaults_come_from_the_package_not_the_working_directory(tmp_path, monkeypatch):
    V, F = bumpy_sphere(subdiv=3)
    p = perforated(V, F)
    (tmp_path / "params.yaml").write_text("repair: [this is not the params you want\n")
    monkeypatch.chdir(tmp_path)
    (V2, F2), report = srcurvann.repair((p.V, p.F), inpainter="identity")
    assert topo.topology_report(F2, len(V2)).boundary_edges == 0


def _write_inputs(root):
    V, F = bumpy_sphere(subdiv=3)
    p = perforated(V, F)
    (root / "sub").mkdir(parents=True)
    save_mesh(root / "a.ply", p.V, p.F)
    save_mesh(root / "sub" / "b.obj", p.V * 2.0, p.F)
    (root / "bad.off").write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")      # truncated
    return p


@pytest.mark.parametrize("workers", [1, 2])
def test_a_folder_repairs_through_the_executor_with_a_summary(tmp_path, capsys, workers):
    p = _write_inputs(tmp_path / "in")
    out = tmp_path / "out"
    rc = cli_main(["repair", str(tmp_path / "in"), "-o", str(out), "--inpainter", "identity",
                   "--set", f"run.workers={workers}", "--models", str(tmp_path / "none")])
    err = capsys.readouterr().err
    assert rc == 1, err                                         # one file failed
    rows = {r["file"]: r for r in csv.DictReader(open(out / "summary.csv"))}
    assert len(rows) == 3
    bad = rows[str(tmp_path / "in" / "bad.off")]
    assert bad["status"] == "failed" and "truncated" in bad["reason"]
    good = rows[str(tmp_path / "in" / "sub" / "b.obj")]
    assert good["status"] == "ok" and good["holes_found"] == "3" and good["holes_filled"] == "3"
    assert int(good["new_vertices"]) > 0 and good["output"] == str(out / "sub" / "b.obj")
    V2, F2 = load_mesh(out / "sub" / "b.obj")
    assert np.array_equal(V2[: len(p.V)], p.V * 2.0)
    assert topo.topology_report(F2, len(V2)).boundary_edges == 0
    assert (out / "a.ply").is_file() and not (out / "bad.off").exists()


def test_several_files_into_a_folder_in_another_format(tmp_path, capsys):
    _write_inputs(tmp_path / "in")
    files = [str(tmp_path / "in" / "a.ply"), str(tmp_path / "in" / "sub" / "b.obj")]
    rc = cli_main(["repair", *files, "-o", str(tmp_path / "out"), "--format", "off",
                   "--inpainter", "identity", "--models", str(tmp_path / "none")])
    assert rc == 0, capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["a.off", "b.off",
                                                                     "summary.csv"]
    assert cli_main(["repair", *files, "-o", str(tmp_path / "x.ply")]) == 2   # a file for many


@pytest.mark.slow
def test_an_installed_wheel_repairs_from_any_folder(tmp_path):
    """Build the wheel, install it into a target folder, and run its console script from an
    empty folder holding a broken params.yaml: the bundled defaults are used."""
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(REPO), "--no-deps",
                    "--no-build-isolation", "-q", "-w", str(wheels)], check=True, cwd=tmp_path)
    whl = next(wheels.glob("srcurvann-*.whl"))
    names = zipfile.ZipFile(whl).namelist()
    assert "srcurvann/params.yaml" in names and "srcurvann/models/curvunet.pt" in names
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target",
                    str(target), str(whl)], check=True)
    work = tmp_path / "elsewhere"
    work.mkdir()
    (work / "params.yaml").write_text("not: [valid\n")
    V, F = bumpy_sphere(subdiv=3)
    p = perforated(V, F)
    save_mesh(work / "scan.ply", p.V, p.F)
    env = dict(os.environ, PYTHONPATH=str(target))
    exe = [str(target / "bin" / "srcurvann")]
    where = subprocess.run([sys.executable, "-c", "import srcurvann; print(srcurvann.__file__)"],
                           env=env, cwd=work, capture_output=True, text=True, check=True)
    assert where.stdout.strip().startswith(str(target))
    r = subprocess.run(exe + ["repair", "scan.ply", "-o", "fixed.ply"], env=env, cwd=work,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert str(target) in r.stderr                              # the shipped prior, installed
    V2, F2 = load_mesh(work / "fixed.ply")
    assert np.array_equal(V2[: len(p.V)], p.V)
    assert topo.topology_report(F2, len(V2)).boundary_edges == 0
    for cmd in (["holes", "scan.ply"], ["check", "fixed.ply"]):
        r = subprocess.run(exe + cmd, env=env, cwd=work, capture_output=True, text=True)
        assert r.returncode == 0 and "scan.ply: 3 holes" in r.stdout or "fixed.ply: ok" in r.stdout, \
            (cmd, r.stdout, r.stderr)


def test_the_readme_python_example_runs(tmp_path, monkeypatch, capsys):
    text = (REPO / "README.md").read_text()
    block = text.split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(tmp_path)
    exec(compile(block.replace("/tmp/repaired.ply", str(tmp_path / "repaired.ply")), "README",
                 "exec"), {})
    out = capsys.readouterr().out
    assert "1 holes filled, 0 left open, watertight: True" in out
    assert (tmp_path / "repaired.ply").is_file()

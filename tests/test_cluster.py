"""`srcurvann repair` through a real Dask cluster on loopback: a `dask scheduler` and a `dask
worker` with two processes, started as subprocesses in folders of their own (as they stand on a
cluster node), so no worker shares the client's working directory.

Marked ``cluster`` (`make test-cluster`); each test stops its processes and is bounded in time."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import icosphere, torus
from srcurvann.mesh.io import save_ply

pytestmark = [pytest.mark.cluster, pytest.mark.slow]

BIN = Path(sys.executable).parent
TIMEOUT = 240


def _holed(V, F, k: int, seed: int):
    """``(V, F)`` with ``k`` small patches of faces removed (unreferenced vertices dropped)."""
    rng = np.random.default_rng(seed)
    c = V[rng.choice(len(V), k, replace=False)]
    d = np.min(np.linalg.norm(V[F].mean(1)[:, None] - c[None], axis=2), axis=1)
    keep = F[d > 0.25 * np.ptp(V, 0).max() / 6]
    used = np.unique(keep)
    remap = np.full(len(V), -1)
    remap[used] = np.arange(len(used))
    return V[used], remap[keep]


def _meshes(folder: Path, n: int) -> None:
    folder.mkdir(parents=True)
    for i in range(n):
        V, F = icosphere(3) if i % 2 == 0 else torus(n_major=40, n_minor=16)
        save_ply(folder / f"m{i}.ply", *_holed(V * (1 + 0.1 * i), F, 2, i))


def _env():
    env = dict(os.environ, PYTHONUNBUFFERED="1", OMP_NUM_THREADS="1")
    env.pop("PYTHONPATH", None)
    return env


@pytest.fixture
def cluster(tmp_path):
    """``(address, worker folder, processes)`` of a scheduler and one worker of 2 processes."""
    sched_dir, node = tmp_path / "sched", tmp_path / "node"
    sched_dir.mkdir()
    node.mkdir()
    info = sched_dir / "scheduler.json"
    procs = [subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port",
                               "0", "--no-dashboard", "--scheduler-file", str(info)],
                              cwd=sched_dir, env=_env(), stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)]
    try:
        t0 = time.time()
        while not info.exists() and time.time() - t0 < 60:
            time.sleep(0.2)
        assert info.exists(), "the scheduler did not start"
        addr = json.loads(info.read_text())["address"]
        procs.append(subprocess.Popen(
            [str(BIN / "dask"), "worker", addr, "--nworkers", "2", "--nthreads", "1",
             "--no-dashboard", "--local-directory", str(tmp_path / "scratch")],
            cwd=node, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True))
        from distributed import Client

        with Client(addr, timeout=30) as c:
            c.wait_for_workers(2, timeout=90)
        yield addr, node, procs
    finally:
        for p in procs:
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        for p in procs:
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)


def _repair(cwd, *args, timeout=TIMEOUT):
    return subprocess.run([str(BIN / "srcurvann"), "repair", *map(str, args)], cwd=cwd,
                          env=_env(), capture_output=True, text=True, timeout=timeout)


def _tree(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*.ply"))}


def test_the_client_owns_the_files_relative_or_absolute_and_the_bytes_are_the_local_pools(
        cluster, tmp_path):
    addr, node, _ = cluster
    job = tmp_path / "job"
    _meshes(job / "in", 3)
    local = _repair(job, "in", "-o", "local")
    assert local.returncode == 0, local.stderr
    rel = _repair(job, "in", "-o", "out_rel", "--set", f"run.scheduler={addr}")
    assert rel.returncode == 0, rel.stderr
    assert "3 of 3 meshes repaired into out_rel" in rel.stderr
    absolute = _repair(tmp_path, job / "in", "-o", tmp_path / "out_abs", "--set",
                       f"run.scheduler={addr}")
    assert absolute.returncode == 0, absolute.stderr
    want = _tree(job / "local")
    assert len(want) == 3
    assert _tree(job / "out_rel") == want and _tree(tmp_path / "out_abs") == want
    assert not list(node.rglob("*.ply")) and not list(node.rglob("summary.csv"))
    # the workers may write themselves where they see the client's files (run.shared_fs)
    shared = _repair(job, "in", "-o", "out_shared", "--set", f"run.scheduler={addr}", "--set",
                     "run.shared_fs=true")
    assert shared.returncode == 0, shared.stderr
    assert _tree(job / "out_shared") == want and not list(node.rglob("*.ply"))


def test_a_worker_killed_mid_run_loses_no_mesh(cluster, tmp_path):
    from distributed import Client

    addr, node, _ = cluster
    job = tmp_path / "job"
    _meshes(job / "in", 8)
    run = subprocess.Popen([str(BIN / "srcurvann"), "repair", "in", "-o", "out", "--set",
                            f"run.scheduler={addr}"], cwd=job, env=_env(),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        with Client(addr, timeout=30) as c:
            t0 = time.time()
            while not c.processing() or not any(c.processing().values()):
                assert time.time() - t0 < 120, "no task started"
                time.sleep(0.1)
            busy = next(w for w, tasks in c.processing().items() if tasks)
            os.kill(c.run(os.getpid, workers=[busy])[busy], signal.SIGKILL)
        _, err = run.communicate(timeout=TIMEOUT)
    finally:
        run.kill()
    assert run.returncode == 0, err
    assert "8 of 8 meshes repaired into out" in err
    out = _tree(job / "out")
    assert len(out) == 8 and not list(job.glob("out/.*"))        # nothing half-written
    local = _repair(job, "in", "-o", "local")
    assert local.returncode == 0 and _tree(job / "local") == out


def test_an_unreachable_scheduler_is_one_line_and_exit_2_within_seconds(tmp_path):
    _meshes(tmp_path / "in", 1)
    t0 = time.time()
    r = _repair(tmp_path, "in", "-o", "out", "--set", "run.scheduler=tcp://127.0.0.1:9",
                timeout=120)
    assert r.returncode == 2, r.stderr
    assert time.time() - t0 < 60
    lines = [ln for ln in r.stderr.splitlines() if "no Dask scheduler answers" in ln]
    assert len(lines) == 1 and "tcp://127.0.0.1:9" in lines[0]


def test_a_stage_map_gets_absolute_paths_and_a_path_a_worker_cannot_see_names_it(
        cluster, tmp_path, monkeypatch):
    from srcurvann.core.executor import map_items
    from srcurvann.mesh.io import load_mesh

    addr, node, _ = cluster
    _meshes(tmp_path / "job" / "in", 1)
    monkeypatch.chdir(tmp_path / "job")
    good, bad = map_items(load_mesh, [Path("in/m0.ply"), Path("in/gone.ply")],
                          scheduler=addr, workers=2)
    assert good.ok and len(good.value[1]) > 0             # a relative path, read by a worker
    assert not bad.ok and "cannot see" in bad.error and str(tmp_path / "job" / "in/gone.ply") \
        in bad.error and "worker tcp://127.0.0.1:" in bad.error

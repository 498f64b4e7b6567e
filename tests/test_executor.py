import os

import pytest

from srcurvann.core.executor import map_items, report_failures


def square_or_fail(x, *, offset=0):
    if x == 3:
        raise ValueError("three is not allowed")
    if x == 5:
        os._exit(1)  # a worker killed by native code
    return x * x + offset


@pytest.mark.parametrize("workers", [1, 2])
def test_order_kwargs_and_failures(workers):
    items = [0, 1, 2, 3, 4] if workers == 1 else [0, 1, 2, 3, 4, 5, 6]
    res = map_items(square_or_fail, items, names=[f"m{i}" for i in items], workers=workers,
                    offset=1, desc="test")
    assert [r.name for r in res] == [f"m{i}" for i in items]
    ok = {r.name: r.value for r in res if r.ok}
    assert ok["m0"] == 1 and ok["m4"] == 17
    bad = {r.name: r.error for r in res if not r.ok}
    assert "three is not allowed" in bad["m3"] and bad["m3"].startswith("ValueError")
    if workers == 2:
        assert "died" in bad["m5"] and ok["m6"] == 37  # only the crashing item is lost
        assert set(bad) == {"m3", "m5"}


def test_report_failures_names_items(capsys):
    res = map_items(square_or_fail, [2, 3], names=["two", "three"])
    assert report_failures(res, "stage") == 1
    err = capsys.readouterr().err
    assert "three: ValueError: three is not allowed" in err


@pytest.mark.slow
def test_dask_local_cluster_matches_local():
    items = [0, 1, 2, 3, 4]
    local = map_items(square_or_fail, items, workers=2)
    dask = map_items(square_or_fail, items, workers=2, scheduler="local")
    assert [(r.ok, r.value) for r in local] == [(r.ok, r.value) for r in dask]
    assert "three" in dask[3].error


def torch_threads(_):
    import torch

    return os.environ.get("OMP_NUM_THREADS"), torch.get_num_threads()


def test_local_workers_share_the_cores_instead_of_oversubscribing(monkeypatch):
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 4)        # the parent decides the share
    res = map_items(torch_threads, [0, 1], workers=2)
    assert all(r.ok and r.value == ("2", 2) for r in res), res
    monkeypatch.setenv("OMP_NUM_THREADS", "1")             # the user's setting wins
    res = map_items(torch_threads, [0, 1], workers=2)
    assert all(r.ok and r.value == ("1", 1) for r in res), res


def tensors(x, *, n=8):
    import torch

    return [torch.full((4,), float(x)) + i for i in range(n)]


def test_results_holding_tensors_do_not_exhaust_the_parents_file_descriptors():
    """torch ships a tensor through multiprocessing as a shared-memory file descriptor that the
    receiver keeps open while the tensor lives. Collected results that hold thousands of tensors
    then exhaust the parent's descriptors, and every later result, and every retry in a fresh
    pool, failed as a 'worker process died'. Results travel as plain pickled bytes instead."""
    import resource

    import torch

    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    resource.setrlimit(resource.RLIMIT_NOFILE, (min(256, hard), hard))
    try:
        res = map_items(tensors, list(range(60)), workers=2, n=8)   # 480 tensors > 256
    finally:
        resource.setrlimit(resource.RLIMIT_NOFILE, (soft, hard))
    assert all(r.ok for r in res), [r.error for r in res if not r.ok][:3]
    for x, r in enumerate(res):
        assert len(r.value) == 8 and all(torch.equal(t, torch.full((4,), float(x)) + i)
                                         for i, t in enumerate(r.value))

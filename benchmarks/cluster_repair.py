"""`srcurvann repair` on a folder through a Dask scheduler and two workers on loopback, against
the local process pool: seconds of each and whether the outputs are the same bytes.

    python benchmarks/cluster_repair.py --data /tmp/dev/perforated/meshes [--workers 2]

The scheduler and the workers start in temporary folders of their own, as on a cluster node;
the client runs from the folder above ``--data`` with relative paths. Both runs use the same
number of processes (``--workers``), one thread each.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BIN = Path(sys.executable).parent


def start_cluster(root: Path, workers: int):
    """``(address, [processes])``: a scheduler and one ``dask worker`` of ``workers`` processes,
    each in a folder of its own under ``root``."""
    (root / "sched").mkdir()
    (root / "node").mkdir()
    info = root / "sched" / "scheduler.json"
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    procs = [subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port",
                               "0", "--no-dashboard", "--scheduler-file", str(info)],
                              cwd=root / "sched", **quiet)]
    while not info.exists():
        time.sleep(0.2)
    addr = json.loads(info.read_text())["address"]
    procs.append(subprocess.Popen([str(BIN / "dask"), "worker", addr, "--nworkers", str(workers),
                                   "--nthreads", "1", "--no-dashboard"], cwd=root / "node",
                                  **quiet))
    from distributed import Client

    with Client(addr, timeout=30) as c:
        c.wait_for_workers(workers, timeout=120)
    return addr, procs


def timed_repair(cwd: Path, *args) -> tuple:
    """``(seconds, peak MB)`` of one ``srcurvann repair`` (the peak: the command's process or
    the largest process it waited for, a local pool's worker among them)."""
    t0 = time.perf_counter()
    p = subprocess.Popen([str(BIN / "srcurvann"), "repair", *map(str, args)], cwd=cwd,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    err = p.stderr.read()
    _, status, usage = os.wait4(p.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"srcurvann repair {' '.join(map(str, args))}: rc {status}\n{err[-2000:]}")
    return time.perf_counter() - t0, usage.ru_maxrss / 1024


def worker_peak_mb(addr) -> float:
    """The largest peak resident memory of the cluster's worker processes, in MB."""
    import resource

    from distributed import Client

    with Client(addr, timeout=30) as c:
        peaks = c.run(lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
    return max(peaks.values()) / 1024


def tree(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.name != "summary.csv"}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="a folder of meshes")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    data = args.data.resolve()
    os.environ["OMP_NUM_THREADS"] = "1"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        addr, procs = start_cluster(tmp, args.workers)
        try:
            out = tmp / "client"
            out.mkdir()
            (out / "in").symlink_to(data)
            local, local_mb = timed_repair(out, "in", "-o", "local", "--set",
                                           f"run.workers={args.workers}")
            dask, client_mb = timed_repair(out, "in", "-o", "dask", "--set",
                                           f"run.scheduler={addr}")
            workers_mb = worker_peak_mb(addr)
            a, b = tree(out / "local"), tree(out / "dask")
            sums = [(out / d / "summary.csv").read_text().splitlines() for d in ("local", "dask")]
            left = [p for p in (tmp / "node").rglob("*") if p.suffix in (".ply", ".obj")]
        finally:
            for p in procs:
                os.killpg(p.pid, signal.SIGTERM)
    print(f"{len(a)} meshes from {data}, {args.workers} processes each way")
    print("| executor | seconds | ratio | peak MB |\n|---|---|---|---|")
    print(f"| local pool | {local:.1f} | 1.00 | {local_mb:.0f} (largest process) |")
    print(f"| Dask, {args.workers} workers on loopback (client-owned files) | {dask:.1f} | "
          f"{dask / local:.2f} | client {client_mb:.0f}, largest worker {workers_mb:.0f} |")
    print(f"identical bytes: {a == b} ({sum(a[k] == b.get(k) for k in a)} of {len(a)}); "
          f"files left in the workers' folder: {len(left)}")
    for k in sorted(k for k in a if a[k] != b.get(k)):
        rows = [next((r for r in rs if Path(k).stem in r), "") for rs in sums]
        print(f"  differs: {k}\n    local: {rows[0]}\n    dask:  {rows[1]}")


if __name__ == "__main__":
    main()

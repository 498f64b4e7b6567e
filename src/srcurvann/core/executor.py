"""One way to map per-mesh work over a list: local processes, or a Dask cluster.

``run.workers`` and ``run.scheduler`` choose the machine; no stage lists ``run`` as a DVC param,
so moving to another machine re-runs nothing. Results come back in input order whatever the
completion order, so outputs do not depend on the executor. A failing item is recorded with its
name and reason and never stops the others; a worker process that dies (a segfault inside a
native library) costs only the items it held, which are retried one at a time in a fresh pool.
Results travel back as plain pickled bytes (:func:`_call_packed`), so a long map whose results
hold tensors cannot run the parent out of file descriptors.
Each local worker gets ``cpu_count // workers`` OpenMP/BLAS threads (unless the environment sets
them): several processes whose libraries each start a thread per core oversubscribe the machine,
and spinning OpenMP teams then run many times slower than one thread each.
"""
from __future__ import annotations

import logging
import multiprocessing as mp
import os
import pickle
import sys
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any, Callable, Optional, Sequence

from tqdm import tqdm


@dataclass
class ItemResult:
    """The outcome of one item: ``value`` when ``ok``, else ``error`` says why."""

    name: str
    ok: bool
    value: Any = None
    error: Optional[str] = None


def _call(fn, item, kwargs):
    try:
        return True, fn(item, **kwargs)
    except Exception as exc:  # every failure becomes a recorded reason
        msg = str(exc).strip() or type(exc).__name__
        tail = traceback.extract_tb(exc.__traceback__)[-1:]
        where = f" ({tail[0].name}:{tail[0].lineno})" if tail and not str(exc).strip() else ""
        return False, f"{type(exc).__name__}: {msg}{where}"


def _call_packed(fn, item, kwargs):
    """``_call`` in a worker, its value sent back as plain pickled bytes. Multiprocessing pickles
    results with the reducers libraries register: torch sends each tensor as a shared-memory file
    descriptor that the parent holds open while the tensor lives, so results with thousands of
    tensors exhausted the parent's descriptors, and every later result (and every retry) then
    failed as a dead worker. Plain pickle copies the bytes and holds nothing."""
    ok, value = _call(fn, item, kwargs)
    if ok:
        try:
            return ok, pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:
            return False, f"result cannot be sent back: {type(exc).__name__}: {exc}"
    return ok, value


def _unpack(result):
    ok, value = result
    return (ok, pickle.loads(value)) if ok else (ok, value)


def _bar(total, desc):
    return tqdm(total=total, desc=desc, unit="item", file=sys.stderr, mininterval=1.0,
                dynamic_ncols=True, leave=True)


def _run_inline(fn, items, kwargs, bar):
    out = []
    for item in items:
        out.append(_call(fn, item, kwargs))
        bar.update()
    return out


_THREAD_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")


def _init_worker(threads: int):
    """Runs first in each spawned worker, normally before torch or numpy are imported there
    (they read the variables at import); a torch already imported is told directly."""
    user = next((os.environ[v] for v in _THREAD_VARS if os.environ.get(v, "").isdigit()), None)
    threads = int(user) if user else threads          # a count the user set applies to all
    for var in _THREAD_VARS:
        os.environ.setdefault(var, str(threads))
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(threads)


def _pool(workers, ctx):
    threads = max(1, (os.cpu_count() or 1) // workers)
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                               initargs=(threads,))


def _run_pool(fn, items, kwargs, workers, bar):
    out: list = [None] * len(items)
    ctx = mp.get_context("spawn")
    died = []
    with _pool(min(workers, len(items)), ctx) as pool:
        futures = {pool.submit(_call_packed, fn, item, kwargs): i
                   for i, item in enumerate(items)}
        for fut in as_completed(futures):
            try:
                out[futures[fut]] = _unpack(fut.result())
                bar.update()
            except BrokenProcessPool:
                died.append(futures[fut])
    for i in sorted(died):  # one at a time, so only the item that kills its worker is lost
        out[i] = _isolated(fn, items[i], kwargs, ctx)
        bar.update()
    return out


def _isolated(fn, item, kwargs, ctx):
    with _pool(1, ctx) as pool:
        try:
            return _unpack(pool.submit(_call_packed, fn, item, kwargs).result())
        except BrokenProcessPool:
            return False, "worker process died (crash in native code?)"


def _run_dask(fn, items, kwargs, workers, scheduler, bar):
    from distributed import Client, LocalCluster
    from distributed import as_completed as dask_completed

    cluster = None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        futures = [client.submit(_call, fn, item, kwargs, pure=False) for item in items]
        index = {f.key: i for i, f in enumerate(futures)}
        out: list = [None] * len(items)
        for fut in dask_completed(futures):
            i = index[fut.key]
            try:
                out[i] = fut.result()
            except Exception as exc:  # a worker lost or killed
                out[i] = (False, f"dask worker failed: {type(exc).__name__}: {exc}")
            bar.update()
        return out
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def map_items(fn: Callable, items: Sequence, *, names: Optional[Sequence[str]] = None,
              workers: int = 1, scheduler: Optional[str] = None, desc: str = "",
              **kwargs) -> list[ItemResult]:
    """Apply ``fn(item, **kwargs)`` to every item and collect the outcomes.

    Parameters
    ----------
    fn : callable
        A module-level function (it is pickled to the workers).
    items : sequence
        What to map over, e.g. mesh paths.
    names : sequence of str, optional
        How each item is named in reports; ``str(item)`` by default.
    workers : int
        Local worker processes; 1 runs in this process (no pickling, easy debugging).
    scheduler : str, optional
        ``None`` for local processes; ``"local"`` for a Dask ``LocalCluster`` with ``workers``
        workers; any other string is a Dask scheduler address such as ``tcp://host:8786``.
    desc : str
        Progress-bar label.

    Returns
    -------
    results : list of ItemResult, in the order of ``items``.
    """
    items = list(items)
    names = [str(x) for x in (names if names is not None else items)]
    if len(names) != len(items):
        raise ValueError("map_items: names and items differ in length")
    with _bar(len(items), desc) as bar:
        if not items:
            raw = []
        elif scheduler:
            raw = _run_dask(fn, items, kwargs, max(1, workers), scheduler, bar)
        elif workers <= 1 or len(items) == 1:
            raw = _run_inline(fn, items, kwargs, bar)
        else:
            raw = _run_pool(fn, items, kwargs, workers, bar)
    return [ItemResult(n, ok, v if ok else None, None if ok else v) for n, (ok, v) in zip(names, raw)]


def report_failures(results: Sequence[ItemResult], what: str, stream=None) -> int:
    """Print one line per failed item (name and reason); return how many failed."""
    stream = sys.stderr if stream is None else stream
    bad = [r for r in results if not r.ok]
    if bad:
        print(f"{what}: {len(bad)} of {len(results)} failed:", file=stream)
        for r in bad:
            print(f"  {r.name}: {r.error}", file=stream)
    return len(bad)

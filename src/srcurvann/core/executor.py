"""One way to map per-mesh work over a list: local processes, or a Dask cluster.

``run.workers`` and ``run.scheduler`` choose the machine; no stage lists ``run`` as a DVC param,
so moving to another machine re-runs nothing. Results come back in input order whatever the
completion order, so outputs do not depend on the executor. A failing item is recorded with its
name and reason and never stops the others; a worker process that dies (a segfault inside a
native library) costs only the items it held, which are retried one at a time in a fresh pool.
Results travel back as plain pickled bytes (:func:`_call_packed`), so a long map whose results
hold tensors cannot run the parent out of file descriptors.
**Dask.** With a scheduler address the workers may stand on other machines, in other folders:
every path handed to them (in an item or a keyword) is made absolute first, so a
worker started anywhere in a checkout of the same layout (or on a shared file system) finds it,
and a worker that cannot see a path fails that item with one line naming the worker, the path
and the fix. A worker that dies mid-run costs nothing: the scheduler gives its items to another
(``retries``). An unreachable scheduler is a :class:`SchedulerError` within
``connect_timeout`` seconds, not a hang. :func:`map_client_io` is the variant for files the
client owns: it reads each input here, ships it, and writes each result here, so the workers
need none of the client's files.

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
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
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


PROGRESS_ENV = "SRCURVANN_PROGRESS"     # "lines": progress as lines for a front end to read


class LineProgress:
    """Progress as one stderr line per step, ``srcurvann-progress DESC DONE/TOTAL``, for a
    program that drives the command (the Blender add-on) rather than a terminal; chosen by
    ``SRCURVANN_PROGRESS=lines`` in the environment."""

    def __init__(self, total, desc):
        self.total, self.desc, self.n = int(total), desc or "items", 0
        self._say()

    def _say(self):
        print(f"srcurvann-progress {self.desc} {self.n}/{self.total}", file=sys.stderr,
              flush=True)

    def update(self, k: int = 1):
        self.n += k
        self._say()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def _bar(total, desc, show: bool = True):
    import os

    if show and os.environ.get(PROGRESS_ENV) == "lines":
        return LineProgress(total, desc)
    return tqdm(total=total, desc=desc, unit="item", file=sys.stderr, mininterval=1.0,
                dynamic_ncols=True, leave=True, disable=not show)


def _run_inline(fn, items, kwargs, bar):
    out = []
    for item in items:
        out.append(_call(fn, item, kwargs))
        bar.update()
    return out


_THREAD_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")


_SHARED: dict = {}          # a worker's copy of map_items(shared=...), unpickled once


def _init_worker(threads: int, shared: bytes | None = None):
    """Runs first in each spawned worker, normally before torch or numpy are imported there
    (they read the variables at import); a torch already imported is told directly. ``shared``
    (pickled) is unpickled once here for every item the worker runs."""
    user = next((os.environ[v] for v in _THREAD_VARS if os.environ.get(v, "").isdigit()), None)
    threads = int(user) if user else threads          # a count the user set applies to all
    for var in _THREAD_VARS:
        os.environ.setdefault(var, str(threads))
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(threads)
    if shared is not None:
        _SHARED["value"] = pickle.loads(shared)
        if "torch" in sys.modules:                    # (imported by the unpickling)
            sys.modules["torch"].set_num_threads(threads)


def _call_shared(fn, item, kwargs):
    """``_call_packed`` with the worker's shared object as ``fn``'s ``shared`` keyword."""
    return _call_packed(fn, item, dict(kwargs, shared=_SHARED["value"]))


def _pool(workers, ctx, shared: bytes | None = None):
    threads = max(1, (os.cpu_count() or 1) // workers)
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                               initargs=(threads, shared))


def _run_pool(fn, items, kwargs, workers, bar, shared: bytes | None = None):
    out: list = [None] * len(items)
    ctx = mp.get_context("spawn")
    died = []
    call = _call_packed if shared is None else _call_shared
    with _pool(min(workers, len(items)), ctx, shared) as pool:
        futures = {pool.submit(call, fn, item, kwargs): i
                   for i, item in enumerate(items)}
        for fut in as_completed(futures):
            try:
                out[futures[fut]] = _unpack(fut.result())
                bar.update()
            except BrokenProcessPool:
                died.append(futures[fut])
    for i in sorted(died):  # one at a time, so only the item that kills its worker is lost
        out[i] = _isolated(fn, items[i], kwargs, ctx, shared)
        bar.update()
    return out


def _isolated(fn, item, kwargs, ctx, shared: bytes | None = None):
    with _pool(1, ctx, shared) as pool:
        try:
            call = _call_packed if shared is None else _call_shared
            return _unpack(pool.submit(call, fn, item, kwargs).result())
        except BrokenProcessPool:
            return False, "worker process died (crash in native code?)"


class SchedulerError(RuntimeError):
    """A Dask scheduler that cannot be reached: the message names the address and the fix."""


CONNECT_TIMEOUT_S = 10.0      # seconds to reach a Dask scheduler before giving up
RETRIES = 2                   # an item whose worker died goes to another this many times


def _leaves(x, fn):
    """``x`` with ``fn`` applied to every leaf (nested in tuples, lists and dicts)."""
    if isinstance(x, (tuple, list)):
        return type(x)(_leaves(v, fn) for v in x)
    if isinstance(x, dict):
        return {k: _leaves(v, fn) for k, v in x.items()}
    return fn(x)


def _absolute(x):
    """``x`` with every path in it made absolute: each ``Path``, and each string naming a
    relative path that exists here (the stages hand their folders over as strings)."""
    def one(v):
        if isinstance(v, Path):
            return v.absolute()
        if isinstance(v, str) and v and not os.path.isabs(v) and os.path.exists(v):
            return os.path.abspath(v)
        return v
    return _leaves(x, one)


def _paths(x) -> list:
    """The absolute paths in ``x`` (``Path`` objects and absolute path strings, nested)."""
    found = []
    _leaves(x, lambda v: found.append(str(v)) if isinstance(v, Path) or (
        isinstance(v, str) and os.path.isabs(v)) else None)
    return found


def _call_on_worker(fn, item, kwargs):
    """:func:`_call` on a Dask worker. When the item fails and a path it was given does not
    exist here, the reason says so, naming the worker, the path and the fix."""
    ok, value = _call(fn, item, kwargs)
    if not ok:
        missing = [p for p in _paths((item, kwargs)) if not os.path.exists(p)]
        if missing:
            from distributed import get_worker

            value = (f"worker {get_worker().address} cannot see {missing[0]}: start the "
                     f"workers in a checkout of this repository at the same path, or on a "
                     f"file system the client shares ({value})")
    return ok, value


def _client(scheduler, workers: int, timeout: float):
    """``(client, cluster or None)``: a ``LocalCluster`` for ``"local"``, else a client of the
    scheduler at that address (a :class:`SchedulerError` when none answers in ``timeout``)."""
    from distributed import Client, LocalCluster

    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        return Client(cluster), cluster
    try:
        return Client(scheduler, timeout=timeout), None
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(f"no Dask scheduler answers at {scheduler} within {timeout:g} s "
                             f"({type(exc).__name__}); start one (dask scheduler) or fix "
                             f"run.scheduler") from None


def _run_dask(fn, items, kwargs, workers, scheduler, bar, timeout=CONNECT_TIMEOUT_S):
    from distributed import as_completed as dask_completed

    client, cluster = _client(scheduler, workers, timeout)
    if scheduler != "local":
        items, kwargs = _absolute(items), _absolute(kwargs)
    try:
        futures = [client.submit(_call_on_worker, fn, item, kwargs, pure=False, retries=RETRIES)
                   for item in items]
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
              shared: Any = None, show_progress: bool = True, **kwargs) -> list[ItemResult]:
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
    shared : object, optional
        Given to ``fn`` as its ``shared`` keyword, sent to each local worker once (pickled in
        its initializer) rather than with every item: a model the items all need. Local
        processes only (no ``scheduler``).
    show_progress : bool
        The progress bar (stderr).

    Returns
    -------
    results : list of ItemResult, in the order of ``items``.
    """
    items = list(items)
    names = [str(x) for x in (names if names is not None else items)]
    if len(names) != len(items):
        raise ValueError("map_items: names and items differ in length")
    if shared is not None and scheduler:
        raise ValueError("map_items: shared= runs on local processes only")
    with _bar(len(items), desc, show_progress) as bar:
        if not items:
            raw = []
        elif scheduler:
            raw = _run_dask(fn, items, kwargs, max(1, workers), scheduler, bar)
        elif workers <= 1 or len(items) == 1:
            raw = _run_inline(fn, items, kwargs if shared is None else dict(kwargs, shared=shared),
                              bar)
        else:
            packed = None if shared is None else pickle.dumps(shared, pickle.HIGHEST_PROTOCOL)
            raw = _run_pool(fn, items, kwargs, workers, bar, packed)
    return [ItemResult(n, ok, v if ok else None, None if ok else v) for n, (ok, v) in zip(names, raw)]


def map_client_io(fn: Callable, items: Sequence, *, prepare: Callable, finish: Callable,
                  scheduler: str, names: Optional[Sequence[str]] = None, workers: int = 1,
                  desc: str = "", timeout: float = CONNECT_TIMEOUT_S,
                  **kwargs) -> list[ItemResult]:
    """``finish(item, fn(prepare(item), **kwargs))`` for every item through the Dask scheduler
    ``scheduler``, with ``prepare`` and ``finish`` run here, on the client, and ``fn`` on the
    workers: the client reads and writes every file, the workers see arrays only.

    At most one prepared item per worker thread, plus one, is held at a time (each is released
    once finished), so memory on either side stays near one item per worker however long the
    list. ``finish``'s return value is the item's result; an exception in ``prepare``, ``fn`` or
    ``finish`` fails that item alone, with its reason. Results come back in input order.

    Raises
    ------
    SchedulerError
        No scheduler answers at ``scheduler`` within ``timeout`` seconds.
    """
    from distributed import as_completed as dask_completed

    items = list(items)
    names = [str(x) for x in (names if names is not None else items)]
    out: list = [None] * len(items)
    client, cluster = _client(scheduler, max(1, workers), timeout)
    try:
        slots = max(1, sum(client.nthreads().values())) + 1
        todo = iter(range(len(items)))
        running = dask_completed()
        index = {}

        def submit_next() -> bool:
            for i in todo:
                ok, data = _call(prepare, items[i], {})
                if not ok:
                    out[i] = (False, data)
                    bar.update()
                    continue
                with warnings.catch_warnings():      # the arrays travel in the task, so the
                    warnings.simplefilter("ignore")   # scheduler can hand it to another worker
                    fut = client.submit(_call, fn, data, kwargs, pure=False, retries=RETRIES)
                index[fut.key] = i
                running.add(fut)
                return True
            return False

        with _bar(len(items), desc) as bar:
            for _ in range(slots):
                if not submit_next():
                    break
            for fut in running:
                i = index.pop(fut.key)
                try:
                    ok, value = fut.result()
                except Exception as exc:          # a worker lost too many times
                    ok, value = False, f"dask worker failed: {type(exc).__name__}: {exc}"
                fut.release()
                out[i] = _call(finish, items[i], {"value": value}) if ok else (False, value)
                bar.update()
                submit_next()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return [ItemResult(n, ok, v if ok else None, None if ok else v)
            for n, (ok, v) in zip(names, out)]


def report_failures(results: Sequence[ItemResult], what: str, stream=None) -> int:
    """Print one line per failed item (name and reason); return how many failed."""
    stream = sys.stderr if stream is None else stream
    bad = [r for r in results if not r.ok]
    if bad:
        print(f"{what}: {len(bad)} of {len(results)} failed:", file=stream)
        for r in bad:
            print(f"  {r.name}: {r.error}", file=stream)
    return len(bad)

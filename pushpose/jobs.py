"""One job layer for every study: fingerprinted keys, atomic results, local pool or Dask.

A :class:`Job` is a pure function call ``fn(*args)`` with a key
(:func:`pushpose.fingerprint.fingerprint` of everything that can change its result) and a
:class:`Store` that holds finished results under that key. :func:`run_jobs` loads every
result its store already has, runs the rest on an executor and saves each result as it
arrives (atomically, fsynced: :mod:`pushpose.atomic`), so an interrupted study loses only
the jobs that were running, and a rerun reuses the rest.

Executors (the same for ``run``, ``regress``, ``experiment``, ``converge``, ``assumptions``
and ``table1``):

* default: a local pool of spawned processes (``workers``, default one per core; with one
  worker the jobs run in this process);
* ``scheduler="tcp://HOST:PORT"``: the workers of a running Dask cluster
  (``distributed.Client``). A scheduler that cannot be reached within
  :data:`CONNECT_TIMEOUT_S` is a :class:`~pushpose.errors.ScenarioError` naming
  ``--scheduler`` (exit 2 on the command line). Results come back to this process, which
  writes them, so the workers need no shared file system; a worker whose installed
  pushpose differs (another source hash) is refused, since its results would be stored
  under the wrong key.

Threads: every worker gets a budget of ``cores // (workers on its machine x threads per
worker)`` (at least 1) for the threads it starts itself (:func:`thread_budget`, read by
:func:`pushpose.analytic.batch.push_many`) and for numba, OpenMP and BLAS, so workers x
threads never exceeds the cores.

This module imports only the standard library (and tqdm) at module level: it is unpickled
first in every worker, before numpy or numba, so the thread limits it sets take effect.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from pushpose.atomic import atomic_write, atomic_write_text
from pushpose.errors import ScenarioError

__all__ = [
    "CONNECT_TIMEOUT_S",
    "Job",
    "JsonFile",
    "JsonLines",
    "ParquetFile",
    "RunStats",
    "Store",
    "check_scheduler",
    "check_workers",
    "run_jobs",
    "thread_budget",
]

#: Seconds to wait for a Dask scheduler before giving up with a one-line error.
CONNECT_TIMEOUT_S = 5.0
#: Seconds to wait for the first worker of a reachable scheduler.
WORKER_TIMEOUT_S = 10.0
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


@dataclass(frozen=True)
class Job:
    """One pure function call: ``fn(*args)`` (``fn`` importable by name, ``args``
    picklable), its result stored by ``store`` under ``key``. ``path`` is where the store
    keeps it (a file, or a file of many records); ``cost`` orders the work (costly first,
    so the pool stays busy to the end); ``label`` names the job in errors."""

    key: str
    fn: Callable[..., Any]
    args: tuple[Any, ...]
    path: Path
    cost: float = 1.0
    label: str = ""


class Store(Protocol):
    """Where finished results live: ``load`` returns the result stored under the job's
    key (``None`` when there is none, or it was stored under another key), ``save``
    writes one atomically."""

    def load(self, job: Job) -> Any | None: ...

    def save(self, job: Job, value: Any) -> None: ...


class JsonFile:
    """One JSON file per job at ``job.path``: ``{"key": ..., "value": ...}``."""

    def load(self, job: Job) -> Any | None:
        try:
            rec = json.loads(job.path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        return rec.get("value") if isinstance(rec, dict) and rec.get("key") == job.key else None

    def save(self, job: Job, value: Any) -> None:
        job.path.parent.mkdir(parents=True, exist_ok=True)
        text = json.dumps({"key": job.key, "value": value}, default=_json_default, allow_nan=True)
        atomic_write_text(job.path, text + "\n")


class ParquetFile:
    """One Parquet file per job at ``job.path`` for a value ``(table, meta)``: a DataFrame
    (or ``None``, stored as an empty table) and a JSON-able dict, kept with the key in the
    file's metadata."""

    def load(self, job: Job) -> tuple[Any, dict[str, Any]] | None:
        import pyarrow.parquet as pq

        try:
            tab = pq.read_table(job.path)
            stored = json.loads(tab.schema.metadata[b"pushpose"])
        except Exception:  # missing, cut or foreign file: compute again
            return None
        if not isinstance(stored, dict) or stored.get("key") != job.key:
            return None
        return (tab.to_pandas() if stored.get("has_table") else None), stored["meta"]

    def save(self, job: Job, value: tuple[Any, dict[str, Any]]) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        table, meta = value
        tab = pa.Table.from_pandas(table, preserve_index=False) if table is not None else pa.table({})
        info = {"key": job.key, "has_table": table is not None, "meta": meta}
        tab = tab.replace_schema_metadata({b"pushpose": json.dumps(info, default=_json_default).encode()})
        job.path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(job.path, lambda p: pq.write_table(tab, p))


class JsonLines:
    """Many jobs' results in one file each ``job.path``, one JSON line per job (a dict
    with its ``key``), appended, flushed and fsynced as each arrives. A line cut by a kill
    is ended before the next append and never read; a record under another key is
    ignored (computed again)."""

    def __init__(self) -> None:
        self._index: dict[Path, dict[str, dict[str, Any]]] = {}

    def _records(self, path: Path) -> dict[str, dict[str, Any]]:
        if path not in self._index:
            found: dict[str, dict[str, Any]] = {}
            if path.exists():
                for line in path.read_text(encoding="utf-8").splitlines():
                    try:
                        rec = json.loads(line)
                    except json.JSONDecodeError:
                        continue  # a line cut by a kill: that job runs again
                    if isinstance(rec, dict) and "key" in rec:
                        found[str(rec["key"])] = rec
            self._index[path] = found
        return self._index[path]

    def load(self, job: Job) -> dict[str, Any] | None:
        return self._records(job.path).get(job.key)

    def save(self, job: Job, value: dict[str, Any]) -> None:
        rec = {**value, "key": job.key}
        path = job.path
        path.parent.mkdir(parents=True, exist_ok=True)
        cut = False
        if path.exists() and path.stat().st_size > 0:
            with path.open("rb") as fh:
                fh.seek(-1, os.SEEK_END)
                cut = fh.read(1) != b"\n"
        with path.open("a", encoding="utf-8") as fh:
            fh.write(("\n" if cut else "") + json.dumps(rec, default=_json_default) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        self._records(path)[job.key] = rec


def _json_default(x: Any) -> Any:
    if hasattr(x, "item"):  # numpy scalar
        return x.item()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


# ---------------------------------------------------------------------------------------
# Threads
# ---------------------------------------------------------------------------------------


def thread_budget() -> int:
    """Threads this process may start for one job: ``$PUSHPOSE_THREADS`` (set by the job
    layer in its workers), else one per core."""
    try:
        n = int(os.environ.get("PUSHPOSE_THREADS", "0"))
    except ValueError:
        n = 0
    return n if n >= 1 else (os.cpu_count() or 1)


def _cap_threads(n: int) -> None:
    """Limit this (worker) process to ``n`` threads per job: our own, numba's, OpenMP's
    and BLAS's (the libraries read their variables when first loaded)."""
    n = max(1, int(n))
    os.environ["PUSHPOSE_THREADS"] = str(n)
    for var in _THREAD_VARS:
        if var == "NUMBA_NUM_THREADS" and "numba" in sys.modules:
            continue  # numba reads it at import; its pool is never started by our kernels
        os.environ[var] = str(n)


def _worker_init(threads: int) -> None:
    """Local pool worker: cap the threads, and exit when the parent dies (a killed run
    leaves no worker behind)."""
    import threading
    import time

    _cap_threads(threads)
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, name="pushpose-parent-watch", daemon=True).start()


def _run_batch(
    calls: Sequence[tuple[Callable[..., Any], tuple[Any, ...]]], threads: int | dict[str, int]
) -> tuple[str, list[Any]]:
    """Worker: run the calls in order; returns (this worker's source hash, results)."""
    from pushpose.fingerprint import source_hash

    if isinstance(threads, dict):  # a Dask worker: its own share of its machine's cores
        from distributed import get_worker

        _cap_threads(threads.get(get_worker().address, 1))
    return source_hash(), [fn(*args) for fn, args in calls]


@contextmanager
def _environment(values: dict[str, str]) -> Iterator[None]:
    """``os.environ`` with ``values`` while inside (spawned children inherit it)."""
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


# ---------------------------------------------------------------------------------------
# Executors
# ---------------------------------------------------------------------------------------


def check_workers(workers: int | None) -> int | None:
    """``workers`` as given on the command line: None, or a whole number >= 1."""
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ScenarioError(f"workers must be a whole number >= 1, got {workers!r}", key="--workers")
    return workers


def connect(scheduler: str) -> Any:
    """A ``distributed.Client`` of the scheduler at ``scheduler`` with at least one worker;
    a one-line :class:`ScenarioError` (key ``--scheduler``) when it cannot be reached
    within :data:`CONNECT_TIMEOUT_S` or has no worker within :data:`WORKER_TIMEOUT_S`."""
    import logging

    from distributed import Client
    from distributed.comm import get_address_host_port

    try:
        get_address_host_port(scheduler)
    except (ValueError, TypeError) as exc:
        raise ScenarioError(f"not a scheduler address (tcp://HOST:PORT): {exc}", key="--scheduler") from None

    # distributed logs every failed connection attempt at ERROR: the one-line error says it
    log = logging.getLogger("distributed")
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ScenarioError(
            f"cannot reach the Dask scheduler {scheduler!r}: {reason}", key="--scheduler"
        ) from None
    finally:
        log.setLevel(level)
    try:
        client.wait_for_workers(1, timeout=WORKER_TIMEOUT_S)
    except (OSError, TimeoutError) as exc:
        client.close()
        raise ScenarioError(
            f"the Dask scheduler {scheduler!r} has no worker ({type(exc).__name__})", key="--scheduler"
        ) from None
    return client


def check_scheduler(scheduler: str) -> None:
    """Fail fast: the one-line error of :func:`connect` before any work is done."""
    connect(scheduler).close()


def _dask_thread_shares(client: Any) -> dict[str, int]:
    """Thread budget of each Dask worker: its machine's cores over the threads of every
    worker on that machine."""
    import socket
    from collections import Counter

    workers = client.scheduler_info()["workers"]
    cores = client.run(os.cpu_count)
    hosts = client.run(socket.gethostname)
    per_host: Counter[str] = Counter()
    for addr, info in workers.items():
        per_host[hosts.get(addr, addr)] += int(info.get("nthreads", 1))
    return {
        addr: max(1, (cores.get(addr) or 1) // max(1, per_host[hosts.get(addr, addr)])) for addr in workers
    }


@dataclass
class RunStats:
    """How many jobs were reused from their store and how many computed."""

    reused: int = 0
    computed: int = 0
    results: dict[str, Any] = field(default_factory=dict)


def _batches(jobs: Sequence[Job], chunk: int) -> list[list[Job]]:
    order = sorted(jobs, key=lambda j: -j.cost)
    return [order[k : k + chunk] for k in range(0, len(order), chunk)]


def run_jobs(
    jobs: Iterable[Job],
    store: Store,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int = 1,
    force: bool = False,
    progress: bool = True,
    desc: str = "jobs",
    unit: str = "job",
) -> RunStats:
    """Every job's result, by key: from ``store``, or computed (``chunk`` jobs per task)
    on the executor chosen by ``scheduler`` / ``workers`` and saved as it arrives.
    ``force`` recomputes everything. Jobs with equal keys run once."""
    from tqdm import tqdm

    from pushpose.fingerprint import source_hash

    workers = check_workers(workers)
    unique: dict[str, Job] = {}
    for job in jobs:
        unique.setdefault(job.key, job)
    stats = RunStats()
    todo = []
    for job in unique.values():
        value = None if force else store.load(job)
        if value is None:
            todo.append(job)
        else:
            stats.results[job.key] = value
    stats.reused = len(stats.results)
    if not todo:
        return stats
    here = source_hash()
    bar = tqdm(total=len(todo), desc=desc, unit=unit, disable=not progress, file=sys.stderr)

    def finish(batch: list[Job], answer: tuple[str, list[Any]], where: str) -> None:
        theirs, values = answer
        if theirs != here:
            raise ScenarioError(
                f"{where} runs another pushpose source (hash {theirs[:12]}, here {here[:12]}): "
                "install the same code on every worker (and do not edit it during a run)",
                key="--scheduler" if scheduler else "--workers",
            )
        for job, value in zip(batch, values, strict=True):
            store.save(job, value)
            stats.results[job.key] = value
            stats.computed += 1
        bar.update(len(batch))

    try:
        if scheduler:
            _run_dask(scheduler, _batches(todo, chunk), finish)
        else:
            n = min(workers or os.cpu_count() or 1, len(todo))
            batches = _batches(todo, max(1, chunk) if n > 1 else len(todo))
            _run_local(n, batches, finish)
    finally:
        bar.close()
    return stats


def _calls(batch: list[Job]) -> list[tuple[Callable[..., Any], tuple[Any, ...]]]:
    return [(job.fn, job.args) for job in batch]


def _run_local(n: int, batches: list[list[Job]], finish: Callable[..., None]) -> None:
    if n == 1:  # in this process, one job at a time (each saved as it finishes)
        for job in (j for b in batches for j in b):
            finish([job], _run_batch(_calls([job]), thread_budget()), "this process")
        return
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from multiprocessing import get_context

    threads = max(1, (os.cpu_count() or 1) // n)
    env = {var: str(threads) for var in (*_THREAD_VARS, "PUSHPOSE_THREADS")}
    with (
        _environment(env),
        ProcessPoolExecutor(
            max_workers=n, mp_context=get_context("spawn"), initializer=_worker_init, initargs=(threads,)
        ) as pool,
    ):
        pending = {pool.submit(_run_batch, _calls(b), threads): b for b in batches}
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    finish(pending.pop(fut), fut.result(), "a worker process")
        except BaseException:
            for fut in pending:
                fut.cancel()
            raise


def _run_dask(scheduler: str, batches: list[list[Job]], finish: Callable[..., None]) -> None:
    from distributed import as_completed

    client = connect(scheduler)
    try:
        shares = _dask_thread_shares(client)
        futures = {}
        for b in batches:
            fut = client.submit(_run_batch, _calls(b), shares, pure=False)
            futures[fut.key] = (fut, b)
        try:
            for fut in as_completed([f for f, _ in futures.values()], loop=client.loop):
                finish(futures[fut.key][1], fut.result(), f"Dask worker of {scheduler}")
        except BaseException:
            client.cancel([f for f, _ in futures.values()])
            raise
    finally:
        client.close()

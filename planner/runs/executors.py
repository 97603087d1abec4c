"""Where many independent solves run: a local process pool, a local Dask cluster or a remote one.

One code path submits the same pure, module-level task functions (``planner.runs.bench.bench_one``,
``planner.runs.robustness.classify``, the sweep's solve) to any of them:

>>> with make_executor("dask-local:2") as ex:
...     for index, row in ex.map_unordered(bench_one, problems, progress=True):
...         ...

Scheduler specs (the ``--scheduler`` option of ``omniplan bench``, ``omniplan sweep`` and
``benchmarks/robustness_report.py``):

* ``processes`` or ``processes:N`` -- a :class:`concurrent.futures.ProcessPoolExecutor` of ``N``
  spawned worker processes on this machine (default ``N``: the ``workers`` argument, else the CPU
  count); ``processes:1`` runs the tasks in this process, one after the other.
* ``dask-local`` or ``dask-local:N`` -- a :class:`dask.distributed.LocalCluster` of ``N`` worker
  processes (one thread each), bound to the loopback interface ``127.0.0.1``, no dashboard,
  started for the run and stopped after it.
* ``tcp://HOST:PORT`` -- an existing Dask scheduler (``dask scheduler`` / ``dask worker``); its
  workers must have omniplan installed (they import the task functions by name).

Dask is optional (``pip install "omniplan[dask]"``); asking for it without it installed is a
:class:`SchedulerError`, as is a bad spec or an unreachable scheduler (exit status 2 in the CLI).
"""

from __future__ import annotations

import dataclasses
import logging
import multiprocessing
import os
import re
from collections.abc import Callable, Iterable, Iterator

from planner.errors import PlannerError

#: The scheduler used when none is given.
DEFAULT_SCHEDULER = "processes"
#: Seconds to wait for a remote Dask scheduler to answer.
CONNECT_TIMEOUT_S = 10.0

_COUNTED = re.compile(r"^(processes|dask-local)(?::(\d+))?$")
_ADDRESS = re.compile(r"^tcp://(\[[0-9a-fA-F:.]+\]|[A-Za-z0-9_.\-]+):(\d{1,5})$")
_SPEC_HELP = "expected 'processes[:N]', 'dask-local[:N]' or 'tcp://HOST:PORT'"


class SchedulerError(PlannerError):
    """A scheduler spec is malformed, names a scheduler that cannot be reached, or needs Dask."""

    exit_code = 2


@dataclasses.dataclass(frozen=True)
class SchedulerSpec:
    """A parsed ``--scheduler`` value.

    Attributes
    ----------
    kind : {"processes", "dask-local", "dask"}
    workers : int or None
        Worker count (``None``: the caller's default, else the CPU count); ``None`` for ``"dask"``.
    address : str or None
        The remote scheduler's ``tcp://HOST:PORT`` (``kind == "dask"`` only).
    """

    kind: str
    workers: int | None = None
    address: str | None = None

    def __str__(self) -> str:
        if self.kind == "dask":
            return str(self.address)
        return self.kind if self.workers is None else f"{self.kind}:{self.workers}"


def parse_scheduler(spec: str | SchedulerSpec | None) -> SchedulerSpec:
    """Parse a scheduler spec (module docstring); ``None`` is :data:`DEFAULT_SCHEDULER`.

    Raises
    ------
    SchedulerError
        When ``spec`` is none of the accepted forms (or asks for zero workers).
    """
    if isinstance(spec, SchedulerSpec):
        return spec
    text = DEFAULT_SCHEDULER if spec is None else str(spec).strip()
    m = _COUNTED.match(text)
    if m:
        workers = None if m.group(2) is None else int(m.group(2))
        if workers is not None and workers < 1:
            raise SchedulerError(f"scheduler {text!r}: the worker count must be at least 1")
        return SchedulerSpec(m.group(1), workers)
    m = _ADDRESS.match(text)
    if m and 0 < int(m.group(2)) < 65536:
        return SchedulerSpec("dask", None, text)
    raise SchedulerError(f"scheduler {text!r}: {_SPEC_HELP}")


class Executor:
    """Runs a function over items somewhere; a context manager (closes its workers on exit).

    Subclasses implement :meth:`_run`; :meth:`map_unordered` adds the progress bar.
    """

    spec: SchedulerSpec

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.close()

    def start(self) -> None:
        """Acquire the workers (nothing for a process pool: it starts on the first map)."""

    def close(self) -> None:
        """Release the workers."""

    def _run(self, fn: Callable, items: list) -> Iterator[tuple[int, object]]:
        raise NotImplementedError

    def map_unordered(self, fn: Callable, items: Iterable, progress: bool = False, desc: str = "tasks",
                      unit: str = "task") -> Iterator[tuple[int, object]]:
        """``(index, fn(items[index]))`` pairs, yielded as the tasks finish (any order).

        Parameters
        ----------
        fn : callable
            A module-level (importable by name) function of one argument.
        items : iterable
            Picklable arguments.
        progress : bool
            Show a tqdm progress bar on stderr, advanced as tasks finish.
        desc, unit : str
            The bar's label and unit.

        Yields
        ------
        (int, object)
            The item's position in ``items`` and the function's result. A task's exception is
            raised here; the tasks not yet finished are then cancelled.
        """
        items = list(items)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(items), desc=desc, unit=unit)
        try:
            for pair in self._run(fn, items):
                if bar is not None:
                    bar.update(1)
                yield pair
        finally:
            if bar is not None:
                bar.close()

    def map(self, fn: Callable, items: Iterable, **kw) -> list:
        """``[fn(item) for item in items]``, in the order of ``items`` (see :meth:`map_unordered`)."""
        items = list(items)
        out = [None] * len(items)
        for i, r in self.map_unordered(fn, items, **kw):
            out[i] = r
        return out


class ProcessExecutor(Executor):
    """A local :class:`~concurrent.futures.ProcessPoolExecutor` (``workers == 1``: this process).

    Parameters
    ----------
    workers : int
        Worker processes.
    mp_context : str or None
        Start method (``"spawn"``: fresh interpreters, safe in notebooks and with threaded
        libraries; a *script* using it must call it under ``if __name__ == "__main__":``).
    """

    def __init__(self, workers: int, mp_context: str | None = "spawn"):
        self.workers = max(1, int(workers))
        self.mp_context = mp_context
        self.spec = SchedulerSpec("processes", self.workers)
        self._pool = None

    def _run(self, fn, items):
        if self.workers <= 1 or len(items) <= 1:
            for i, it in enumerate(items):
                yield i, fn(it)
            return
        from concurrent.futures import ProcessPoolExecutor, as_completed

        if self._pool is None:
            ctx = multiprocessing.get_context(self.mp_context) if self.mp_context else None
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx)
        futures = {self._pool.submit(fn, it): i for i, it in enumerate(items)}
        try:
            for fut in as_completed(futures):
                yield futures[fut], fut.result()
        finally:
            for fut in futures:
                fut.cancel()

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


class DaskExecutor(Executor):
    """Tasks on a Dask cluster: a loopback :class:`~dask.distributed.LocalCluster` or a remote scheduler.

    Parameters
    ----------
    spec : SchedulerSpec
        ``dask-local`` (``workers`` processes, one thread each; CPU count when ``None``) or
        ``dask`` (``address``).
    connect_timeout_s : float
        How long to wait for a remote scheduler [s].
    """

    def __init__(self, spec: SchedulerSpec, connect_timeout_s: float = CONNECT_TIMEOUT_S):
        self.spec = spec
        self.connect_timeout_s = float(connect_timeout_s)
        self.client = None
        self.cluster = None

    def start(self):
        try:
            from distributed import Client
        except ImportError as exc:
            raise SchedulerError(f"--scheduler {self.spec}: needs Dask (pip install \"omniplan[dask]\"): {exc}") \
                from None
        try:
            if self.spec.kind == "dask-local":
                self.cluster = local_cluster(self.spec.workers or os.cpu_count() or 1)
                self.client = Client(self.cluster, set_as_default=False)
            else:
                self.client = Client(self.spec.address, timeout=f"{self.connect_timeout_s}s", set_as_default=False)
        except (OSError, TimeoutError) as exc:
            self.close()
            raise SchedulerError(f"--scheduler {self.spec}: cannot reach the Dask scheduler "
                                 f"(start one with `dask scheduler`, workers with `dask worker ADDRESS`): {exc}") \
                from None

    def _run(self, fn, items):
        from distributed import as_completed

        if self.client is None:
            self.start()
        futures = self.client.map(fn, items, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut, result in as_completed(futures, loop=self.client.loop, with_results=True):
                yield index[fut.key], result
        finally:
            pending = [f for f in futures if not f.done()]
            if pending:
                self.client.cancel(pending)

    def close(self):
        for thing in (self.client, self.cluster):
            if thing is not None:
                thing.close()
        self.client = self.cluster = None


def local_cluster(workers: int):
    """A :class:`dask.distributed.LocalCluster` of ``workers`` processes (one thread each) on loopback only.

    The scheduler, the workers and the scheduler's HTTP (metrics) endpoint listen on 127.0.0.1,
    the latter on a free port; no dashboard.
    """
    from distributed import LocalCluster

    return LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True, host="127.0.0.1",
                        dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                        silence_logs=logging.ERROR)


def make_executor(spec: str | SchedulerSpec | None = None, workers: int | None = None,
                  mp_context: str | None = "spawn", connect_timeout_s: float = CONNECT_TIMEOUT_S) -> Executor:
    """The executor of a scheduler spec (module docstring); use it as a context manager.

    Parameters
    ----------
    spec : str or SchedulerSpec, optional
        ``processes[:N]`` (default), ``dask-local[:N]`` or ``tcp://HOST:PORT``.
    workers : int, optional
        Worker count when the spec gives none (default: the CPU count).
    mp_context : str or None
        Start method of the ``processes`` pool.
    connect_timeout_s : float
        Timeout of a remote scheduler's connection [s].

    Returns
    -------
    Executor
        Not started yet: ``with make_executor(...) as ex`` starts and stops it.

    Raises
    ------
    SchedulerError
        For a malformed spec (Dask's absence or an unreachable scheduler raise on start).
    """
    s = parse_scheduler(spec)
    n = s.workers if s.workers is not None else workers
    if s.kind == "processes":
        return ProcessExecutor(n if n is not None else (os.cpu_count() or 1), mp_context)
    return DaskExecutor(SchedulerSpec(s.kind, n, s.address) if s.kind == "dask-local" else s, connect_timeout_s)

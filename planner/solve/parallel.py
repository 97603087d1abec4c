"""Independent IPOPT calls side by side in forked processes (the multi-start's first attempts).

The starts of the multi-start are independent solves of one NLP from different guesses. On a
machine with more than one core they run in ``workers`` processes: the parent forks after the NLP
and its solver are built (the children inherit them, nothing is pickled but the results), and
each process takes the next call not yet taken (a shared counter) until none is left, so that a
long solve does not hold back calls queued behind it in the same process (on the field
benchmark the third of three starts takes 113 IPOPT iterations, the other two 47 and 60). The
parent collects the children's results through pipes, each as soon as it is solved, and while it
waits it may do other work with them (``idle``). The results are those of the same calls made one
after the other (IPOPT is deterministic; tested). Where forking is not safe or not
possible -- not Linux, fewer than two CPUs, a daemonic worker process (a multiprocessing pool's, a
Dask worker's), more than one thread in the process -- or when a child fails, the calls run in the
parent, one after the other.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import sys
import threading

import numpy as np


def default_workers() -> int:
    """Processes for independent calls here: 2 when forking is safe and two CPUs are free, else 1."""
    if not sys.platform.startswith("linux") or multiprocessing.current_process().daemon:
        return 1
    if threading.active_count() > 1:
        return 1
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cpus = os.cpu_count() or 1
    return 2 if cpus >= 2 else 1


def _plain(sol: dict) -> dict:
    """A solution's CasADi matrices as NumPy arrays (what a pipe can carry)."""
    return {k: np.asarray(v, float) for k, v in sol.items()}


def _call(solver, arguments: dict) -> tuple:
    """One call: ``(solution, stats)``."""
    sol = solver(**arguments)
    return sol, dict(solver.stats())


def _claims(counter, n: int):
    """The indices this process takes from the shared ``counter``, one at a time, while below ``n``."""
    while True:
        with counter.get_lock():
            i = counter.value
            counter.value += 1
        if i >= n:
            return
        yield i


#: What a child sends after its last result (``_FAILED`` when a call raised: the parent solves the
#: calls it did not receive itself).
_DONE, _FAILED = "done", "failed"


def _roomy(conn) -> None:
    """Give a pipe room for one solution (Linux ``F_SETPIPE_SZ``), so that a child does not wait on a
    busy parent to take a result before it starts its next call; a no-op where it is not possible."""
    try:
        import fcntl

        fcntl.fcntl(conn.fileno(), 1031, 1 << 20)   # F_SETPIPE_SZ, 1 MiB
    except (ImportError, OSError, ValueError):
        pass


def _child(calls: list, counter, conn) -> None:
    """Solve the calls this child claims, sending each ``(i, sol, stats)`` when solved, then ``_DONE``
    (``_FAILED`` on an error)."""
    try:
        for i in _claims(counter, len(calls)):
            sol, stats = _call(*calls[i])
            conn.send((i, _plain(sol), stats))
        conn.send(_DONE)
    except Exception:   # the parent solves the calls it did not receive itself
        conn.send(_FAILED)
    finally:
        conn.close()


def _collect(children: list, results: dict, idle) -> None:
    """Take the children's results into ``results`` until every child is done; meanwhile call
    ``idle(results)`` (a copy) whenever a new result came in or the last call did some work."""
    open_ = dict(children)          # connection -> process
    busy = idle is not None
    while open_:
        ready = multiprocessing.connection.wait(list(open_), timeout=0 if busy else None)
        for conn in ready:
            try:
                msg = conn.recv()
            except EOFError:
                msg = _FAILED
            if isinstance(msg, tuple):
                i, sol, stats = msg
                results[i] = (sol, stats)
                busy = idle is not None
                continue
            open_.pop(conn).join()
            conn.close()
        if busy and open_:
            busy = bool(idle(dict(results)))


def solve_all(calls: list, workers: int | None = None, idle=None) -> list:
    """Make the calls ``(solver, arguments)``, in parallel processes when that is possible.

    Parameters
    ----------
    calls : list of (casadi.Function, dict)
        ``nlpsol`` functions and the keyword arguments of one call each.
    workers : int, optional
        Processes, the parent included (default :func:`default_workers`); 1: one after the other.
    idle : callable, optional
        ``idle(results) -> bool``, called in the parent once it has no call left to take while
        children still run (not when the calls run one after the other), with the results so far
        (``{index: (solution, stats)}``): other work for the idle core. Called again while it returns
        True and whenever another result arrives; it must not change the results.

    Returns
    -------
    list of (dict, dict)
        ``(solution, stats)`` per call, in order.
    """
    workers = default_workers() if workers is None else max(1, int(workers))
    workers = min(workers, len(calls))
    results: dict = {}
    children = []
    if workers > 1 and default_workers() > 1:
        ctx = multiprocessing.get_context("fork")
        counter = ctx.Value("l", 0)
        for _ in range(1, workers):
            recv, send = ctx.Pipe(duplex=False)
            _roomy(send)
            proc = ctx.Process(target=_child, args=(calls, counter, send), daemon=True)
            try:
                proc.start()
            except (OSError, AssertionError):
                recv.close()
                break
            send.close()
            children.append((recv, proc))
        for i in _claims(counter, len(calls)):
            results[i] = _call(*calls[i])
    _collect(children, results, idle if children else None)
    for i, call in enumerate(calls):   # a failed child: solved here
        if i not in results:
            results[i] = _call(*call)
    return [results[i] for i in range(len(calls))]


__all__ = ["default_workers", "solve_all"]

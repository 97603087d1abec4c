"""Independent IPOPT calls side by side in forked processes (the multi-start's first attempts).

The starts of the multi-start are independent solves of one NLP from different guesses. On a
machine with more than one core they run in ``workers`` processes: the parent forks after the NLP
and its solver are built (the children inherit them, nothing is pickled but the results), and
each process takes the next call not yet taken (a shared counter) until none is left, so that a
long solve does not hold back calls queued behind it in the same process (on the field
benchmark the third of three starts takes 113 IPOPT iterations, the other two 47 and 60). The
parent collects the children's results through pipes. The results are those of the same calls
made one after the other (IPOPT is deterministic; tested). Where forking is not safe or not
possible -- not Linux, fewer than two CPUs, a daemonic worker process (a multiprocessing pool's, a
Dask worker's), more than one thread in the process -- or when a child fails, the calls run in the
parent, one after the other.
"""

from __future__ import annotations

import multiprocessing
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


def _child(calls: list, counter, conn) -> None:
    """Solve the calls this child claims; send ``[(i, sol, stats), ...]``, or ``None`` on failure."""
    try:
        out = []
        for i in _claims(counter, len(calls)):
            sol, stats = _call(*calls[i])
            out.append((i, _plain(sol), stats))
        conn.send(out)
    except Exception:   # the parent solves the calls this child claimed itself
        conn.send(None)
    finally:
        conn.close()


def solve_all(calls: list, workers: int | None = None, idle=None) -> list:
    """Make the calls ``(solver, arguments)``, in parallel processes when that is possible.

    Parameters
    ----------
    calls : list of (casadi.Function, dict)
        ``nlpsol`` functions and the keyword arguments of one call each.
    workers : int, optional
        Processes, the parent included (default :func:`default_workers`); 1: one after the other.
    idle : callable, optional
        Called without arguments in the parent once it has no call left to take while children
        still run (not when the calls run one after the other): other work for the idle core.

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
            proc = ctx.Process(target=_child, args=(calls, counter, send), daemon=True)
            try:
                proc.start()
            except (OSError, AssertionError):
                recv.close()
                break
            send.close()
            children.append((proc, recv))
        for i in _claims(counter, len(calls)):
            results[i] = _call(*calls[i])
        if children and idle is not None:
            idle()
    for proc, recv in children:
        try:
            got = recv.recv()
        except EOFError:
            got = None
        proc.join()
        for i, sol, stats in got or []:
            results[i] = (sol, stats)
        recv.close()
    for i, call in enumerate(calls):   # a failed child: solved here
        if i not in results:
            results[i] = _call(*call)
    return [results[i] for i in range(len(calls))]


__all__ = ["default_workers", "solve_all"]

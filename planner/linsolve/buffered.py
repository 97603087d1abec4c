"""A CasADi function called through its buffers: the arguments copied into arrays it reads in place.

CasADi's Python call (``f(x0=..., lbx=...)``) converts each NumPy argument into a ``DM`` and each
result back, element by element through its SWIG type maps. For the re-planner's IPOPT solver (100
Hermite-Simpson intervals among opponents: 1,806 variables, 4,598 rows) that conversion took about
1.5 ms of every call, measured with a solve stopped at its first iteration: 4.1 ms through the
keyword call against 2.6 ms through :meth:`casadi.Function.buffer`, the same solution to the last
bit. :class:`BufferedFunction` keeps one array per input and output, lets the function read and
write them in place, and copies its results out (the next call overwrites the arrays).
"""

from __future__ import annotations

import casadi as ca
import numpy as np


class BufferedFunction:
    """``function`` called with keyword arguments, through its buffers (see the module docstring).

    Parameters
    ----------
    function : casadi.Function
        Dense inputs and outputs (an ``nlpsol``'s are); the inputs not given in a call take
        ``function.default_in``.

    Notes
    -----
    A call returns a dict of NumPy arrays: each output of ``nnz`` values as an ``(nnz, 1)`` column
    (as ``DM.full()`` gives it), a single value as a ``numpy.float64``. The other attributes
    (``oracle`` ...) are the function's; :meth:`stats` is the last call's.
    """

    def __init__(self, function: ca.Function):
        self.function = function
        self.names_in = function.name_in()
        self.names_out = function.name_out()
        self._defaults = [float(function.default_in(i)) for i in range(function.n_in())]
        self._in = [np.empty(function.nnz_in(i)) for i in range(function.n_in())]
        self._out = [np.empty(function.nnz_out(i)) for i in range(function.n_out())]
        self._buffer, self._eval = function.buffer()
        for i, a in enumerate(self._in):
            self._buffer.set_arg(i, memoryview(a))
        for i, a in enumerate(self._out):
            self._buffer.set_res(i, memoryview(a))

    def __getattr__(self, name):
        return getattr(self.function, name)

    def stats(self) -> dict:
        """The statistics of the last call (the buffer's own memory, not the function's ordinary one)."""
        return self._buffer.stats()

    def _set(self, i: int, value) -> None:
        """Copy ``value`` (a scalar broadcasts) into input ``i``.

        Raises
        ------
        ValueError
            A size other than the input's (or 1).
        """
        a = np.asarray(value, dtype=float).ravel()
        target = self._in[i]
        if a.size != target.size and a.size != 1:
            raise ValueError(f"{self.names_in[i]}: {a.size} values for an input of {target.size}")
        target[...] = a

    def __call__(self, **arguments) -> dict:
        unknown = set(arguments) - set(self.names_in)
        if unknown:
            raise ValueError(f"unknown inputs {sorted(unknown)}; the function's are {self.names_in}")
        for i, name in enumerate(self.names_in):
            self._set(i, arguments.get(name, self._defaults[i]))
        self._eval()
        return {name: (np.float64(a[0]) if a.size == 1 else a.reshape(-1, 1).copy())
                for name, a in zip(self.names_out, self._out, strict=True)}


__all__ = ["BufferedFunction"]

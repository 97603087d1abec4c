"""A CasADi function called through its buffers gives what its keyword call gives."""

import casadi as ca
import numpy as np
import pytest

from planner.linsolve.buffered import BufferedFunction
from planner.linsolve.kkt import nlpsol


def _rosenbrock_on_a_disc():
    """min (1 - x)^2 + 100 (y - x^2)^2 subject to x^2 + y^2 <= r^2 (r a parameter), x >= lb."""
    z = ca.SX.sym("z", 2)
    r = ca.SX.sym("r")
    problem = {"x": z, "p": r, "f": (1 - z[0]) ** 2 + 100 * (z[1] - z[0] ** 2) ** 2,
               "g": z[0] ** 2 + z[1] ** 2 - r ** 2}
    opts = {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-10}}
    return ca.nlpsol("disc", "ipopt", problem, opts)


def test_same_solution_as_the_keyword_call():
    raw = _rosenbrock_on_a_disc()
    buffered = BufferedFunction(_rosenbrock_on_a_disc())
    args = {"x0": np.array([-1.0, 2.0]), "p": 1.0, "ubg": 0.0, "lbx": np.array([-5.0, -5.0])}
    want = raw(**args)
    got = buffered(**args)
    assert got["x"].shape == got["lam_x"].shape == (2, 1)     # columns, as DM.full() gives them
    assert isinstance(got["g"], np.float64) and isinstance(got["lam_g"], np.float64)  # single values
    for name in ("x", "lam_x", "lam_g", "g"):
        assert np.array_equal(np.ravel(got[name]), want[name].full().ravel())
    assert got["f"] == float(want["f"])
    assert buffered.stats()["return_status"] == raw.stats()["return_status"] == "Solve_Succeeded"
    # on the unit circle's boundary: the constraint is active, its multiplier positive
    assert np.hypot(*got["x"].ravel()) == pytest.approx(1.0, abs=1e-8)
    assert got["lam_g"] > 0


def test_results_are_copies_and_defaults_fill_the_rest():
    buffered = BufferedFunction(_rosenbrock_on_a_disc())
    first = buffered(x0=[0.0, 0.0], p=1.0, ubg=0.0)
    x_first = first["x"].copy()
    second = buffered(x0=[0.0, 0.0], p=0.5, ubg=0.0)   # a smaller disc: another optimum
    assert np.array_equal(first["x"], x_first)         # the first result was not overwritten
    assert np.hypot(*second["x"].ravel()) == pytest.approx(0.5, abs=1e-8)
    # lbg defaults to -inf (the constraint is one-sided); ubx to +inf
    unbounded = buffered(x0=[0.0, 0.0], p=10.0, ubg=0.0)
    assert np.allclose(unbounded["x"].ravel(), [1.0, 1.0], atol=1e-6)


def test_bad_arguments_name_the_input():
    buffered = BufferedFunction(_rosenbrock_on_a_disc())
    with pytest.raises(ValueError, match="x0: 3 values for an input of 2"):
        buffered(x0=[0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="unknown inputs \\['x_0'\\]"):
        buffered(x_0=[0.0, 0.0])


def test_nlpsol_buffers_only_when_asked():
    options = {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes"}}
    z = ca.SX.sym("z")
    problem = {"x": z, "f": (z - 3) ** 2}

    def build(o):
        return ca.nlpsol("q", "ipopt", problem, o)

    assert isinstance(nlpsol(build, options, buffered=True), BufferedFunction)
    plain = nlpsol(build, options)
    assert isinstance(plain, ca.Function)
    assert float(nlpsol(build, options, buffered=True)(x0=0.0)["x"]) == pytest.approx(float(plain(x0=0.0)["x"]))

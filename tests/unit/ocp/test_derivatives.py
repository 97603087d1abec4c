"""The NLP's assembled derivatives (:mod:`planner.ocp.derivatives`) against CasADi's own automatic
differentiation of the same graph and central finite differences, and a solve with them against
one without, on NLPs of every scheme, both voltage controls, the ``cones`` set, and a field
(waypoints, obstacles, per-segment rows) for a five-wheel robot built here."""

import math

import casadi as ca
import numpy as np
import pytest

from planner.ocp.derivatives import MappedCall, assembled_derivatives
from planner.ocp.transcription import Collocation
from planner.problem.frozen import BoundaryState
from planner.problem.layout import CircleObstacle, FieldLayout, KeepIn, PointAt, Segment, Waypoint
from planner.robot.model import Wheel
from planner.solve.compiled import Job, Planner
from planner.solve.options import SolverOptions


def _five_wheel_field(table3):
    """A five-wheel robot (uneven angles) through a waypoint past a circle, a turn-rate limit and a
    point-at segment: phase rows, node rows, obstacle rows."""
    r = table3.robot
    robot = r.replace(wheels=tuple(Wheel(a, r.wheel_distance_m, None) for a in (10, 80, 150, 220, 290)),
                      name="five-wheel test robot")
    layout = FieldLayout(waypoints=(Waypoint(x_m=0.1, y_m=0.5),),
                         obstacles=(CircleObstacle(center=(-0.6, -0.1), radius_m=0.2),),
                         keep_in=KeepIn(vertices=((-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0))),
                         segments=(Segment(index=0, max_omega_rad_s=2.0),
                                   Segment(index=1, point_at=PointAt(x_m=1.5, y_m=1.5, tolerance_rad=0.3))))
    rest = (0.0, 0.0, 0.0)
    return table3.replace(robot=robot, name="five-wheel field", field_layout=layout,
                          start=BoundaryState(pose=(-1.2, -1.0, 0.0), velocity=rest),
                          goal=BoundaryState(pose=(1.0, 1.2, 0.5), velocity=rest))


def _nlp(problem, method, constraints="full", control="ramp"):
    p = problem.with_settings(constraints=constraints, control=control)
    planner = Planner.for_problem(p)
    job = Job(planner, p)
    return planner.nlp(job.phased(method), job.constraints)


CASES = {
    "hermite_simpson ramp": (Collocation(24, 1, "hermite_simpson"), "full", "ramp"),
    "radau hold": (Collocation(12, 3, "radau"), "full", "hold"),
    "legendre ramp": (Collocation(10, 2, "legendre"), "full", "ramp"),
    "cones": (Collocation(12, 3, "radau"), "cones", "hold"),
}


def _reference(nlp):
    """CasADi's own Jacobian and Lagrangian Hessian of the NLP (directional derivatives through the graph)."""
    plain = ca.nlpsol("reference", "ipopt", nlp._nlp, {"print_time": False})
    return plain.get_function("nlp_jac_g"), plain.get_function("nlp_hess_l")


def _agree(nlp, seed=0):
    der = nlp.derivatives
    assert set(der) == {"jac_g", "hess_lag"}
    jac, hess = _reference(nlp)
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1.0, 1.0, nlp._nlp["x"].shape[0])
    p = np.full(nlp._nlp["p"].shape[1], 1.0 / nlp._nlp["p"].shape[1])
    lam = rng.standard_normal(nlp.ng)
    g1, J1 = (np.asarray(ca.DM(v).full()) for v in jac(x, p))
    g2, J2 = (np.asarray(ca.DM(v).full()) for v in der["jac_g"](x, p))
    H1 = np.asarray(ca.DM(hess(x, p, 0.7, lam)).full())
    H2 = np.asarray(ca.DM(der["hess_lag"](x, p, 0.7, lam)).full())
    assert np.array_equal(g1, g2)
    assert np.max(np.abs(J1 - J2)) <= 1e-10 * (1.0 + np.max(np.abs(J1)))
    assert np.max(np.abs(H1 - H2)) <= 1e-10 * (1.0 + np.max(np.abs(H1)))
    assert np.allclose(H2, np.triu(H2))          # the upper triangle IPOPT expects
    return der, x, p, J2


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_assembled_derivatives_equal_casadis(table3, case):
    """Jacobian and upper-triangular Lagrangian Hessian equal CasADi's own to 1e-10 at a random
    point, for each scheme, both voltage controls and the ``cones`` set."""
    method, constraints, control = CASES[case]
    _agree(_nlp(table3, method, constraints, control))


def test_assembled_derivatives_on_a_five_wheel_field(table3):
    """A multi-phase field NLP (waypoint, circle, keep-in, a per-segment turn-rate limit and a
    point-at segment) for a five-wheel robot: equal to CasADi's derivatives, and the Jacobian
    equals central finite differences of ``g`` along random directions."""
    p = _five_wheel_field(table3)
    nlp = _nlp(p, Collocation(20, 1, "hermite_simpson").with_phases((10, 10)))
    assert len(nlp.calls) > 1                    # per-segment rows are their own mapped call
    der, x, par, J = _agree(nlp, seed=3)
    g = ca.Function("g", [nlp._nlp["x"], nlp._nlp["p"]], [nlp._nlp["g"]])
    rng = np.random.default_rng(4)
    for _ in range(3):
        v = rng.standard_normal(len(x))
        eps = 1e-6
        fd = (np.asarray(g(x + eps * v, par)).ravel() - np.asarray(g(x - eps * v, par)).ravel()) / (2 * eps)
        assert np.max(np.abs(J @ v - fd)) <= 1e-5 * (1.0 + np.max(np.abs(fd)))


def test_a_row_nonlinear_in_a_mapped_output_falls_back():
    """When a row is nonlinear in a mapped output the assembly does not apply: ``{}`` (IPOPT then
    uses CasADi's own derivatives)."""
    a = ca.SX.sym("a", 2)
    base = ca.Function("f", [a], [ca.sin(a)])
    V = ca.MX.sym("V", 6)
    inp = ca.reshape(V, 2, 3)
    out = base.map(3)(inp)
    calls = (MappedCall(base=base, inputs=(inp,), outputs=(out,)),)
    linear = {"x": V, "p": ca.MX.sym("p", 0, 1), "f": ca.sum1(V), "g": ca.vec(out)}
    assert set(assembled_derivatives(linear, calls)) == {"jac_g", "hess_lag"}
    squared = dict(linear, g=ca.vec(out) ** 2)
    assert assembled_derivatives(squared, calls) == {}


@pytest.mark.slow
def test_a_solve_with_assembled_derivatives_gives_the_same_plan(table3):
    """Table III on 30 Hermite-Simpson intervals, one start, no refinement: the same duration (to
    1e-7 s) and the same verdict with the assembled derivatives as with CasADi's."""
    method = Collocation(30, 1, "hermite_simpson")
    plans = {flag: Planner.for_problem(table3, SolverOptions(assembled_derivatives=flag))
             .solve(table3, method=method, starts=1, refine=False) for flag in (False, True)}
    assert plans[True].verified == plans[False].verified
    assert math.isclose(plans[True].duration_s, plans[False].duration_s, abs_tol=1e-7)

"""FATROP against IPOPT on one stage-ordered NLP of the re-planner's kind, measured (not asserted).

The issue asks for FATROP (it ships with CasADi) to be measured as a re-planning solver. FATROP
needs the NLP in stage order (``s_0, u_0, s_1, u_1, ..., s_N``) with, per stage, the gap-closing
rows ``s_{k+1} - F(s_k, u_k)`` first and that stage's other rows after them; the package's
transcription stores its variables by kind, so this script builds such an NLP by hand from the
package's physics (``Robot.dynamics`` and ``Robot.traction_function``, nothing re-derived):

* stage state ``s_k = (x_k [6], h_k)``: the mesh state and the interval length [s] (``h_{k+1} = h_k``,
  a uniform mesh, so the duration is ``N h_0``);
* stage control ``u_k = (E_k [N wheels], x_mid [6], x_end [6])``: the held voltages and the
  Hermite-Simpson midpoint and end states; the gap ``s_{k+1} = (x_end, h_k)``;
* stage rows: the Hermite midpoint and Simpson defects, the traction of every wheel at the three
  points within ``(1 - friction margin - 0.005) mu m g / N`` (the re-planner's margin), the start
  state (stage 0) and the goal state (stage N); voltages within ``voltage_max_V``.

Both solvers solve this same NLP: cold from a straight-line guess, then ``--count`` updates of the
``goal_moves`` scenario of ``omniplan replan-bench`` (the goal walks by up to 0.3 m / 0.3 rad per
update within 0.6 of the problem's goal), each restarted from the previous primal-dual point.
Only the solve is timed (no check). The package's own ``Replanner`` (Hermite-Simpson, same mesh,
check on) runs the same goals as the reference of the same run.

With ``--hpipm-count K`` it also runs CasADi's ``sqpmethod`` with HPIPM (a structured, Riccati-based
QP interior point; the issue's "structured QP") on the first ``K`` goals, from IPOPT's cold point:
a full SQP (up to 30 steps) and a real-time iteration (one step per update), reporting the rows'
largest violation too (a real-time iteration's plan is not converged).

Run: ``python benchmarks/fatrop_compare.py [PROBLEM] [--intervals 100] [--count 200] [--fatrop-mu-init MU]
[--hpipm-count K] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import casadi as ca
import numpy as np

from planner import Replanner, load_problem
from planner.replan.solvers import WARM_IPOPT

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "problems" / "table3.yaml"
#: the re-planner's added traction margin (``Replanner(traction_margin=...)``)
TRACTION_MARGIN = 0.005


def stage_nlp(problem, N: int) -> dict:
    """The stage-ordered Hermite-Simpson NLP of ``problem`` on ``N`` uniform intervals.

    Returns
    -------
    dict
        ``nlp`` (CasADi ``{x, p, f, g}``, ``p`` = start and goal states (12,)), ``lbx, ubx, lbg, ubg``,
        ``structure`` (FATROP's ``N, nx, nu, ng``) and ``guess`` (a function of ``(start, goal, T)``).
    """
    robot = problem.robot
    f, trac, n = robot.dynamics, robot.traction_function, robot.wheel_count
    limit = (1.0 - problem.settings.margins.friction - TRACTION_MARGIN)
    P = ca.MX.sym("p", 12)
    S = [ca.MX.sym(f"s{k}", 7) for k in range(N + 1)]
    U = [ca.MX.sym(f"u{k}", n + 12) for k in range(N)]
    X, G, lbg, ubg = [], [], [], []

    def rows(expr, lo, hi):
        G.append(expr)
        lbg.extend(np.broadcast_to(lo, expr.shape[0]))
        ubg.extend(np.broadcast_to(hi, expr.shape[0]))

    for k in range(N):
        X += [S[k], U[k]]
        x, h = S[k][:6], S[k][6]
        E, xm, xe = U[k][:n], U[k][n:n + 6], U[k][n + 6:]
        rows(S[k + 1] - ca.vertcat(xe, h), 0.0, 0.0)                  # gap first
        if k == 0:
            rows(x - P[:6], 0.0, 0.0)
        fk, fm, fe = f(x, E), f(xm, E), f(xe, E)
        rows(xm - 0.5 * (x + xe) - h / 8 * (fk - fe), 0.0, 0.0)       # Hermite midpoint
        rows(xe - x - h / 6 * (fk + 4 * fm + fe), 0.0, 0.0)           # Simpson
        for q in (x, xm, xe):
            rows(trac(q, E) / robot.traction_limit_N, -limit, limit)
    X.append(S[N])
    rows(S[N][:6] - P[6:], 0.0, 0.0)
    inf, E_max = np.inf, robot.voltage_max_V
    lbx = ([-inf] * 6 + [1e-4] + [-E_max] * n + [-inf] * 12) * N + [-inf] * 6 + [1e-4]
    ubx = ([inf] * 6 + [1.0] + [E_max] * n + [inf] * 12) * N + [inf] * 6 + [1.0]
    structure = {"N": N, "nx": [7] * (N + 1), "nu": [n + 12] * N + [0],
                 "ng": [6 + 12 + 3 * n] + [12 + 3 * n] * (N - 1) + [6]}

    def guess(start, goal, T):
        out = []
        for k in range(N):
            a = k / N
            out += list((1 - a) * start + a * goal) + [T / N] + [0.0] * n
            out += list((1 - a - 0.5 / N) * start + (a + 0.5 / N) * goal)
            out += list((1 - a - 1 / N) * start + (a + 1 / N) * goal)
        return np.array(out + list(goal) + [T / N])

    return {"nlp": {"x": ca.vertcat(*X), "p": P, "f": N * S[0][6], "g": ca.vertcat(*G)},
            "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg, "structure": structure, "guess": guess}


def solvers(built: dict, tol: float = 1e-6, fatrop_mu_init: float | None = None) -> dict:
    """``{name: (cold, warm)}`` nlpsol functions of FATROP and IPOPT (both expanded to SX);
    ``fatrop_mu_init``: FATROP's initial barrier (default: its own).
    FATROP (this CasADi) has no warm-start option: its warm update is the call with ``x0, lam_x0, lam_g0``."""
    nlp = built["nlp"]
    fopts = {"print_level": 0, "tol": tol, **({} if fatrop_mu_init is None else {"mu_init": float(fatrop_mu_init)})}
    fatrop = ca.nlpsol("fatrop", "fatrop", nlp, {"expand": True, "structure_detection": "manual",
                                                 **built["structure"], "print_time": False,
                                                 "fatrop": fopts})
    base = {"print_level": 0, "sb": "yes", "tol": tol, "mumps_scaling": 0}   # sb: no banner on stdout (--json)
    ipopt = ca.nlpsol("ipopt", "ipopt", nlp, {"expand": True, "print_time": False, "ipopt": base})
    ipopt_warm = ca.nlpsol("ipopt_warm", "ipopt", nlp, {"expand": True, "print_time": False,
                                                         "ipopt": {**base, **WARM_IPOPT}})
    return {"fatrop": (fatrop, fatrop), "ipopt": (ipopt, ipopt_warm)}


def hpipm_solvers(built: dict, tol: float = 1e-6) -> dict:
    """``{name: sqpmethod}`` with HPIPM (a Riccati-based structured QP interior point) as the QP solver:
    ``sqp_hpipm`` iterates up to 30 SQP steps, ``rti_hpipm`` takes one step per update (a real-time
    iteration). The exact Hessian is regularized to be convex (``convexify_strategy`` ``regularize``)."""
    st = built["structure"]
    hp = {"iter_max": 50, "mode": "speed", **{k: 1e-7 for k in ("res_g_max", "res_b_max", "res_d_max", "res_m_max")}}
    qp = {"N": st["N"], "nx": st["nx"], "nu": st["nu"], "ng": st["ng"], "print_time": False,
          "error_on_fail": False, "hpipm": hp}
    out = {}
    for name, steps in (("sqp_hpipm", 30), ("rti_hpipm", 1)):
        out[name] = ca.nlpsol(name, "sqpmethod", built["nlp"], {
            "expand": True, "print_time": False, "print_header": False, "print_iteration": False,
            "print_status": False, "error_on_fail": False, "qpsol": "hpipm", "qpsol_options": qp,
            "convexify_strategy": "regularize", "convexify_margin": 1e-7, "max_iter": steps,
            "tol_pr": tol, "tol_du": tol})
    return out


def _violation(built: dict, g) -> float:
    """Largest constraint violation of a point's rows ``g`` (scaled rows, as in the NLP)."""
    g = np.asarray(g, float).ravel()
    return float(max(np.max(np.asarray(built["lbg"]) - g), np.max(g - np.asarray(built["ubg"])), 0.0))


def goals(problem, count: int, seed: int = 0) -> list:
    """The ``goal_moves`` walk: each goal pose the previous one plus U(-0.3, 0.3) per axis, kept
    within 0.6 of the problem's goal (m, m, rad); goal velocity the problem's."""
    rng = np.random.default_rng(seed)
    home = np.array(problem.goal.pose, float)
    g, out = home.copy(), []
    for _ in range(count):
        g = np.clip(g + rng.uniform(-0.3, 0.3, 3), home - 0.6, home + 0.6)
        out.append(np.concatenate([g, problem.goal.velocity]))
    return out


def _summary(ms: list, its: list, durations: list, ok: list, violations: list | None = None) -> dict:
    a = np.asarray(ms)
    extra = {} if violations is None else {"max_violation": float(np.max(violations)),
                                           "median_violation": float(np.median(violations))}
    return {**extra, "p50_ms": float(np.median(a)), "p90_ms": float(np.percentile(a, 90)),
            "p99_ms": float(np.percentile(a, 99)), "max_ms": float(a.max()),
            "iterations_median": float(np.median(its)), "ms_per_iteration": float(a.sum() / max(sum(its), 1)),
            "converged_fraction": float(np.mean(ok)), "durations_s": durations}


def _walk(solver, point, built: dict, start, walk, keep_own: bool) -> dict:
    """``solver`` over the goals of ``walk`` from the primal-dual ``point``: each update restarts from
    the previous converged point (``keep_own``: from the previous iterate, converged or not)."""
    bounds = {k: built[k] for k in ("lbx", "ubx", "lbg", "ubg")}
    ms, its, durations, ok, viol = [], [], [], [], []
    for g in walk:
        t = time.perf_counter()
        s2 = solver(x0=point[0], lam_x0=point[1], lam_g0=point[2], p=np.concatenate([start, g]), **bounds)
        ms.append(1e3 * (time.perf_counter() - t))
        st = solver.stats()
        its.append(int(st["iter_count"]))
        ok.append(bool(st["success"]))
        viol.append(_violation(built, s2["g"]))
        durations.append(float(s2["f"]) if st["success"] or keep_own else float("nan"))
        if st["success"] or keep_own:
            point = (s2["x"], s2["lam_x"], s2["lam_g"])
    return _summary(ms, its, durations, ok, viol)


def run(problem, intervals: int, count: int, fatrop_mu_init: float | None = None, hpipm_count: int = 0) -> dict:
    """Cold solve and ``count`` warm updates per solver, and the package's Replanner on the same goals;
    with ``hpipm_count``, that many updates of :func:`hpipm_solvers` from IPOPT's cold point."""
    built = stage_nlp(problem, intervals)
    start = np.array(problem.start.pose + problem.start.velocity, float)
    goal0 = np.array(problem.goal.pose + problem.goal.velocity, float)
    walk = goals(problem, count)
    bounds = {k: built[k] for k in ("lbx", "ubx", "lbg", "ubg")}
    out = {}
    for name, (cold, warm) in solvers(built, fatrop_mu_init=fatrop_mu_init).items():
        t = time.perf_counter()
        sol = cold(x0=built["guess"](start, goal0, 6.0), p=np.concatenate([start, goal0]), **bounds)
        st = cold.stats()
        row = {"cold_ms": 1e3 * (time.perf_counter() - t), "cold_iterations": int(st["iter_count"]),
               "cold_duration_s": float(sol["f"]), "cold_converged": bool(st["success"])}
        point = (sol["x"], sol["lam_x"], sol["lam_g"])
        out[name] = {**row, **_walk(warm, point, built, start, walk, keep_own=False)}
        if name == "ipopt":
            ipopt_point = point
    if hpipm_count:
        for name, solver in hpipm_solvers(built).items():
            out[name] = _walk(solver, ipopt_point, built, start, walk[:hpipm_count], keep_own=True)
            i = np.array(out["ipopt"]["durations_s"][:hpipm_count])
            out[name]["duration_over_ipopt_median"] = float(np.nanmedian(np.array(out[name].pop("durations_s")) / i))
    rp = Replanner(problem, intervals=intervals, degree=1, scheme="hermite_simpson")
    ms, its, durations, ok = [], [], [], []
    for g in walk:
        plan = rp.update(goal={"x": g[0], "y": g[1], "phi": g[2]})
        ms.append(1e3 * plan.timings_s.get("solve", plan.solve_time_s))
        its.append(plan.iterations)
        ok.append(plan.verified)
        durations.append(plan.duration_s)
    out["kkt"] = kkt_factorization(rp)
    out["replanner"] = {"note": "package Replanner, Hermite-Simpson, solve time only (check excluded), "
                                "converged_fraction = verified fraction", **_summary(ms, its, durations, ok)}
    f, i = np.array(out["fatrop"]["durations_s"]), np.array(out["ipopt"]["durations_s"])
    both = np.isfinite(f) & np.isfinite(i)
    out["fatrop_over_ipopt_duration"] = {"median": float(np.median(f[both] / i[both])) if both.any() else None,
                                         "max": float(np.max(f[both] / i[both])) if both.any() else None}
    for name in ("fatrop", "ipopt", "replanner"):
        out[name].pop("durations_s")
    return {"problem": problem.name, "intervals": intervals, "count": count, "fatrop_mu_init": fatrop_mu_init,
            "machine": platform.machine(),
            "python": platform.python_version(), "casadi": ca.__version__, **out}


def kkt_factorization(rp, repeat: int = 20) -> dict:
    """Factorization times [ms] of one IPOPT-like KKT matrix of the re-planner's own NLP.

    ``[[H + D, J^T], [J, -1e-8 I]]`` at the re-planner's current point (``H`` the Lagrangian's
    Hessian, ``J`` the constraint Jacobian, ``D`` a positive diagonal standing in for the barrier
    terms), factorized by CasADi's MUMPS (what IPOPT uses) and by CasADi's own sparse LDL^T
    (no pivoting: fine for this quasi-definite matrix, not a drop-in for IPOPT, which also needs
    the inertia).
    """
    solver = rp._warm
    x, _, lam_g = rp._point
    p = np.full(solver.size_in(1), 1.0 / rp.method.intervals)     # uniform mesh fractions
    J = ca.DM(solver.get_function("nlp_jac_g")(x, p)[1])
    H = ca.DM(solver.get_function("nlp_hess_l")(x, p, 1.0, lam_g))
    H = H + ca.triu(H, False).T                          # IPOPT's Hessian is the upper triangle
    n, m = J.shape[1], J.shape[0]
    D = ca.DM(np.random.default_rng(0).uniform(1.0, 2.0, n))
    K = ca.blockcat([[H + ca.diag(D), J.T], [J, -1e-8 * ca.DM.eye(m)]])
    out = {"kkt_rows": int(K.shape[0]), "kkt_nonzeros": int(K.nnz())}
    for plugin in ("mumps", "ldl"):
        lin = ca.Linsol("kkt", plugin, K.sparsity())
        lin.sfact(K)
        t = time.perf_counter()
        for _ in range(repeat):
            lin.nfact(K)
        out[f"{plugin}_factorization_ms"] = 1e3 * (time.perf_counter() - t) / repeat
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("problem", nargs="?", default=str(DEFAULT))
    ap.add_argument("--intervals", type=int, default=100)
    ap.add_argument("--count", type=int, default=200)
    ap.add_argument("--fatrop-mu-init", type=float, default=None, help="FATROP's initial barrier (default: its own)")
    ap.add_argument("--hpipm-count", type=int, default=0,
                    help="also run sqpmethod with HPIPM (full SQP and one real-time iteration) on this many updates")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = ap.parse_args(argv)
    res = run(load_problem(args.problem), args.intervals, args.count, args.fatrop_mu_init, args.hpipm_count)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"{res['problem']}, {res['intervals']} intervals, {res['count']} updates ({res['machine']}, "
          f"Python {res['python']}, CasADi {res['casadi']})")
    for name in ("fatrop", "ipopt", "replanner", "sqp_hpipm", "rti_hpipm"):
        if name not in res:
            continue
        r = res[name]
        cold = f"cold {r['cold_ms']:.0f} ms / {r['cold_iterations']} it; " if "cold_ms" in r else ""
        print(f"  {name:9s} {cold}warm p50 {r['p50_ms']:.1f} p90 {r['p90_ms']:.1f} p99 {r['p99_ms']:.1f} ms, "
              f"{r['iterations_median']:.0f} it, {r['ms_per_iteration']:.2f} ms/it, "
              f"converged {100 * r['converged_fraction']:.1f} %"
              + (f", largest row violation {r['max_violation']:.2g}" if "max_violation" in r else "")
              + (f", duration / IPOPT {r['duration_over_ipopt_median']:.4f}"
                 if "duration_over_ipopt_median" in r else ""))
    k = res["kkt"]
    print(f"  KKT of the re-planner's NLP ({k['kkt_rows']} rows, {k['kkt_nonzeros']} nonzeros): factorization "
          f"MUMPS {k['mumps_factorization_ms']:.2f} ms, CasADi LDL {k['ldl_factorization_ms']:.2f} ms")
    d = res["fatrop_over_ipopt_duration"]
    print(f"  FATROP / IPOPT duration: median {d['median']}, max {d['max']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

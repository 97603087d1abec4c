"""The re-planner's check compiled to machine code gives the interpreter's numbers and writes nothing
where the program runs."""

import numpy as np

from planner.replan.check import MeshCheck


def test_the_compiled_check_is_the_interpreted_one(table3, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    robot = table3.robot
    vm = MeshCheck(robot, 20, 5, backend="rk4")
    jit = MeshCheck(robot, 20, 5, backend="rk4", jit=True)
    assert list(tmp_path.iterdir()) == []
    rng = np.random.default_rng(4)
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.02, 0.08, 20))])
    U = rng.uniform(-robot.voltage_max_V, robot.voltage_max_V, (20, robot.wheel_count))
    x0 = np.array([0.1, -0.2, 0.3, 0.5, -0.2, 1.0])
    a, b = vm.run(x0, times, U), jit.run(x0, times, U)
    if jit.jit:                     # a machine without a C compiler keeps the interpreter
        assert np.abs(a.states - b.states).max() < 1e-12
        assert np.abs(a.traction_N - b.traction_N).max() < 1e-9
    longer = jit.with_intervals(30)
    times30 = np.concatenate([times, times[-1] + np.cumsum(np.full(10, 0.05))])
    U30 = np.vstack([U, U[:10]])
    c = longer.run(x0, times30, U30)
    assert np.abs(c.states[: len(a.states)] - a.states).max() < 1e-12   # the first 20 intervals are the same

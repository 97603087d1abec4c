"""The closed loop: the paper's controller (Figures 3-4) on the slipping plant, with saturation.

The controller (Section 2.2)
----------------------------
Every control period ``dt`` (1 kHz by default) the controller, as in Figures 3 and 4:

1. compares the commanded pose ``p_ref(t)`` with the measured pose ``p_meas`` (machine vision;
   optionally delayed and noisy, :class:`~planner.sim.settings.SimulationSettings`) and runs an
   independent PI loop per world axis ``x, y, phi`` ("PID with zero D"):
   ``v_cmd = v_ref(t) + K_p,pose (p_ref - p_meas) + K_i,pose * integral(p_ref - p_meas)``
   -- the reference's world velocity ``v_ref`` is the feed-forward;
2. inverse kinematics at the measured heading: ``w_cmd = robot.wheel_speeds(R(phi_meas)^T v_cmd)``
   (``J / r``, N wheel speeds);
3. a PI loop per wheel on the wheel speed (encoders, exact):
   ``E = E_ff + K_p,w (w_cmd - w) + K_i,w * integral(w_cmd - w)``, ``E_ff`` the optional
   feed-forward voltage (:attr:`ControllerGains.voltage_feedforward`, off by default: the
   paper's Figure 3 has none);
4. saturation ``|E_i| <= e`` with clamping anti-windup: a wheel integrator stops integrating
   while its voltage is saturated in the direction its error pushes; the pose integrators stop
   while any wheel is saturated.

The plant (:class:`~planner.sim.plant.SlipPlant`) integrates the body and the wheels apart, so
that a wheel can slip. Everything is deterministic; noise comes from a seeded generator.
"""

from __future__ import annotations

import math

import numpy as np

from planner.robot.model import HEADING, POSE, STATE_DIM, TWIST, Robot, to_body, to_world
from planner.sim.gains import ControllerGains
from planner.sim.plant import SlipPlant
from planner.sim.reference import feedforward_voltages, reference_duration_s, reference_on_grid
from planner.sim.result import SimulationResult, robot_limits
from planner.sim.settings import SimulationError, SimulationSettings


class PIController:
    """The cascade of Figures 3-4 with its integrators (one instance per run).

    Parameters
    ----------
    robot : Robot
    gains : ControllerGains
    wheel_integral_V : ndarray, shape (N,)
        Initial wheel integrator state times ``K_i,w`` [V] (a bumpless start holds the voltage
        that keeps the initial wheel speeds).
    dt_s : float
        Control period [s].
    """

    def __init__(self, robot: Robot, gains: ControllerGains, wheel_integral_V: np.ndarray, dt_s: float):
        self.wheel_speeds = robot.wheel_speeds                           # inverse kinematics (J / r)
        self.e_max = robot.voltage_max_V
        #: a current-limited driver: ``|E - k_E n w| <= R current_max`` [V] about the back-EMF (None: none)
        self.current_room_V = (None if robot.current_max_A is None
                               else robot.resistance_ohm * robot.current_max_A)
        self.emf_V_s_rad = robot.back_emf_V_s_rad * robot.gear_ratio
        self.robot = robot
        self.battery = robot.has_battery
        self.kp_pose = [float(k) for k in gains.pose_kp_1_s]             # [1/s]
        self.ki_pose = [float(k) for k in gains.pose_ki_1_s2]            # [1/s^2]
        self.kpw, self.kiw = gains.wheel_kp_V_s_rad, gains.wheel_ki_V_rad
        self.dt = float(dt_s)
        self.I_pose = [0.0, 0.0, 0.0]                                    # [m s, m s, rad s]
        self.I_w = (np.asarray(wheel_integral_V, float) / self.kiw if self.kiw > 0
                    else np.zeros(robot.wheel_count))                    # [rad]

    def update(self, ref_pose, ref_velocity, measured_pose, w, E_ff):
        """One control period: the voltages to apply.

        Parameters
        ----------
        ref_pose, ref_velocity : sequence of 3 float
            Commanded world pose [m, m, rad] and velocity [m/s, m/s, rad/s].
        measured_pose : sequence of 3 float
            What machine vision reports.
        w : ndarray, shape (N,)
            Wheel speeds (encoders) [rad/s].
        E_ff : ndarray, shape (N,)
            Feed-forward voltage [V].

        Returns
        -------
        E : ndarray, shape (N,)
            Saturated voltages [V]: within ``+-e`` and, with a current-limited driver, within
            ``R current_max`` of the back-EMF ``k_E n w`` (the driver limits the current).
        w_cmd : ndarray, shape (N,)
            Commanded wheel speeds [rad/s].
        saturated : ndarray of bool, shape (N,)
        """
        # pose loops (three world axes, plain floats): v_cmd = v_ref + Kp e + Ki int(e)
        e = [ref_pose[0] - measured_pose[0], ref_pose[1] - measured_pose[1],
             (ref_pose[2] - measured_pose[2] + math.pi) % (2.0 * math.pi) - math.pi]
        kp, ki, Ip = self.kp_pose, self.ki_pose, self.I_pose
        vx, vy, vf = (ref_velocity[i] + kp[i] * e[i] + ki[i] * Ip[i] for i in range(3))
        # inverse kinematics at the measured heading: w_cmd = (J/r) R^T v_cmd
        c, s = math.cos(measured_pose[2]), math.sin(measured_pose[2])
        w_cmd = self.wheel_speeds(np.array([c * vx + s * vy, -s * vx + c * vy, vf]))
        # wheel PI loops, saturation |E| <= e, clamping anti-windup
        ew = w_cmd - w
        eu = E_ff + self.kpw * ew + self.kiw * self.I_w
        E = np.minimum(np.maximum(eu, -self.e_max), self.e_max)
        if self.current_room_V is not None:   # the driver holds the current: E within R I_max of the back-EMF
            emf = self.emf_V_s_rad * w
            E = np.minimum(np.maximum(E, emf - self.current_room_V), emf + self.current_room_V)
        if self.battery:                      # no more than the sagging bus (its power from the clamped E, twice)
            for _ in range(2):
                bus = float(self.robot.bus_voltage_V(self.robot.electrical_power_W(w, E)))
                bus = bus if math.isfinite(bus) else 0.5 * self.robot.battery_voltage_V
                E = np.minimum(np.maximum(E, -bus), bus)
        saturated = E != eu
        if np.count_nonzero(saturated):
            # a clamped wheel integrates only an error that pulls it back inside (E - eu has the clamp's side)
            self.I_w += np.where(~saturated | (ew * (E - eu) >= 0.0), ew * self.dt, 0.0)
        else:
            self.I_w += ew * self.dt
            self.I_pose = [Ip[i] + e[i] * self.dt for i in range(3)]
        return E, w_cmd, saturated


def _initial_state(reference_pose, reference_velocity, initial_state) -> np.ndarray:
    """The model state (6,) to start from: the given one, else the reference's at ``t = 0``."""
    if initial_state is None:
        return np.concatenate([reference_pose, to_body(reference_pose[HEADING], reference_velocity)])
    x0 = np.asarray(initial_state, float)
    if x0.shape != (STATE_DIM,) or not np.isfinite(x0).all():
        raise SimulationError(f"initial_state needs {STATE_DIM} finite values "
                              f"(x, y, phi, vx_body, vy_body, omega), got {initial_state!r}")
    return x0


def _measurements(settings: SimulationSettings, n: int):
    """Pose delay [periods] and the noise on each measurement, shape (n, 3) [m, m, rad] or None."""
    delay = int(round(settings.pose_delay_s * settings.rate_hz))
    std = np.asarray(settings.pose_noise_std, float)
    noise = np.random.default_rng(settings.seed).standard_normal((n, 3)) * std if std.any() else None
    return delay, noise


def _run(plant: SlipPlant, ctrl: PIController, ref, E_ff, z0, settings: SimulationSettings, hook=None) -> dict:
    """The loop over the control instants; histories as arrays (keys: the result's fields).

    ``hook`` (optional, e.g. :class:`planner.sim.replan.ReplanHook`): before the controller runs
    at instant ``k``, if ``hook.due(k)``, ``hook.update(k, measured_pose, wheel_speeds, ref_pose,
    ref_velocity, E_ff)`` may rewrite the rows ``k:`` of the reference (lists of ``[x, y, phi]``
    lists) and of ``E_ff`` (ndarray, (n, N)) in place; the histories then also hold the reference
    as run (``reference_pose``, ``reference_velocity``). Without a hook nothing changes.
    """
    n, N = len(ref.t), plant.wheel_count
    Z = np.empty((n, STATE_DIM + N))
    WC, U, TR, SV, PW, NL = (np.zeros((n, N)) for _ in range(6))
    SAT, SL = np.zeros((n, N), bool), np.zeros((n, N), bool)
    delay, noise = _measurements(settings, n)
    ref_pose, ref_vel = ref.pose.tolist(), ref.velocity.tolist()
    h, m = settings.dt_s / settings.substeps, settings.substeps
    z, slipping, direction = z0, np.zeros(N, bool), np.zeros(N)
    for k in range(n):
        Z[k] = z
        pm = Z[k - delay, POSE] if k >= delay else Z[0, POSE]
        pm = (pm + noise[k]).tolist() if noise is not None else pm.tolist()
        if hook is not None and hook.due(k):
            hook.update(k, pm, z[STATE_DIM:], ref_pose, ref_vel, E_ff)
        E, WC[k], SAT[k] = ctrl.update(ref_pose[k], ref_vel[k], pm, z[STATE_DIM:], E_ff[k])
        U[k] = E
        for j in range(m):
            out = plant.step(z, E, slipping, direction, h)
            z, slipping, direction = out.z, out.slipping, out.direction
            if j == 0:
                TR[k], SV[k], NL[k] = out.traction_N, out.slip_velocity_m_s, plant.loads_N
            if out.any_slipped:
                SL[k] |= out.slipped
                PW[k] += out.slip_power_W / m
        if not math.isfinite(z @ z):
            raise SimulationError(f"the simulation diverged at t = {ref.t[k]:.4f} s")
    hist = dict(pose=Z[:, POSE], velocity=to_world(Z[:, HEADING], Z[:, TWIST]), wheel_speeds_rad_s=Z[:, STATE_DIM:],
                wheel_speed_commands_rad_s=WC, voltages_V=U, saturated=SAT, traction_N=TR,
                slip_velocity_m_s=SV, slipping=SL, slip_power_W=PW,
                motor_currents_A=plant.robot.motor_currents_A(Z[:, STATE_DIM:], U), normal_loads_N=NL)
    if plant.robot.has_battery:
        hist["bus_voltage_V"] = plant.robot.bus_voltage_V(plant.robot.electrical_power_W(Z[:, STATE_DIM:], U))
    if hook is not None:   # the reference as the hook left it
        hist.update(reference_pose=np.array(ref_pose, float), reference_velocity=np.array(ref_vel, float))
    return hist


def prepare_run(robot: Robot, reference, gains: ControllerGains, settings: SimulationSettings, n: int,
                initial_state=None):
    """What :func:`_run` needs for ``n`` control instants along ``reference`` (shared by :func:`simulate`).

    Returns
    -------
    ref : Samples
        The reference on the grid ``k dt``, ``k < n`` (:func:`reference_on_grid`).
    E_ff : ndarray, shape (n, N)
        Feed-forward voltages [V] (zero unless ``gains.voltage_feedforward > 0``).
    plant : SlipPlant
    ctrl : PIController
        With the bumpless start's wheel integrators.
    z0 : ndarray, shape (6 + N,)
        Initial plant state, every wheel rolling.
    """
    dt = settings.dt_s
    ref = reference_on_grid(reference, np.arange(n) * dt)
    ff = gains.voltage_feedforward
    E_ff = ff * feedforward_voltages(robot, reference, ref) if ff > 0 else np.zeros((n, robot.wheel_count))
    x0 = _initial_state(ref.pose[0], ref.velocity[0], initial_state)
    # bumpless start: the wheel integrators hold the voltage that keeps the initial body velocity
    hold_V = (1.0 - ff) * robot.voltages(x0[TWIST], np.zeros(3))
    plant = SlipPlant(robot, settings.kinetic_friction, settings.slip)
    ctrl = PIController(robot, gains, hold_V, dt)
    return ref, E_ff, plant, ctrl, plant.rolling_state(x0)


def run_length(duration_s: float, settings: SimulationSettings) -> int:
    """Number of control instants that cover ``duration_s`` [s] plus ``settings.settle_s``."""
    return int(math.floor((duration_s + settings.settle_s) / settings.dt_s + 1e-9)) + 1


def simulate(robot: Robot, reference, gains: ControllerGains | None = None,
             settings: SimulationSettings | None = None, initial_state=None,
             label: str = "") -> SimulationResult:
    """Run the closed loop of Figures 3-4 along ``reference``.

    Parameters
    ----------
    robot : Robot
        Any number of wheels.
    reference : object
        Anything with ``duration_s`` [s] and ``sample(t) -> Samples`` (world pose, velocity,
        acceleration); a plan with ``times_s`` (K+1,) / ``voltages_V`` (K, N) also offers its
        feed-forward voltages. After ``duration_s`` the reference goes on at its final velocity,
        without acceleration (a rest-to-rest motion holds its goal pose).
    gains : ControllerGains, optional
        Default: :meth:`ControllerGains.design` of ``robot``.
    settings : SimulationSettings, optional
    initial_state : array_like, shape (6,), optional
        ``(x, y, phi, vx_body, vy_body, omega)`` [m, m, rad, m/s, m/s, rad/s], every wheel
        rolling; default: the reference's pose and velocity at ``t = 0``.
    label : str

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationError
        On a reference without a finite duration >= 0 or with non-finite samples, a bad
        initial state, or a diverging run.
    """
    gains = ControllerGains.design(robot) if gains is None else gains
    settings = SimulationSettings() if settings is None else settings
    T_ref = reference_duration_s(reference)
    dt = settings.dt_s
    n = run_length(T_ref, settings)
    ref, E_ff, plant, ctrl, z0 = prepare_run(robot, reference, gains, settings, n, initial_state)
    hist = _run(plant, ctrl, ref, E_ff, z0, settings)
    return SimulationResult(t_s=ref.t, reference_pose=ref.pose, reference_velocity=ref.velocity, **hist,
                            dt_s=dt, reference_duration_s=T_ref, gains=gains, settings=settings,
                            **robot_limits(robot), label=label)

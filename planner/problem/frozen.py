"""Robot descriptions and boundary-condition problems: plain frozen data, loaded from YAML.

A :class:`Problem` is pure data: the robot, the start and goal states, the baseline's limits and
the planner settings. The file formats are declared once, in :mod:`planner.problem.schema` (with their
defaults, ranges and units); the dataclasses here are built from the validated schema objects by
keyword and take their defaults from it. Reading (:mod:`planner.problem.yaml_read`) and validation
(:mod:`planner.problem.yaml_errors`) turn every failure into one :class:`~planner.errors.ProblemFileError`
naming the file, the key path and the reason.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path

import numpy as np

from planner.errors import InfeasibleProblem, ModelError, ProblemFileError
from planner.problem.layout import (
    CircleObstacle,
    FieldLayout,
    KeepIn,
    PointAt,
    PolygonObstacle,
    Segment,
    TimeWindow,
    Waypoint,
)
from planner.problem.schema import (
    BaselineSpec,
    MarginsSpec,
    PlannerSpec,
    ProblemFile,
    ReferenceSpec,
    RobotFile,
    StateSpec,
)
from planner.problem.yaml_errors import validate
from planner.problem.yaml_read import parse_yaml, read_yaml
from planner.robot.model import Robot

__all__ = [
    "Baseline", "BoundaryState", "Margins", "PlannerSettings", "Problem", "ProblemFile", "REFERENCE_FIGURES",
    "Reference", "RobotFile", "circle_obstacle", "goal_pose_array", "load_problem", "load_robot", "load_robot_file",
    "problem_paths", "require_boundaries", "robot_from_spec", "waypoint",
]

# the schema's defaults, the dataclasses' defaults
_BASELINE = BaselineSpec()
_MARGINS = MarginsSpec()
_PLANNER = PlannerSpec()

# ----------------------------------------------------------------------------- data classes


@dataclasses.dataclass(frozen=True)
class BoundaryState:
    """A world-frame pose and velocity.

    Attributes
    ----------
    pose : tuple of 3 float
        ``(x [m], y [m], phi [rad])``; ``phi`` is ``nan`` when :attr:`phi_free`.
    velocity : tuple of 3 float
        ``(xdot [m/s], ydot [m/s], phidot [rad/s])``, world frame.
    phi_free : bool
        The heading is left to the optimizer (goal only).
    """

    pose: tuple
    velocity: tuple
    phi_free: bool = False

    @property
    def speed_m_s(self) -> float:
        """Translational speed [m/s]."""
        return float(math.hypot(self.velocity[0], self.velocity[1]))

    @classmethod
    def from_spec(cls, spec: StateSpec) -> "BoundaryState":
        """From a validated ``start:`` / ``goal:`` (degrees and polar velocities converted)."""
        free = spec.phi == "free"
        phi = math.nan if free else (math.radians(spec.phi_deg) if spec.phi_deg is not None
                                     else float(spec.phi or 0.0))
        if spec.vx is not None or spec.vy is not None:
            vx, vy = float(spec.vx or 0.0), float(spec.vy or 0.0)
        else:
            speed = float(spec.speed or 0.0)
            heading = math.radians(spec.heading_deg) if spec.heading_deg is not None else float(spec.heading or 0.0)
            vx, vy = speed * math.cos(heading), speed * math.sin(heading)
        return cls(pose=(float(spec.x), float(spec.y), phi), velocity=(vx, vy, float(spec.omega)), phi_free=free)


@dataclasses.dataclass(frozen=True)
class Baseline:
    """Which baseline and its limits (``None``: the cones' own).

    Attributes
    ----------
    kind : str
        ``"cubic"`` or ``"trapezoid"``.
    v_max_m_s : float or None
        Speed limit [m/s].
    a_max_m_s2 : float or None
        Acceleration limit [m/s^2].
    """

    kind: str = _BASELINE.kind
    v_max_m_s: float | None = _BASELINE.v_max
    a_max_m_s2: float | None = _BASELINE.a_max

    @classmethod
    def from_spec(cls, spec: BaselineSpec) -> "Baseline":
        """From a validated ``baseline:``."""
        return cls(kind=spec.kind, v_max_m_s=spec.v_max, a_max_m_s2=spec.a_max)


@dataclasses.dataclass(frozen=True)
class Margins:
    """Fractions of each limit kept in reserve for feedback control (0 = none, dimensionless).

    The fields are those of :class:`planner.problem.schema.MarginsSpec`: ``voltage`` (of ``e``),
    ``friction`` (of ``mu m g / N``), ``wheel_speed`` (of ``u``), ``current`` (of the driver's
    ``current_max``).
    """

    voltage: float = _MARGINS.voltage
    friction: float = _MARGINS.friction
    wheel_speed: float = _MARGINS.wheel_speed
    current: float = _MARGINS.current

    @classmethod
    def from_spec(cls, spec: MarginsSpec) -> "Margins":
        """From a validated ``planner.margins:`` (same field names)."""
        return cls(**spec.model_dump())


@dataclasses.dataclass(frozen=True)
class PlannerSettings:
    """Planner settings of a problem (mesh, multi-start, constraint set, margins).

    The fields, their meaning and their ranges are those of :class:`planner.problem.schema.PlannerSpec`.
    """

    constraints: str = _PLANNER.constraints
    intervals: int = _PLANNER.intervals
    degree: int = _PLANNER.resolved_degree
    scheme: str = _PLANNER.scheme
    starts: int = _PLANNER.starts
    facets: int = _PLANNER.facets
    refine: bool = _PLANNER.refine
    control: str = _PLANNER.control
    smooth_V_s: float | None = _PLANNER.smooth
    margins: Margins = Margins()

    @classmethod
    def from_spec(cls, spec: PlannerSpec) -> "PlannerSettings":
        """From a validated ``planner:`` (same field names; ``smooth`` is ``smooth_V_s``)."""
        return cls(**spec.model_dump(exclude={"margins", "smooth", "degree"}), degree=spec.resolved_degree,
                   smooth_V_s=spec.smooth,
                   margins=Margins.from_spec(spec.margins))


@dataclasses.dataclass(frozen=True)
class Reference:
    """A tracking reference (``kind: circle``).

    Attributes
    ----------
    kind : str
    center : tuple of 2 float
        Centre [m].
    radius_m : float
        Radius [m].
    rate_rad_s : float
        Angular rate around the centre [rad/s].
    phi_rad : float
        Constant heading [rad].
    revolutions : float
        Number of laps.
    """

    kind: str
    center: tuple
    radius_m: float
    rate_rad_s: float
    phi_rad: float
    revolutions: float = 1.0

    @classmethod
    def from_spec(cls, spec: ReferenceSpec) -> "Reference":
        """From a validated ``reference:``."""
        return cls(kind=spec.kind, center=tuple(spec.center), radius_m=spec.radius, rate_rad_s=spec.rate,
                   phi_rad=spec.phi, revolutions=spec.revolutions)


@dataclasses.dataclass(frozen=True)
class Problem:
    """A boundary-condition problem: pure data, as loaded from YAML.

    Attributes
    ----------
    name, description : str
    robot : Robot
    start, goal : BoundaryState or None
    baseline : Baseline
    settings : PlannerSettings
        How to plan it (the file's ``planner:`` section).
    field : tuple ((x_min, x_max), (y_min, y_max)) [m] or None
    expect : str or None
        ``"verified"`` or ``"infeasible"``: what the regression suite should find.
    reference : Reference or None
    field_layout : FieldLayout
        Waypoints, obstacles, keep-in region and segment limits (:mod:`planner.problem.layout`); empty by default.
    path : str
        The file it came from ("" when built in code).
    robot_path : str
    """

    name: str
    robot: Robot
    start: BoundaryState | None
    goal: BoundaryState | None
    baseline: Baseline = Baseline()
    settings: PlannerSettings = PlannerSettings()
    field: tuple | None = None
    expect: str | None = None
    reference: Reference | None = None
    field_layout: FieldLayout = FieldLayout()
    description: str = ""
    path: str = ""
    robot_path: str = ""

    def replace(self, **changes) -> "Problem":
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def with_settings(self, **changes) -> "Problem":
        """A copy with some planner settings changed (keywords of :class:`PlannerSettings`)."""
        return dataclasses.replace(self, settings=dataclasses.replace(self.settings, **changes))

    @property
    def planner(self) -> PlannerSettings:
        """Deprecated name of :attr:`settings` (kept for one release)."""
        warnings.warn("Problem.planner is now Problem.settings", DeprecationWarning, stacklevel=2)
        return self.settings

    def with_planner(self, **changes) -> "Problem":
        """Deprecated name of :meth:`with_settings` (kept for one release)."""
        warnings.warn("Problem.with_planner is now Problem.with_settings", DeprecationWarning, stacklevel=2)
        return self.with_settings(**changes)


# ------------------------------------------------------------------------------ robot files


def robot_from_spec(spec: RobotFile) -> Robot:
    """Build a :class:`~planner.robot.model.Robot` from a validated robot file.

    Without ``wheels:`` the robot gets the paper's three wheels at ``body.wheel_distance``
    (resolved by :class:`~planner.robot.model.Robot`, so the explicit list of the same wheels gives an
    equal robot).
    """
    return Robot(
        name=spec.name,
        mass_kg=spec.body.mass, inertia_kg_m2=spec.body.inertia,
        wheel_distance_m=spec.body.wheel_distance, body_radius_m=spec.body.radius,
        com_height_m=spec.body.com_height, tip_margin=spec.body.tip_margin,
        wheels=spec.wheel_layout(),
        wheel_radius_m=spec.wheel.radius, wheel_inertia_kg_m2=spec.wheel.inertia,
        wheel_damping_N_m_s=spec.wheel.damping,
        motor_inertia_kg_m2=spec.motor.inertia, motor_damping_N_m_s=spec.motor.damping,
        gear_ratio=spec.motor.gear_ratio, resistance_ohm=spec.motor.resistance,
        torque_constant_N_m_A=spec.motor.torque_constant,
        back_emf_V_s_rad=spec.motor.back_emf_constant, voltage_max_V=spec.motor.voltage_max,
        wheel_speed_max_rad_s=spec.motor.wheel_speed_max, current_max_A=spec.motor.current_max,
        friction=spec.ground.friction, gravity_m_s2=spec.ground.gravity,
        **({} if spec.battery is None else {
            "battery_voltage_V": spec.battery.voltage, "battery_resistance_ohm": spec.battery.internal_resistance,
            "battery_current_max_A": spec.battery.current_max}),
    )


def load_robot_file(path, text: str | None = None) -> RobotFile:
    """Read and validate a robot YAML file (the raw, validated schema object).

    ``text``: the file's content, given (errors name ``path``); default: read from ``path``.

    Raises
    ------
    ProblemFileError
        On a missing file, a YAML syntax error or an invalid field (file, key path, reason).
    """
    path = Path(path)
    return validate(path, RobotFile, read_yaml(path) if text is None else parse_yaml(text, path))


def load_robot(path, text: str | None = None) -> Robot:
    """Load ``models/*.yaml`` into an immutable :class:`~planner.robot.model.Robot`.

    ``text``: the file's content, given (errors name ``path``); default: read from ``path``.

    Raises
    ------
    ProblemFileError
        On a missing file, a YAML syntax error or an invalid field (file, key path, reason).
    """
    path = Path(path)
    spec = load_robot_file(path, text)
    try:
        return robot_from_spec(spec)
    except ModelError as exc:  # the schema checks what the model does; kept as a safety net
        raise ProblemFileError(str(path), "wheels" if spec.wheels is not None and "wheel" in str(exc) else "",
                               str(exc)) from None


# ---------------------------------------------------------------------------- problem files


def _problem_robot(path: Path, spec: ProblemFile) -> tuple[Robot, Path]:
    """The robot a problem file names (relative to the problem file) and its resolved path."""
    if not spec.robot.strip():
        raise ProblemFileError(str(path), "robot", "is empty; expected the path of a robot file (models/*.yaml), "
                                                   "relative to the problem file")
    try:
        robot_path = (path.parent / spec.robot).resolve()
        exists = robot_path.is_file()
    except (OSError, ValueError) as exc:
        raise ProblemFileError(str(path), "robot", f"not a usable path {spec.robot!r}: {exc}") from None
    if not exists:
        what = "is a folder, not a robot file" if robot_path.is_dir() else "does not exist"
        raise ProblemFileError(str(path), "robot", f"robot file {spec.robot!r} {what} "
                                                   f"(looked for {robot_path})")
    try:
        return load_robot(robot_path), robot_path
    except ProblemFileError as exc:  # name the robot file, and say which problem uses it
        raise ProblemFileError(exc.path, exc.field, f"{exc.reason} (robot file of problem {path})") from None


def _window(spec) -> TimeWindow:
    """The time window of a ``goal:`` or waypoint entry."""
    return TimeWindow(not_before_s=None if spec.not_before_s is None else float(spec.not_before_s),
                      not_after_s=None if spec.not_after_s is None else float(spec.not_after_s))


def _radians(rad, deg) -> float | None:
    """An angle given in radians or in degrees (or neither: ``None``) [rad]."""
    return math.radians(deg) if deg is not None else None if rad is None else float(rad)


def waypoint(spec) -> Waypoint:
    """The :class:`Waypoint` of a validated ``waypoints:`` entry (:class:`~planner.problem.schema.WaypointSpec`)."""
    return Waypoint(x_m=float(spec.x), y_m=float(spec.y), phi_rad=_radians(spec.phi, spec.phi_deg), stop=spec.stop,
                    speed_m_s=None if spec.speed is None else float(spec.speed),
                    heading_rad=_radians(spec.heading, spec.heading_deg), tolerance_m=float(spec.tolerance),
                    window=_window(spec))


def circle_obstacle(spec) -> CircleObstacle:
    """The :class:`CircleObstacle` of a validated ``obstacles:`` entry with a circle (static or moving)."""
    def vector(v):
        return (0.0, 0.0) if v is None else (float(v.x), float(v.y))

    return CircleObstacle(center=(float(spec.circle.x), float(spec.circle.y)), radius_m=float(spec.circle.radius),
                          velocity_m_s=vector(spec.velocity), acceleration_m_s2=vector(spec.acceleration),
                          until_s=None if spec.until_s is None else float(spec.until_s))


def load_problem(path, text: str | None = None, robot_text: str | None = None,
                 robot_path="robot.yaml") -> Problem:
    """Load ``problems/*.yaml`` (and the robot it names, relative to the problem file).

    Parameters
    ----------
    path : str or Path
        The problem file (with ``text``: the name its errors give it).
    text : str, optional
        The problem file's content (YAML or JSON), given instead of read from ``path``.
    robot_text : str, optional
        The robot file's content, used instead of the file the problem's ``robot:`` names
        (its errors name ``robot_path``).
    robot_path : str or Path
        The robot's name with ``robot_text``.

    Raises
    ------
    ProblemFileError
        Naming the problem file (or the robot file), the key path and the reason.
    """
    path = Path(path)
    spec = validate(path, ProblemFile, read_yaml(path) if text is None else parse_yaml(text, path))
    if robot_text is None:
        robot, robot_path = _problem_robot(path, spec)
    else:
        robot = load_robot(robot_path, robot_text)

    def vertices(polygon):
        return tuple((float(x), float(y)) for x, y in polygon)

    field_layout = FieldLayout(
        waypoints=tuple(waypoint(w) for w in spec.waypoints),
        obstacles=tuple(PolygonObstacle(vertices=vertices(o.polygon)) if o.circle is None else circle_obstacle(o)
                        for o in spec.obstacles),
        keep_in=None if spec.keep_in is None else KeepIn(vertices=vertices(spec.keep_in.polygon)),
        segments=tuple(Segment(index=s.index, max_speed_m_s=s.max_speed, max_omega_rad_s=s.max_omega,
                               point_at=None if s.point_at is None else PointAt(
                                   x_m=float(s.point_at.x), y_m=float(s.point_at.y),
                                   tolerance_rad=math.radians(s.point_at.tolerance_deg)))
                       for s in sorted(spec.segments, key=lambda s: s.index)),
        goal_window=TimeWindow() if spec.goal is None else _window(spec.goal),
    )
    return Problem(
        name=spec.name, description=spec.description, robot=robot,
        start=None if spec.start is None else BoundaryState.from_spec(spec.start),
        goal=None if spec.goal is None else BoundaryState.from_spec(spec.goal),
        baseline=Baseline.from_spec(spec.baseline),
        settings=PlannerSettings.from_spec(spec.planner),
        field=None if spec.field is None else (tuple(spec.field.x), tuple(spec.field.y)),
        expect=None if spec.expect is None else spec.expect.status,
        reference=None if spec.reference is None else Reference.from_spec(spec.reference),
        field_layout=field_layout, path=str(path), robot_path=str(robot_path),
    )


def problem_paths(directory) -> list[Path]:
    """The problem files of a folder, sorted by name."""
    return sorted(Path(directory).glob("*.yaml"))


#: The paper's figure of each tracking reference kind (for messages).
REFERENCE_FIGURES = {"circle": "Figure 5"}


def require_boundaries(problem: Problem, purpose: str = "plan a motion between", use: str | None = None,
                       use_note: str = "") -> None:
    """Reject a problem without both a start and a goal (a tracking problem) before anything uses them.

    Parameters
    ----------
    problem : Problem
    purpose : str
        What needs the boundary states, for the message (``"plan a motion between"``).
    use : str, optional
        The command that takes the problem instead; default: ``omniplan simulate <file>`` (which
        executes a tracking reference).
    use_note : str
        Said after it (``"without --plan"``).

    Raises
    ------
    InfeasibleProblem
        Naming the problem, its reference (kind and figure), what it lacks and what takes it;
        ``details``: ``file``, ``where``, ``reason``, ``reference`` and ``use``.
    """
    if problem.start is not None and problem.goal is not None:
        return
    missing = " and ".join(w for w, b in (("start", problem.start), ("goal", problem.goal)) if b is None)
    where = problem.path or problem.name
    ref = problem.reference
    if ref is None:  # the schema forbids it; kept for problems built in code
        raise InfeasibleProblem(f"{problem.name}: the problem has no {missing} to {purpose}",
                                {"file": problem.path, "where": missing, "reason": "no boundary states"})
    figure = REFERENCE_FIGURES.get(ref.kind)
    kind = f"a {ref.kind} reference" + (f", {figure}" if figure else "")
    use = use or f"omniplan simulate {where}"
    raise InfeasibleProblem(
        f"{problem.name} is a tracking problem ({kind}): it has no start and goal to {purpose}; "
        f"`{use}`{' ' + use_note if use_note else ''} executes its reference",
        {"file": problem.path, "where": missing, "reason": "tracking problem", "reference": ref.kind, "use": use})


def goal_pose_array(problem: Problem) -> np.ndarray:
    """Goal pose as an array, shape (3,), with a free heading replaced by the start's."""
    g = np.array(problem.goal.pose, float)
    if problem.goal.phi_free:
        g[2] = problem.start.pose[2]
    return g

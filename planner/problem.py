"""Loading and validating robot descriptions and boundary-condition problems from YAML.

A :class:`Problem` is pure data: the robot, the start and goal states, the baseline's limits
and the planner settings. The schema is written with pydantic v2; every error becomes one
:class:`~planner.errors.ProblemFileError` naming the file, the key path and the reason.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, Strict, ValidationError, model_validator

from .errors import ModelError, ProblemFileError
from .model import Robot

# ----------------------------------------------------------------------------- schema


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


Positive = Field(gt=0)
NonNegative = Field(ge=0)

# Strict scalar types: no silent coercion of booleans or strings into numbers (``mass: true``,
# ``mass: "2"``), nor of numbers into booleans or integers; an int is still a valid float.
Num = Annotated[float, Strict()]
Int = Annotated[int, Strict()]
Bool = Annotated[bool, Strict()]
Str = Annotated[str, Strict()]


def _at(key: str, message: str) -> ValueError:
    """A model-validator error located at the sub-key ``key`` (see :func:`_first_error`)."""
    return ValueError(f"@{key}@ {message}")


class _Body(_Strict):
    mass: Num = Field(gt=0, description="m [kg]")
    inertia: Num = Field(gt=0, description="J [kg m^2]")
    wheel_distance: Num = Field(gt=0, description="L [m]")


class _Wheel(_Strict):
    radius: Num = Field(gt=0, description="r [m]")
    inertia: Num = Field(ge=0, description="J_L [kg m^2]")
    damping: Num = Field(0.0, ge=0, description="c_L [N m s]")


class _Motor(_Strict):
    inertia: Num = Field(ge=0, description="J_m [kg m^2]")
    damping: Num = Field(0.0, ge=0, description="c_m [N m s]")
    gear_ratio: Num = Field(gt=0, description="n")
    resistance: Num = Field(gt=0, description="R [ohm]")
    torque_constant: Num = Field(gt=0, description="k_M [N m/A]")
    back_emf_constant: Num = Field(gt=0, description="k_E [V s/rad]")
    voltage_max: Num = Field(gt=0, description="e [V]")
    wheel_speed_max: Num | None = Field(None, gt=0, description="u [rad/s]")


class _Ground(_Strict):
    friction: Num = Field(gt=0, le=2, description="mu")
    gravity: Num = Field(9.81, gt=0, description="g [m/s^2]")


class RobotFile(_Strict):
    """Schema of ``models/*.yaml``."""

    name: Str = "robot"
    body: _Body
    wheel: _Wheel
    motor: _Motor
    ground: _Ground
    controller: dict[Str, Num | list[Num]] | None = None


class _State(_Strict):
    x: Num = 0.0
    y: Num = 0.0
    phi: Num | Literal["free"] | None = None
    phi_deg: Num | None = None
    speed: Num | None = Field(None, ge=0)
    heading: Num | None = None
    heading_deg: Num | None = None
    vx: Num | None = None
    vy: Num | None = None
    omega: Num = 0.0

    @model_validator(mode="after")
    def _one_way_each(self):
        if self.phi is not None and self.phi_deg is not None:
            raise _at("phi_deg", "give phi or phi_deg, not both")
        if self.heading is not None and self.heading_deg is not None:
            raise _at("heading_deg", "give heading or heading_deg, not both")
        polar = self.speed is not None or self.heading is not None or self.heading_deg is not None
        cartesian = self.vx is not None or self.vy is not None
        if polar and cartesian:
            raise _at("vx" if self.vx is not None else "vy",
                      "give speed/heading or vx/vy, not both")
        if (self.heading is not None or self.heading_deg is not None) and self.speed is None:
            raise _at("heading" if self.heading is not None else "heading_deg",
                      "heading given without speed; add speed [m/s] (the heading is the direction of "
                      "the velocity) or remove the heading")
        return self


class _Baseline(_Strict):
    kind: Literal["cubic", "trapezoid"] = "cubic"
    v_max: Num | None = Field(None, gt=0, description="[m/s]; default: the Velocity Cone's D'")
    a_max: Num | None = Field(None, gt=0, description="[m/s^2]; default: the No-Slip Cone's D'")


class _Margins(_Strict):
    voltage: Num = Field(0.0, ge=0, lt=1)
    friction: Num = Field(0.0, ge=0, lt=1)
    wheel_speed: Num = Field(0.0, ge=0, lt=1)


class _Planner(_Strict):
    constraints: Literal["full", "cones", "no_slip_off"] = "full"
    intervals: Int = Field(40, ge=4, le=2000)
    degree: Int = Field(3, ge=1, le=9)
    scheme: Literal["radau", "legendre", "hermite_simpson"] = "radau"
    starts: Int = Field(3, ge=1, le=20)
    facets: Int = Field(16, ge=8, le=512)
    refine: Bool = True
    margins: _Margins = _Margins()


class _Field(_Strict):
    x: tuple[Num, Num]
    y: tuple[Num, Num]

    @model_validator(mode="after")
    def _ordered(self):
        for k in ("x", "y"):
            lo, hi = getattr(self, k)
            if not lo < hi:
                raise _at(k, f"expected [min, max] with min < max, got [{lo}, {hi}]")
        return self


class _Expect(_Strict):
    status: Literal["verified", "infeasible"]


class _Reference(_Strict):
    kind: Literal["circle"]
    center: tuple[Num, Num]
    radius: Num = Field(gt=0)
    rate: Num = Field(description="[rad/s]")
    phi: Num = 0.0
    revolutions: Num = Field(1.0, gt=0)


class ProblemFile(_Strict):
    """Schema of ``problems/*.yaml``."""

    name: Str
    description: Str = ""
    robot: Str
    start: _State | None = None
    goal: _State | None = None
    baseline: _Baseline = _Baseline()
    planner: _Planner = _Planner()
    field: _Field | None = None
    expect: _Expect | None = None
    reference: _Reference | None = None

    @model_validator(mode="after")
    def _has_boundaries(self):
        if self.reference is None and (self.start is None or self.goal is None):
            raise _at("start" if self.start is None else "goal",
                      "required field is missing: a problem needs start and goal (or a tracking reference)")
        if self.start is not None and self.start.phi == "free":
            raise _at("start.phi", "the start heading cannot be free (only goal.phi may be 'free'); "
                                   "give a number [rad] or phi_deg")
        return self


# ----------------------------------------------------------------------- data classes


@dataclasses.dataclass(frozen=True)
class BoundaryState:
    """A world-frame pose and velocity.

    Attributes
    ----------
    pose : tuple of 3 float
        ``(x [m], y [m], phi [rad])``; ``phi`` is ``nan`` when :attr:`phi_free`.
    velocity : tuple of 3 float
        ``(xdot [m/s], ydot [m/s], phidot [rad/s])``.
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


@dataclasses.dataclass(frozen=True)
class Baseline:
    """Which baseline and its limits (``None``: the cones' own)."""

    kind: str = "cubic"
    v_max_m_s: float | None = None
    a_max_m_s2: float | None = None


@dataclasses.dataclass(frozen=True)
class Margins:
    """Fractions of each limit kept in reserve for feedback control (0 = none)."""

    voltage: float = 0.0
    friction: float = 0.0
    wheel_speed: float = 0.0


@dataclasses.dataclass(frozen=True)
class PlannerSettings:
    """Planner settings of a problem (mesh, multi-start, constraint set, margins)."""

    constraints: str = "full"
    intervals: int = 40
    degree: int = 3
    scheme: str = "radau"
    starts: int = 3
    facets: int = 16
    refine: bool = True
    margins: Margins = Margins()


@dataclasses.dataclass(frozen=True)
class Reference:
    """A tracking reference (``kind: circle``): centre [m], radius [m], rate [rad/s], phi [rad]."""

    kind: str
    center: tuple
    radius_m: float
    rate_rad_s: float
    phi_rad: float
    revolutions: float = 1.0


@dataclasses.dataclass(frozen=True)
class Problem:
    """A boundary-condition problem: pure data, as loaded from YAML.

    Attributes
    ----------
    name, description : str
    robot : Robot
    start, goal : BoundaryState or None
    baseline : Baseline
    planner : PlannerSettings
    field : tuple ((x_min, x_max), (y_min, y_max)) [m] or None
    expect : str or None
        ``"verified"`` or ``"infeasible"``: what the regression suite should find.
    reference : Reference or None
    path : str
        The file it came from ("" when built in code).
    robot_path : str
    """

    name: str
    robot: Robot
    start: BoundaryState | None
    goal: BoundaryState | None
    baseline: Baseline = Baseline()
    planner: PlannerSettings = PlannerSettings()
    field: tuple | None = None
    expect: str | None = None
    reference: Reference | None = None
    description: str = ""
    path: str = ""
    robot_path: str = ""

    def replace(self, **changes) -> "Problem":
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def with_planner(self, **changes) -> "Problem":
        """A copy with some planner settings changed."""
        return dataclasses.replace(self, planner=dataclasses.replace(self.planner, **changes))


# ------------------------------------------------------------------------------ loading


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing a key given twice in one mapping (PyYAML keeps the last)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=deep)
                try:
                    duplicate = key in seen
                    seen.add(key)
                except TypeError:  # unhashable: the base class reports it
                    continue
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        "while constructing a mapping", node.start_mark,
                        f"duplicate key {key!r} (each key may appear once per mapping)", key_node.start_mark)
        return super().construct_mapping(node, deep=deep)


# YAML 1.1 (PyYAML) reads ``1e-3`` -- an exponent without a dot -- as a string; read it as a
# number, as YAML 1.2 does (the strict schema would otherwise reject it as "not a number").
_UniqueKeyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"))


def _read_yaml(path: Path) -> object:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ProblemFileError(str(path), "", "file not found") from None
    except IsADirectoryError:
        raise ProblemFileError(str(path), "", "is a folder, expected a YAML file") from None
    except UnicodeDecodeError as exc:
        raise ProblemFileError(str(path), "", f"not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None
    except (OSError, ValueError) as exc:
        raise ProblemFileError(str(path), "", f"cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        kind = "YAML error" if "duplicate key" in problem else "YAML syntax error"
        raise ProblemFileError(str(path), "", f"{kind} at {where}{problem}") from None
    except RecursionError:
        raise ProblemFileError(str(path), "", "YAML nested too deeply") from None


def _submodel(ann) -> type[BaseModel] | None:
    for cand in (ann, *getattr(ann, "__args__", ())):
        if isinstance(cand, type) and issubclass(cand, BaseModel):
            return cand
    return None


def _field_at(model: type[BaseModel], loc: tuple):
    """``(schema model, FieldInfo)`` of the field at ``loc`` (a cleaned key path), or ``(model, None)``."""
    cls, info = model, None
    for i, key in enumerate(loc):
        if cls is None or not isinstance(key, str):
            return None, None
        info = cls.model_fields.get(key)
        if info is None:
            return cls, None
        if i < len(loc) - 1:
            cls = _submodel(info.annotation)
    return cls, info


def _fields_at(model: type[BaseModel], loc: tuple) -> list[str]:
    """Field names allowed at ``loc`` (a cleaned key path) within ``model``."""
    cls = model
    for key in loc:
        if cls is None or not isinstance(key, str) or key not in cls.model_fields:
            return []
        cls = _submodel(cls.model_fields[key].annotation)
    return list(cls.model_fields) if cls is not None else []


def _data_loc(data: object, loc: tuple, keep_last: bool) -> tuple:
    """The part of a pydantic error location that are real keys of ``data``.

    Pydantic inserts the names of union members and validators (``float``, ``list[float]``,
    ``literal['free']``, ``function-after[...]``) into its locations; they are dropped by walking
    the data. ``keep_last`` keeps a final key absent from the data (a missing field).
    """
    out, cur = [], data
    for i, key in enumerate(loc):
        if isinstance(cur, dict) and key in cur:
            out.append(key)
            cur = cur[key]
        elif isinstance(cur, (list, tuple)) and isinstance(key, int) and 0 <= key < len(cur):
            out.append(key)
            cur = cur[key]
        elif keep_last and i == len(loc) - 1:
            out.append(key)
        # else: a union member's or validator's name; the data stays where it is
    return tuple(out)


def _dotted(loc: tuple) -> str:
    s = ""
    for p in loc:
        s += f"[{p}]" if isinstance(p, int) else (f".{p}" if s else str(p))
    return s


def _describe(value: object) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, bool):
        return f"the boolean {value!r}"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _first_error(path: Path, model: type[BaseModel], exc: ValidationError, data: object = None) -> ProblemFileError:
    # group the branches of a union (same key path) into one error
    groups: dict = {}
    for err in exc.errors():
        keep_last = err["type"] in ("missing", "extra_forbidden")
        loc = _data_loc(data, tuple(err["loc"]), keep_last) if data is not None else tuple(err["loc"])
        groups.setdefault(loc, []).append(err)
    # an unknown key usually explains a 'missing' one (a typo): report it first; a union branch
    # rejecting a whole list or mapping is less telling than the error inside it
    items = sorted(groups.items(), key=lambda kv: (kv[1][0]["type"] != "extra_forbidden",
                                                   isinstance(kv[1][0].get("input"), (list, dict))
                                                   and kv[1][0]["type"] != "missing"))
    loc, errs = items[0]
    err = errs[0]
    msg = err["msg"].removeprefix("Value error, ")
    if msg.startswith("@") and "@ " in msg:  # a model validator naming its sub-key
        sub, msg = msg[1:].split("@ ", 1)
        loc = loc + tuple(sub.split("."))
    dotted = _dotted(loc)
    if err["type"] == "extra_forbidden":
        allowed = _fields_at(model, loc[:-1])
        hint = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
        reason = "unknown key" + (f"; did you mean '{hint[0]}'?" if hint else
                                  f"; allowed keys: {', '.join(allowed)}" if allowed else "")
    elif err["type"] == "missing" and isinstance(loc[-1], int):
        reason = f"too few items: item [{loc[-1]}] is missing"
    elif err["type"] == "missing":
        _, info = _field_at(model, loc)
        reason = "required field is missing" + (f" (expected {info.description})" if info is not None
                                                and info.description else "")
    elif err["type"] in ("model_type", "model_attributes_type", "dict_type"):
        allowed = _fields_at(model, loc)
        reason = f"expected a mapping of keys, got {_describe(err.get('input'))}" + (
            f" (keys: {', '.join(allowed)})" if allowed else "")
    elif err["type"] == "invalid_key":
        reason = f"keys must be strings, got {_describe(err.get('input'))}"
    else:
        msgs = []
        for e in errs:
            m = e["msg"].removeprefix("Value error, ")
            if m not in msgs:
                msgs.append(m)
        reason = " or ".join(msgs) if len(msgs) > 1 else msg
        if len(msgs) > 1:
            reason = "expected one of: " + "; ".join(m.removeprefix("Input should be ") for m in msgs)
        if "input" in err and not isinstance(err["input"], dict):
            reason += f" (got {_describe(err['input'])})"
        _, info = _field_at(model, loc)
        if info is not None and info.description:
            reason += f"; {loc[-1]} is {info.description}"
    if len(items) > 1:
        reason += f" [and {len(items) - 1} more error(s)]"
    return ProblemFileError(str(path), dotted, reason)


def _validate(path: Path, model: type[BaseModel], data: object) -> BaseModel:
    keys = ", ".join(model.model_fields)
    if data is None:
        raise ProblemFileError(str(path), "", f"the file is empty; expected a mapping with keys {keys}")
    if not isinstance(data, dict):
        raise ProblemFileError(str(path), "", f"expected a mapping of keys at the top level ({keys}), "
                                              f"got {_describe(data)}")
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise _first_error(path, model, exc, data) from None


def robot_from_spec(spec: RobotFile) -> Robot:
    """Build a :class:`~planner.model.Robot` from a validated robot file."""
    return Robot(
        name=spec.name,
        mass_kg=spec.body.mass, inertia_kg_m2=spec.body.inertia,
        wheel_distance_m=spec.body.wheel_distance,
        wheel_radius_m=spec.wheel.radius, wheel_inertia_kg_m2=spec.wheel.inertia,
        wheel_damping_N_m_s=spec.wheel.damping,
        motor_inertia_kg_m2=spec.motor.inertia, motor_damping_N_m_s=spec.motor.damping,
        gear_ratio=spec.motor.gear_ratio, resistance_ohm=spec.motor.resistance,
        torque_constant_N_m_A=spec.motor.torque_constant,
        back_emf_V_s_rad=spec.motor.back_emf_constant, voltage_max_V=spec.motor.voltage_max,
        wheel_speed_max_rad_s=spec.motor.wheel_speed_max,
        friction=spec.ground.friction, gravity_m_s2=spec.ground.gravity,
    )


def load_robot_file(path) -> RobotFile:
    """Read and validate a robot YAML file (the raw, validated schema object)."""
    path = Path(path)
    return _validate(path, RobotFile, _read_yaml(path))


def load_robot(path) -> Robot:
    """Load ``models/*.yaml`` into an immutable :class:`~planner.model.Robot`.

    Raises
    ------
    ProblemFileError
        On a missing file, a YAML syntax error or an invalid field (file, field, reason).
    """
    path = Path(path)
    spec = load_robot_file(path)
    try:
        return robot_from_spec(spec)
    except ModelError as exc:
        raise ProblemFileError(str(path), "", str(exc)) from None


def _boundary(s: _State, allow_free: bool) -> BoundaryState:
    free = s.phi == "free"
    if free and not allow_free:
        raise ValueError("phi cannot be free here")
    phi = math.nan if free else (math.radians(s.phi_deg) if s.phi_deg is not None else float(s.phi or 0.0))
    if s.vx is not None or s.vy is not None:
        vx, vy = float(s.vx or 0.0), float(s.vy or 0.0)
    else:
        speed = float(s.speed or 0.0)
        heading = math.radians(s.heading_deg) if s.heading_deg is not None else float(s.heading or 0.0)
        vx, vy = speed * math.cos(heading), speed * math.sin(heading)
    return BoundaryState((float(s.x), float(s.y), phi), (vx, vy, float(s.omega)), free)


def load_problem(path) -> Problem:
    """Load ``problems/*.yaml`` (and the robot it names, relative to the problem file).

    Raises
    ------
    ProblemFileError
        Naming the problem file (or the robot file), the key path and the reason.
    """
    path = Path(path)
    spec = _validate(path, ProblemFile, _read_yaml(path))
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
        robot = load_robot(robot_path)
    except ProblemFileError as exc:  # name the robot file, and say which problem uses it
        raise ProblemFileError(exc.path, exc.field, f"{exc.reason} (robot file of problem {path})") from None
    if spec.baseline.kind == "trapezoid" and spec.start is not None:
        for which, st in (("start", spec.start), ("goal", spec.goal)):
            if (st.speed or 0) != 0 or (st.vx or 0) != 0 or (st.vy or 0) != 0 or st.omega != 0:
                raise ProblemFileError(str(path), f"{which}", "the trapezoid baseline is rest to rest; "
                                                             "speed and omega must be 0")
    ref = None
    if spec.reference is not None:
        r = spec.reference
        ref = Reference(r.kind, tuple(r.center), r.radius, r.rate, r.phi, r.revolutions)
    p = spec.planner
    fld = None if spec.field is None else (tuple(spec.field.x), tuple(spec.field.y))
    return Problem(
        name=spec.name, description=spec.description, robot=robot,
        start=None if spec.start is None else _boundary(spec.start, False),
        goal=None if spec.goal is None else _boundary(spec.goal, True),
        baseline=Baseline(spec.baseline.kind, spec.baseline.v_max, spec.baseline.a_max),
        planner=PlannerSettings(p.constraints, p.intervals, p.degree, p.scheme, p.starts, p.facets,
                                p.refine, Margins(p.margins.voltage, p.margins.friction,
                                                  p.margins.wheel_speed)),
        field=fld, expect=None if spec.expect is None else spec.expect.status,
        reference=ref, path=str(path), robot_path=str(robot_path),
    )


def problem_paths(directory) -> list[Path]:
    """The problem files of a folder, sorted by name."""
    return sorted(Path(directory).glob("*.yaml"))


def goal_pose_array(problem: Problem) -> np.ndarray:
    """Goal pose as an array, shape (3,), with a free heading replaced by the start's."""
    g = np.array(problem.goal.pose, float)
    if problem.goal.phi_free:
        g[2] = problem.start.pose[2]
    return g

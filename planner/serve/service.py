"""The web application's work, apart from HTTP: requests read from JSON, plans solved and kept, files
listed and exported. :mod:`planner.serve.app` maps it to routes; the tests call it directly too.

A request carries the robot's and the problem's file texts (``{"robot": ..., "problem": ...}``), so
that the page's edits never touch a file; the plan of a request is the plan ``omniplan solve`` makes of
those files (the same :func:`~planner.io.report.solve_report`).
"""

from __future__ import annotations

import collections
import dataclasses
import hashlib
import io
import json
import tempfile
import zipfile
from pathlib import Path

import yaml

from planner.errors import ProblemFileError
from planner.io.jsonable import jsonable
from planner.io.report import SolveReport, solve_report
from planner.problem.frozen import Problem, load_problem
from planner.problem.schema import ProblemFile
from planner.problem.yaml_errors import validate
from planner.problem.yaml_read import parse_yaml
from planner.serve.view import baseline_view, plan_view, robot_view

__all__ = ["EXPORTS", "PlanRequest", "PlanService", "RequestError", "problem_yaml"]

#: ``POST /api/export?format=...``: file name and media type of each format.
EXPORTS = {"csv": ("trajectory.csv", "text/csv"), "json": ("summary.json", "application/json"),
           "bag": ("plan_bag.zip", "application/zip")}


class RequestError(ValueError):
    """A request the API cannot read (not a file's fault): HTTP 400, type ``usage``."""


def _text(body: dict, key: str, default: str | None = None) -> str:
    value = body.get(key, default)
    if not isinstance(value, str):
        raise RequestError(f"{key}: expected the file's text (a string), got {type(value).__name__}")
    return value


@dataclasses.dataclass(frozen=True)
class PlanRequest:
    """A robot and a problem, as file texts, and the names their errors give them.

    Attributes
    ----------
    robot_text, problem_text : str
        The YAML (or JSON) of the robot and problem files. The problem's ``robot:`` key is not read:
        the robot is ``robot_text``.
    robot_name, problem_name : str
        File names for the error messages (``problem.yaml: start.x: ...``).
    """

    robot_text: str
    problem_text: str
    robot_name: str = "robot.yaml"
    problem_name: str = "problem.yaml"

    @classmethod
    def from_json(cls, body) -> "PlanRequest":
        """Read ``{"robot": text, "problem": text, "robot_name"?, "problem_name"?}``.

        Raises
        ------
        RequestError
            Not an object, or a text missing or not a string.
        """
        if not isinstance(body, dict):
            raise RequestError("expected a JSON object {\"robot\": ..., \"problem\": ...}, "
                               f"got {type(body).__name__}")
        return cls(robot_text=_text(body, "robot"), problem_text=_text(body, "problem"),
                   robot_name=_text(body, "robot_name", "robot.yaml"),
                   problem_name=_text(body, "problem_name", "problem.yaml"))

    @property
    def key(self) -> str:
        """A digest of the robot's text, the problem's content and the names (what identifies a plan in
        the cache: the page's JSON of a problem and the file's YAML are one plan)."""
        try:
            problem = json.dumps(jsonable(parse_yaml(self.problem_text, self.problem_name)), sort_keys=True)
        except ProblemFileError:
            problem = self.problem_text
        h = hashlib.sha256()
        for s in (self.robot_text, problem, self.robot_name, self.problem_name):
            h.update(s.encode("utf-8", "surrogatepass"))
            h.update(b"\0")
        return h.hexdigest()

    def problem(self) -> Problem:
        """The :class:`Problem` (raises :class:`~planner.errors.ProblemFileError` as the CLI's exit 2)."""
        return load_problem(self.problem_name, self.problem_text, robot_text=self.robot_text,
                            robot_path=self.robot_name)

    def problem_data(self) -> dict:
        """The problem file as plain data (what the page edits)."""
        data = parse_yaml(self.problem_text, self.problem_name)
        if not isinstance(data, dict):
            raise ProblemFileError(self.problem_name, "", "expected a mapping of keys (a problem file)")
        return data


def problem_yaml(problem_data, name: str = "problem.yaml") -> str:
    """The problem ``problem_data`` (plain data, as the page edits it) as a YAML file's text.

    Validated against the problem file's schema first; keys keep their order, leaf mappings and lists
    are written inline (``{x: 1.0, y: 2.0}``). ``omniplan solve`` reads it back to the same problem.

    Raises
    ------
    ProblemFileError
        ``problem_data`` is not a valid problem (naming ``name``, the key and the reason).
    """
    validate(name, ProblemFile, problem_data)
    return yaml.safe_dump(jsonable(problem_data), sort_keys=False, default_flow_style=None, allow_unicode=True,
                          width=100)


@dataclasses.dataclass
class _Solved:
    problem: Problem
    report: SolveReport


class PlanService:
    """The application's state: the project folder, the initial files and the last plans solved.

    Parameters
    ----------
    root : Path
        The folder whose ``models/`` and ``problems/`` the page lists (the shipped files).
    initial_problem, initial_robot : Path, optional
        The files ``omniplan serve PROBLEM --robot ROBOT`` opens first (readable by ``/api/file`` too).
    cache_size : int
        How many solved plans are kept (least recently used first out) for the exports.
    """

    def __init__(self, root: Path, initial_problem: Path | None = None, initial_robot: Path | None = None,
                 cache_size: int = 8):
        self.root = Path(root).resolve()
        self.initial_problem = None if initial_problem is None else Path(initial_problem).resolve()
        self.initial_robot = None if initial_robot is None else Path(initial_robot).resolve()
        self.cache_size = int(cache_size)
        self._solved: collections.OrderedDict[str, _Solved] = collections.OrderedDict()

    # ------------------------------------------------------------------ files

    def _listed(self, folder: str) -> list[dict]:
        d = self.root / folder
        return [{"name": p.name, "path": f"{folder}/{p.name}"} for p in sorted(d.glob("*.yaml"))] if d.is_dir() else []

    def _shown(self, path: Path | None) -> str | None:
        if path is None:
            return None
        return path.relative_to(self.root).as_posix() if path.is_relative_to(self.root) else str(path)

    def files(self) -> dict:
        """``GET /api/files``: the shipped ``robots`` and ``problems`` (``name``, ``path``) and the ``initial`` ones."""
        return {"robots": self._listed("models"), "problems": self._listed("problems"),
                "initial": {"problem": self._shown(self.initial_problem), "robot": self._shown(self.initial_robot)}}

    def _readable(self, path: str) -> Path:
        """``path`` if it is one of the listed files or the initial ones (no other file is read)."""
        allowed = {e["path"]: self.root / e["path"] for e in self._listed("models") + self._listed("problems")}
        for p in (self.initial_problem, self.initial_robot):
            if p is not None:
                allowed[self._shown(p)] = p
        if path not in allowed:
            raise RequestError(f"path: {path!r} is not one of the files the server lists (GET /api/files)")
        return allowed[path]

    def file(self, path: str) -> dict:
        """``GET /api/file?path=...``: ``path``, ``kind`` (``problem`` or ``robot``), ``text`` and, for a
        problem, its robot's ``robot_path`` and ``robot_text`` (the ``--robot`` file's when given).

        Raises
        ------
        RequestError
            A path the server does not list.
        ProblemFileError
            A problem whose ``robot:`` does not name a readable file.
        """
        p = self._readable(path)
        text = p.read_text(encoding="utf-8")
        data = parse_yaml(text, p)
        if isinstance(data, dict) and "body" in data:
            return {"path": path, "kind": "robot", "text": text, "robot_path": path, "robot_text": text}
        robot = self.initial_robot
        if robot is None or p != self.initial_problem:
            name = data.get("robot", "") if isinstance(data, dict) else ""
            robot = (p.parent / str(name)).resolve()
            if not (name and robot.is_file()):
                raise ProblemFileError(str(p), "robot", f"robot file {name!r} does not exist (looked for {robot})")
        return {"path": path, "kind": "problem", "text": text, "robot_path": self._shown(robot),
                "robot_text": robot.read_text(encoding="utf-8")}

    # ------------------------------------------------------------------ plans

    def parse(self, req: PlanRequest) -> dict:
        """``POST /api/parse``: ``problem_data`` (the problem file as plain data) and the ``robot``'s view;
        the problem is validated as ``omniplan solve`` would (a bad file raises its error)."""
        problem = req.problem()
        return {"problem_data": req.problem_data(), "robot": robot_view(problem.robot),
                "problem_name": req.problem_name, "robot_name": req.robot_name}

    def solved(self, req: PlanRequest) -> _Solved:
        """The plan of ``req``: solved once (``omniplan solve --method both``), then kept."""
        key = req.key
        hit = self._solved.pop(key, None)
        if hit is None:
            problem = req.problem()
            hit = _Solved(problem=problem, report=solve_report(problem, "both"))
        self._solved[key] = hit
        while len(self._solved) > self.cache_size:
            self._solved.popitem(last=False)
        return hit

    def plan(self, req: PlanRequest, view: bool = False) -> tuple[dict, int]:
        """``POST /api/plan``: the JSON object of ``omniplan solve --json`` (with ``view``: and ``"view"``,
        what the page draws) and the CLI's exit status (0, or 3 without a verified plan)."""
        s = self.solved(req)
        out = dict(s.report.summary)
        if view:
            out["view"] = self.view(s)
        return out, s.report.exit_code

    @staticmethod
    def view(s: _Solved) -> dict:
        """The page's view of a solved plan: ``robot``, ``plan``, ``baseline``."""
        return {"robot": robot_view(s.problem.robot), "plan": plan_view(s.problem, s.report.result, "solve"),
                "baseline": baseline_view(s.report.baseline)}

    def export(self, req: PlanRequest, fmt: str) -> tuple[str, str, bytes]:
        """``POST /api/export?format=csv|json|bag``: ``(file name, media type, content)`` of the plan.

        Raises
        ------
        RequestError
            An unknown format, or no verified plan to export (the CSV and the bag).
        """
        if fmt not in EXPORTS:
            raise RequestError(f"format: expected one of {', '.join(EXPORTS)}, got {fmt!r}")
        s = self.solved(req)
        name, media = EXPORTS[fmt]
        if fmt == "json":
            return name, media, (json.dumps(jsonable(s.report.summary), indent=2) + "\n").encode()
        result = s.report.result
        if result is None or not result.verified:
            raise RequestError(f"format: {fmt}: there is no verified plan to export")
        if fmt == "csv":
            return name, media, _csv_bytes(result)
        return name, media, _bag_zip(result)


def _csv_bytes(result) -> bytes:
    """``trajectory.csv`` of ``result``, as ``omniplan solve --out`` writes it."""
    from planner.io.output import csv_text
    from planner.io.rows import trajectory_columns, trajectory_rows

    columns = trajectory_columns(result.robot.wheel_count, bool(result.robot.has_battery))
    return csv_text(columns, trajectory_rows(result)).encode()


def _bag_zip(result) -> bytes:
    """The ROS 2 bag of ``result`` (``omniplan solve --rosbag``'s ``plan_bag/``), zipped."""
    from planner.io.bag import BAG_DIR, require_rosbags, write_plan_bag

    require_rosbags()
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / BAG_DIR
        write_plan_bag(bag, result)
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            for f in sorted(bag.rglob("*")):
                z.write(f, f.relative_to(tmp).as_posix())
        return buf.getvalue()

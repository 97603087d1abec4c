"""The YAML loader over random malformed documents: random mutations of the shipped problem and
robot files (deleted keys, renamed keys, wrong types, random text) and random ``wheels:`` lists
either load or raise :class:`~planner.errors.ProblemFileError` -- never another exception."""

import atexit
import copy
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner.errors import ProblemFileError
from planner.problem.frozen import load_problem, load_robot
from planner.problem.schema import RobotFile
from tests.conftest import MODEL, PROBLEMS, ROOT

FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
FUZZ_LONG = settings(max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow])

ROBOT_TEXTS = {p.name: p.read_text() for p in sorted((ROOT / "models").glob("*.yaml"))}
PROBLEM_TEXTS = {p.name: p.read_text() for p in PROBLEMS}

# values of every kind YAML can produce, the wrong type for most keys
WRONG_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-10**30, 10**30), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12), st.sampled_from(["free", "", "1e-3", "0x1f", ".inf", "~", "2020-01-01", "robot.yaml",
                                           "../models/ou_phase6.yaml", "/", "\x00"]),
    st.lists(st.floats(-5, 5), max_size=4), st.dictionaries(st.text(max_size=6), st.integers(), max_size=3),
)
# what the robot key (a path) may become: absent files, folders, null bytes, over-long names
ROBOT_PATHS = st.one_of(st.text(max_size=20), st.sampled_from(["", ".", "..", "/", "a\x00b", "x" * 300,
                                                              "../models", "../models/ou_phase6.yaml/x",
                                                              "../problems/fuzz.yaml"]),
                        st.integers(1, 400).map(lambda n: "a/" * n))
YAML_SNIPPETS = st.sampled_from([":", "- ", "{", "}", "[", "]", "&a", "*a", "!!python/object:os.system", "\t",
                                 "<<: *a", "? ", "---", "...", "%YAML 1.1", "'", '"', "#", "|", ">", "\n  ",
                                 "!!binary", "@", "`", "\x00", "\ufeff", "key: value", "<<:"])


def _paths(doc, prefix=()):
    """Every key path of a nested mapping/list document."""
    out = []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out.append(prefix + (k,))
            out += _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out.append(prefix + (i,))
            out += _paths(v, prefix + (i,))
    return out


def _parent(doc, path):
    for k in path[:-1]:
        doc = doc[k]
    return doc


@st.composite
def mutated_documents(draw, texts):
    """A shipped YAML text after a few structural or textual mutations."""
    name = draw(st.sampled_from(sorted(texts)))
    text = texts[name]
    if draw(st.booleans()):  # structural: edit the parsed document, dump it back
        doc = copy.deepcopy(yaml.safe_load(text))
        for _ in range(draw(st.integers(1, 4))):
            paths = _paths(doc)
            if not paths or not isinstance(doc, dict):
                break
            path = draw(st.sampled_from(paths))
            parent = _parent(doc, path)
            key = path[-1]
            op = draw(st.sampled_from(["delete", "rename", "retype", "add", "robot"]))
            if op == "robot" and "robot" in doc:
                doc["robot"] = draw(ROBOT_PATHS)
            elif op == "delete" and isinstance(parent, dict):
                del parent[key]
            elif op == "rename" and isinstance(parent, dict):
                new = draw(st.one_of(st.text(min_size=1, max_size=10), st.sampled_from(
                    [str(key)[:-1] or "x", str(key) + "s", str(key).upper(), "goal", "start", "phi", "speed"])))
                parent[new] = parent.pop(key)
            elif op == "add" and isinstance(parent, dict):
                parent[draw(st.text(min_size=1, max_size=8))] = draw(WRONG_VALUES)
            else:
                parent[key] = draw(WRONG_VALUES)
        text = yaml.safe_dump(doc, allow_unicode=True)
    for _ in range(draw(st.integers(0 if text != texts[name] else 1, 3))):  # textual: splice, cut, duplicate
        i = draw(st.integers(0, len(text)))
        op = draw(st.sampled_from(["insert", "cut", "dup_line", "random", "nest", "bytes"]))
        if op == "nest":  # deep nesting
            text = text[:i] + draw(st.sampled_from(["[", "{a: ", "- "])) * draw(st.integers(1, 3000)) + text[i:]
        elif op == "bytes":  # not UTF-8
            text = text[:i] + draw(st.binary(min_size=1, max_size=4)).decode("utf-8", "surrogateescape") + text[i:]
        elif op == "insert":
            text = text[:i] + draw(YAML_SNIPPETS) + text[i:]
        elif op == "cut":
            text = text[:i] + text[i + draw(st.integers(1, 20)):]
        elif op == "dup_line":
            lines = text.splitlines(keepends=True)
            if lines:
                k = draw(st.integers(0, len(lines) - 1))
                lines.insert(k, lines[k])
                text = "".join(lines)
        else:
            text = text[:i] + draw(st.text(max_size=15)) + text[i:]
    return name, text


def _workspace():
    """A temporary copy of the project's layout: problems/ and models/ side by side."""
    tmp = Path(tempfile.mkdtemp(prefix="omniplan-fuzz-"))
    (tmp / "problems").mkdir()
    (tmp / "models").mkdir()
    for name, text in ROBOT_TEXTS.items():
        (tmp / "models" / name).write_text(text)
    return tmp


WORK = _workspace()
atexit.register(shutil.rmtree, WORK, True)


def _check_problem(doc):
    name, text = doc
    path = WORK / "problems" / "fuzz.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    try:
        p = load_problem(path)
    except ProblemFileError as exc:
        assert exc.path and exc.reason and str(exc).startswith(exc.path)
        return
    assert p.name is not None and p.robot.mass_kg > 0


def _check_robot(doc):
    name, text = doc
    path = WORK / "models" / "fuzz_robot.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    try:
        r = load_robot(path)
    except ProblemFileError as exc:
        assert exc.path == str(path) and exc.reason
        return
    assert r.mass_kg > 0 and 0 < r.friction <= 2 and r.traction_limit_N > 0


def _check_problem_with_mutated_robot(problem_doc, robot_doc):
    """A valid problem naming a malformed robot file: the error names the robot file."""
    (WORK / "models" / "ou_phase6.yaml").write_text(robot_doc[1], encoding="utf-8", errors="surrogateescape")
    try:
        path = WORK / "problems" / "fuzz.yaml"
        path.write_text(PROBLEM_TEXTS["table3.yaml"])
        try:
            load_problem(path)
        except ProblemFileError as exc:
            assert exc.path in (str(path), str((WORK / "models" / "ou_phase6.yaml").resolve()))
    finally:
        (WORK / "models" / "ou_phase6.yaml").write_text(ROBOT_TEXTS["ou_phase6.yaml"])


@pytest.mark.slow
@FUZZ
@given(mutated_documents(PROBLEM_TEXTS))
def test_mutated_problem_files_raise_only_problem_file_error(doc):
    _check_problem(doc)


@pytest.mark.slow
@FUZZ
@given(mutated_documents(ROBOT_TEXTS))
def test_mutated_robot_files_raise_only_problem_file_error(doc):
    _check_robot(doc)


@pytest.mark.slow
@settings(FUZZ, max_examples=20)
@given(mutated_documents(PROBLEM_TEXTS), mutated_documents(ROBOT_TEXTS))
def test_problem_naming_a_mutated_robot(problem_doc, robot_doc):
    _check_problem_with_mutated_robot(problem_doc, robot_doc)


@FUZZ
@given(st.one_of(st.text(max_size=200), st.binary(max_size=200).map(lambda b: b.decode("latin-1"))))
def test_random_text_raises_only_problem_file_error(text):
    _check_problem(("random", text))
    _check_robot(("random", text))


def test_the_mutations_do_find_errors():
    """The strategies are not vacuous: a plain mutation is rejected, the shipped files load."""
    _check_problem(("table3.yaml", PROBLEM_TEXTS["table3.yaml"]))
    with pytest.raises(ProblemFileError):
        load_robot(MODEL.parent / "does-not-exist.yaml")
    path = WORK / "problems" / "fuzz.yaml"
    path.write_text(PROBLEM_TEXTS["table3.yaml"].replace("goal:", "gaol:"))
    with pytest.raises(ProblemFileError, match="did you mean 'goal'"):
        load_problem(path)


@pytest.mark.long
@FUZZ_LONG
@given(mutated_documents(PROBLEM_TEXTS))
def test_mutated_problem_files_long(doc):
    _check_problem(doc)


@pytest.mark.long
@FUZZ_LONG
@given(mutated_documents(ROBOT_TEXTS))
def test_mutated_robot_files_long(doc):
    _check_robot(doc)


# ------------------------------------------------------------------ random wheel lists (issue 9)

# Each example is a valid wheel list (distinct contact-point angles on a 15 deg grid, optional
# distances and drive directions) with at most one defect; the defect says where the error must be.
DEFECTS = ["none"] * 6 + ["too_few", "duplicate", "parallel", "radial", "bad_value", "missing_angle",
                          "unknown_key", "not_mapping", "no_default_distance"]
BAD_VALUES = [float("nan"), float("inf"), float("-inf"), "1.0", True, [1.0], {"a": 1}]
L_DEFAULT = 0.07  # body.wheel_distance of the shipped robot [m]


@st.composite
def wheel_documents(draw):
    """``(robot document, defect, expected key path or None)``: the shipped robot with a ``wheels:`` list."""
    doc = yaml.safe_load(ROBOT_TEXTS["ou_phase6.yaml"])
    n = draw(st.integers(3, 7))
    angles = draw(st.lists(st.sampled_from(range(0, 360, 15)), min_size=n, max_size=n, unique=True))
    wheels = [{"angle_deg": a} for a in angles]
    for w in wheels:
        if draw(st.booleans()):
            w["distance"] = draw(st.one_of(st.sampled_from([0.05, 0.07, 0.1]), st.floats(1e-3, 1.0)))
        if draw(st.booleans()):
            w["drive_deg"] = draw(st.one_of(st.sampled_from(range(-180, 360, 30)), st.floats(-360, 360)))
    defect = draw(st.sampled_from(DEFECTS))
    i = draw(st.integers(0, n - 1))
    field = {"too_few": "wheels", "duplicate": "wheels", "parallel": "wheels", "radial": "wheels"}.get(defect)
    if defect == "too_few":
        wheels = wheels[:draw(st.integers(0, 2))]
    elif defect == "duplicate":
        wheels.append({"angle_deg": angles[i] + 360, "distance": wheels[i].get("distance", L_DEFAULT)})
    elif defect in ("parallel", "radial"):
        theta = draw(st.sampled_from(range(0, 360, 15)))
        for w in wheels:
            w["drive_deg"] = (theta if defect == "parallel" else w["angle_deg"]) + draw(st.sampled_from([0, 180]))
    elif defect == "bad_value":
        key = draw(st.sampled_from(["angle_deg", "distance", "drive_deg"]))
        wheels[i][key] = draw(st.sampled_from(BAD_VALUES + ([0.0, -0.07] if key == "distance" else [])))
        field = f"wheels[{i}].{key}"
    elif defect == "missing_angle":
        del wheels[i]["angle_deg"]
        field = f"wheels[{i}].angle_deg"
    elif defect == "unknown_key":
        wheels[i]["angel_deg"] = 1.0
        field = f"wheels[{i}].angel_deg"
    elif defect == "not_mapping":
        wheels[i] = draw(st.sampled_from([0.0, "wheel", [0.0, 0.07], None, True]))
        field = f"wheels[{i}]"
    elif defect == "no_default_distance":
        del doc["body"]["wheel_distance"]
        wheels[i].pop("distance", None)
        field = f"wheels[{next(k for k, w in enumerate(wheels) if 'distance' not in w)}].distance"
    doc["wheels"] = wheels
    return doc, defect, field


def _expected_jacobian(wheels):
    """``J`` (N, 3) by hand: row ``(d_x, d_y, p x d)`` from angle, distance and drive direction."""
    rows = []
    for w in wheels:
        a, b = np.radians(w["angle_deg"]), np.radians(w.get("drive_deg", w["angle_deg"] + 90))
        L = w.get("distance", L_DEFAULT)
        rows.append([np.cos(b), np.sin(b), L * (np.cos(a) * np.sin(b) - np.sin(a) * np.cos(b))])
    return np.array(rows)


def _rank(J, distance_m):
    """Rank of ``J`` with its moment column in units of ``distance_m`` (scale-free)."""
    s = np.linalg.svd(J / np.array([1.0, 1.0, distance_m]), compute_uv=False)
    return int(np.sum(s > 1e-9 * s[0]))


def _least_static_share(wheels) -> float:
    """The least static normal load as a share of ``m g / N``: ``sum N = 1``, ``sum N p = 0``, nearest the
    equal share (the KKT system of that least-squares problem), from the document's angles and distances."""
    n = len(wheels)
    P = np.array([[1.0] * n,
                  [w.get("distance", L_DEFAULT) * np.cos(np.radians(w["angle_deg"])) for w in wheels],
                  [w.get("distance", L_DEFAULT) * np.sin(np.radians(w["angle_deg"])) for w in wheels]])
    K = np.block([[np.eye(n), P.T], [P, np.zeros((3, 3))]])
    loads = np.linalg.solve(K, np.concatenate([np.full(n, 1.0 / n), [1.0, 0.0, 0.0]]))[:n]
    return float(loads.min() * n)


def _check_wheel_document(doc, defect, field):
    path = WORK / "models" / "fuzz_wheels.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    if defect == "none":  # drive lines all through one point give rank 2 even with distinct wheels
        J = _expected_jacobian(doc["wheels"])
        if _rank(J, max(w.get("distance", L_DEFAULT) for w in doc["wheels"])) < 3:
            defect, field = "concurrent", "wheels"
        elif _least_static_share(doc["wheels"]) <= 1e-9:   # the centre of mass outside the wheels (or on
            defect, field = "lifting", "wheels"            # their edge, to rounding): it tips
    try:
        robot = load_robot(path)
    except ProblemFileError as exc:
        assert defect != "none", str(exc)
        assert exc.path == str(path) and exc.field == field, (defect, str(exc))
        words = {"too_few": "at least 3 wheels", "duplicate": "same position", "parallel": "rank 2 < 3",
                 "radial": "rank 2 < 3", "concurrent": "rank 2 < 3", "unknown_key": "did you mean 'angle_deg'",
                 "no_default_distance": "no body.wheel_distance", "missing_angle": "required field is missing",
                 "lifting": "lift a wheel"}
        assert words.get(defect, "") in exc.reason, (defect, str(exc))
        assert exc.exit_code == 2
        return
    assert defect == "none", f"a {defect} wheel list loaded"
    assert robot.wheel_count == len(doc["wheels"])
    np.testing.assert_allclose(robot.J, J, atol=1e-12)


@pytest.mark.slow
@settings(FUZZ, max_examples=300)
@given(wheel_documents())
def test_random_wheel_lists_load_or_name_the_defect(case):
    _check_wheel_document(*case)


def test_the_wheel_oracle_is_not_vacuous():
    """The paper's list loads as the default robot; parallel drives are rank 2 for the oracle and the loader."""
    doc = yaml.safe_load(ROBOT_TEXTS["ou_phase6.yaml"])
    doc["wheels"] = [{"angle_deg": a} for a in (0, 240, 120)]
    _check_wheel_document(doc, "none", None)
    assert load_robot(WORK / "models" / "fuzz_wheels.yaml") == load_robot(MODEL)
    doc["wheels"] = [{"angle_deg": a, "drive_deg": 90} for a in (0, 120, 240)]
    assert _rank(_expected_jacobian(doc["wheels"]), L_DEFAULT) == 2
    _check_wheel_document(doc, "parallel", "wheels")
    # the validated schema object keeps the list as written (no defaults filled in)
    doc["wheels"] = [{"angle_deg": 0}, {"angle_deg": 120, "distance": 0.1}, {"angle_deg": 240, "drive_deg": 0}]
    spec = RobotFile.model_validate(doc)
    assert [(w.distance, w.drive_deg) for w in spec.wheels] == [(None, None), (0.1, None), (None, 0.0)]
    assert [(w.distance_m, w.drive_deg) for w in spec.wheel_layout()] == [(0.07, 90.0), (0.1, 210.0), (0.07, 0.0)]

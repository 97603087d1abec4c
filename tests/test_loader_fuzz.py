"""The YAML loader over random malformed documents: random mutations of the shipped problem and
robot files (deleted keys, renamed keys, wrong types, random text) either load or raise
:class:`~planner.errors.ProblemFileError` -- never another exception."""

import atexit
import copy
import shutil
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner.errors import ProblemFileError
from planner.problem import load_problem, load_robot

from .conftest import MODEL, PROBLEMS, ROOT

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


@FUZZ
@given(mutated_documents(PROBLEM_TEXTS))
def test_mutated_problem_files_raise_only_problem_file_error(doc):
    _check_problem(doc)


@FUZZ
@given(mutated_documents(ROBOT_TEXTS))
def test_mutated_robot_files_raise_only_problem_file_error(doc):
    _check_robot(doc)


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

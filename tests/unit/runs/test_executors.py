"""Schedulers (process pool, Dask on loopback) give the same rows; streamed rows survive and resume."""

import json
import math
import socket
from pathlib import Path

import pytest

from planner.cli.main import main
from planner.errors import ProblemFileError
from planner.problem.frozen import load_robot
from planner.runs.executors import (
    DaskExecutor,
    ProcessExecutor,
    SchedulerError,
    SchedulerSpec,
    make_executor,
    parse_scheduler,
)
from planner.runs.robustness import random_problems, report_run_info, run_report
from planner.runs.streaming import ROWS_FILE, RowStream, collect_rows, read_rows
from planner.runs.sweeps import sweep_durations

ROOT = Path(__file__).resolve().parents[3]
MODEL = ROOT / "models" / "ou_phase6.yaml"
TIMINGS = {"solve_time_s", "full_solve_time_s", "cones_solve_time_s", "wall_time_s"}


def without_timings(rows):
    return [{k: v for k, v in r.items() if k not in TIMINGS} for r in rows]


def assert_same_rows(a, b):
    """Field by field, timings excluded (NaN equals NaN)."""
    assert len(a) == len(b)
    for ra, rb in zip(without_timings(a), without_timings(b), strict=True):
        assert ra.keys() == rb.keys()
        for k in ra:
            x, y = ra[k], rb[k]
            if isinstance(x, float) and math.isnan(x):
                assert isinstance(y, float) and math.isnan(y), (ra["problem"], k)
            else:
                assert x == y, (ra["problem"], k, x, y)


@pytest.fixture(scope="module")
def dask_address():
    """A LocalCluster of 2 worker processes bound to the loopback interface, as a tcp:// address."""
    from planner.runs.executors import local_cluster  # distributed is a dev dependency: no skip

    with local_cluster(2) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        workers = cluster.scheduler_info["workers"]
        assert len(workers) == 2 and all(w.startswith("tcp://127.0.0.1:") for w in workers)
        yield cluster.scheduler_address


@pytest.fixture(scope="module")
def robot():
    return load_robot(MODEL)


# ------------------------------------------------------------------------------ specs


@pytest.mark.parametrize("text, spec", [
    ("processes", SchedulerSpec("processes")), ("processes:3", SchedulerSpec("processes", 3)),
    ("dask-local", SchedulerSpec("dask-local")), ("dask-local:2", SchedulerSpec("dask-local", 2)),
    ("tcp://10.0.0.5:8786", SchedulerSpec("dask", None, "tcp://10.0.0.5:8786")),
    ("tcp://head-node.lan:8786", SchedulerSpec("dask", None, "tcp://head-node.lan:8786")),
    (None, SchedulerSpec("processes")),
])
def test_scheduler_specs_parse(text, spec):
    assert parse_scheduler(text) == spec
    assert parse_scheduler(str(spec)) == spec  # round trip


@pytest.mark.parametrize("text", ["", "threads", "processes:0", "processes:two", "dask-local:", "tcp://host",
                                  "tcp://host:99999", "http://host:8786", "dask-local:2:3"])
def test_bad_scheduler_specs_raise(text):
    with pytest.raises(SchedulerError):
        parse_scheduler(text)


def test_make_executor_kinds():
    assert isinstance(make_executor("processes:3"), ProcessExecutor) and make_executor("processes:3").workers == 3
    assert make_executor("processes", workers=5).workers == 5
    assert make_executor("dask-local", workers=2).spec == SchedulerSpec("dask-local", 2)
    assert isinstance(make_executor("tcp://127.0.0.1:8786"), DaskExecutor)


@pytest.mark.parametrize("argv, words", [
    (["bench", "--scheduler", "threads"], "--scheduler"),
    (["sweep", str(ROOT / "problems" / "table3.yaml"), "--friction", "0.3", "--scheduler", "tcp://x"], "tcp://"),
    (["bench", "--resume"], "--out"),
])
def test_cli_bad_scheduler_and_resume_exit_2(capsys, argv, words):
    assert main(argv) == 2
    assert words in capsys.readouterr().err


@pytest.mark.slow
def test_unreachable_scheduler_is_a_clear_error():
    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(SchedulerError, match="cannot reach"):
        with make_executor(f"tcp://127.0.0.1:{port}", connect_timeout_s=1.0):
            pass


# ------------------------------------------------------------------------------ same results


@pytest.mark.slow
def test_map_unordered_gives_every_index_and_raises_task_errors(dask_address):
    items = [9.0, 4.0, 16.0, 1.0]
    for spec in ("processes:1", "processes:2", dask_address):
        with make_executor(spec) as ex:
            pairs = list(ex.map_unordered(math.sqrt, items, progress=True))
            assert sorted(pairs) == [(0, 3.0), (1, 2.0), (2, 4.0), (3, 1.0)]
            assert ex.map(math.sqrt, items) == [3.0, 2.0, 4.0, 1.0]
            with pytest.raises(ValueError, match="math domain error"):
                ex.map(math.sqrt, [1.0, -1.0])


@pytest.mark.slow
def test_robustness_rows_identical_on_dask_and_the_process_pool(robot, dask_address):
    pool = run_report(6, 0, robot, scheduler="processes:2", progress=False)
    dask = run_report(6, 0, robot, scheduler=dask_address, progress=False)
    assert [r["problem"] for r in pool["rows"]] == [p.name for p in random_problems(6, 0, robot)]
    assert {r["outcome"] for r in pool["rows"]} >= {"verified", "infeasible"}  # both kinds compared
    assert_same_rows(dask["rows"], pool["rows"])
    assert pool["summary"]["crashed"] == 0 and dask["summary"]["scheduler"] == dask_address


@pytest.mark.slow
def test_sweep_rows_identical_on_dask_and_the_process_pool(table3, dask_address):
    robots = [table3.robot, table3.robot.replace(friction=0.5), table3.robot.replace(gear_ratio=40, voltage_max_V=6)]
    pool = sweep_durations(table3, robots, intervals=20, workers=2, progress=False)
    dask = sweep_durations(table3, robots, intervals=20, progress=False, scheduler=dask_address)
    assert [r["task"] for r in pool] == ["table3#0", "table3#1", "table3#2"]
    assert pool[0]["verified"] and pool[2]["status"] == "infeasible"
    assert_same_rows(dask, pool)


@pytest.mark.slow
def test_bench_cli_identical_on_dask_local_and_the_process_pool(capsys):
    args = ["bench", str(ROOT / "problems" / "table3.yaml"), "--random", "1", "--no-progress", "--json"]
    reps = {}
    for spec in ("processes:2", "dask-local:2"):
        assert main(args + ["--scheduler", spec]) == 0
        reps[spec] = json.loads(capsys.readouterr().out)
    assert reps["dask-local:2"]["scheduler"] == "dask-local:2"
    assert [r["problem"] for r in reps["processes:2"]["rows"]] == ["table3", "random_0_000"]
    assert all(r["verified"] for r in reps["processes:2"]["rows"])
    assert_same_rows(reps["dask-local:2"]["rows"], reps["processes:2"]["rows"])
    a, b = reps["dask-local:2"]["aggregate"], reps["processes:2"]["aggregate"]
    assert {k: v for k, v in a.items() if "time" not in k} == {k: v for k, v in b.items() if "time" not in k}


# ------------------------------------------------------------------------------ streaming


def _fail_on_three(x):
    if x == 3:
        raise KeyboardInterrupt  # what Ctrl-C does mid-run
    return {"problem": f"p{x}", "square": x * x}


def test_an_interrupted_run_keeps_the_rows_it_finished(tmp_path):
    stream = RowStream.open(tmp_path / "run", {"command": "test"})
    with pytest.raises(KeyboardInterrupt):
        collect_rows(_fail_on_three, [1, 2, 3, 4], ["p1", "p2", "p3", "p4"], scheduler="processes:1",
                     stream=stream, progress=False)
    stream.close()
    assert read_rows(tmp_path / "run" / ROWS_FILE) == {"p1": {"problem": "p1", "square": 1},
                                                       "p2": {"problem": "p2", "square": 4}}


@pytest.mark.slow
def test_resume_skips_finished_problems_and_gives_the_same_rows(robot, tmp_path):
    out = tmp_path / "robust"
    info = report_run_info(0, MODEL)
    with RowStream.open(out, info) as stream:
        full = run_report(3, 0, robot, scheduler="processes:1", stream=stream, progress=False)
    lines = (out / ROWS_FILE).read_text().splitlines()
    assert len(lines) == 3 and [json.loads(x) for x in lines] == full["rows"]  # in order: one process
    # an interruption: the first row written, the second cut short
    (out / ROWS_FILE).write_text(lines[0] + "\n" + lines[1][: len(lines[1]) // 2])
    with pytest.raises(ProblemFileError, match="seed"):
        RowStream.open(out, report_run_info(1, MODEL), resume=True)
    with RowStream.open(out, info, resume=True) as stream:
        assert list(stream.done) == [full["rows"][0]["problem"]]
        again = run_report(3, 0, robot, scheduler="processes:1", stream=stream, progress=False)
    assert again["summary"]["resumed"] == 1
    assert_same_rows(again["rows"], full["rows"])
    assert again["rows"][0] == full["rows"][0]  # taken from the file (same timing), not solved again
    assert again["rows"][1]["solve_time_s"] != full["rows"][1]["solve_time_s"]  # solved again
    assert {k: v for k, v in again["summary"].items() if k not in ("wall_time_s", "resumed")} == \
        {k: v for k, v in full["summary"].items() if k not in ("wall_time_s", "resumed")}
    rows = read_rows(out / ROWS_FILE)
    assert len((out / ROWS_FILE).read_text().splitlines()) == 3 and set(rows) == {r["problem"] for r in full["rows"]}


@pytest.mark.slow
def test_bench_cli_streams_and_resumes(capsys, tmp_path):
    out = tmp_path / "bench"
    args = ["bench", str(ROOT / "problems" / "table3.yaml"), "--random", "1", "--no-progress", "--json",
            "--scheduler", "processes:1", "--out", str(out)]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    assert sorted(p.name for p in out.iterdir()) == ["bench.json", "bench.png", "rows.jsonl", "run.json"]
    assert json.loads((out / "bench.json").read_text())["rows"] == first["rows"]
    assert main(args) == 2 and "--resume" in capsys.readouterr().err  # exists: refused
    lines = (out / ROWS_FILE).read_text().splitlines()
    (out / ROWS_FILE).write_text(lines[0] + "\n")
    assert main(args + ["--resume"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["resumed"] == 1
    assert_same_rows(again["rows"], first["rows"])


@pytest.mark.slow
def test_sweep_cli_streams_rows_keyed_by_task(capsys, tmp_path):
    out = tmp_path / "sweep"
    args = ["sweep", str(ROOT / "problems" / "table3.yaml"), "--friction", "0.25,0.5", "--intervals", "20",
            "--scheduler", "processes:1", "--no-progress", "--json", "--out", str(out)]
    assert main(args) == 0
    rep = json.loads(capsys.readouterr().out)
    assert [r["task"] for r in rep["rows"]] == ["table3#0", "table3#1"]
    assert [r["friction"] for r in rep["rows"]] == [0.25, 0.5] and all(r["verified"] for r in rep["rows"])
    assert set(read_rows(out / ROWS_FILE, key="task")) == {"table3#0", "table3#1"}
    assert json.loads((out / "sweep.json").read_text())["rows"] == rep["rows"]
    assert main(args[:2] + ["--intervals", "20"]) == 2 and "--gear-ratio" in capsys.readouterr().err  # no axis


@pytest.mark.slow
def test_robustness_script_streams_and_rejects_a_bad_scheduler(tmp_path):
    import subprocess
    import sys

    script = str(ROOT / "benchmarks" / "robustness_report.py")
    bad = subprocess.run([sys.executable, script, "--scheduler", "threads"], capture_output=True, text=True)
    assert bad.returncode == 2 and "--scheduler" in bad.stderr
    out = tmp_path / "robust"
    ok = subprocess.run([sys.executable, script, "--count", "2", "--scheduler", "processes:1", "--no-progress",
                         "--json", "--out", str(out)], capture_output=True, text=True, cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr
    rep = json.loads(ok.stdout)
    assert json.loads((out / "summary.json").read_text()) == rep
    assert set(read_rows(out / ROWS_FILE)) == {"robust_0_000", "robust_0_001"} == {r["problem"] for r in rep["rows"]}


@pytest.mark.slow
def test_bench_rows_from_shared_planners_equal_fresh_solves():
    """The benchmark's problems of one robot share one planner per constraint set in a process
    (``planner.solve.api.shared_planner``): each row's durations, statuses and iterations equal those of a
    fresh ``solve()`` of the same problem, whatever was solved before on that planner."""
    import dataclasses

    from planner.runs.bench import BENCH_MESH, bench_one
    from planner.runs.bench import random_problems as bench_problems
    from planner.solve.api import _planner, solve

    problems = [p.replace(robot=dataclasses.replace(p.robot)) for p in bench_problems(3, 5, MODEL)]
    rows = [bench_one(p) for p in problems]
    assert _planner.cache_info().currsize >= 2          # one for cones, one for full: reused
    for p, row in zip(problems, rows, strict=True):
        for cs in ("cones", "full"):
            fresh = solve(p.with_settings(constraints=cs), method=BENCH_MESH, starts=1, refine=False)
            assert row[f"{cs}_duration_s"] == fresh.duration_s
            assert row[f"{cs}_status"] == fresh.status.value
            assert row[f"{cs}_iterations"] == fresh.iterations

"""Rows of long runs streamed to a folder as they arrive, so an interrupted run keeps them and resumes.

The folder of ``omniplan bench --out DIR`` (and of ``omniplan sweep`` and the robustness report):

* ``run.json`` -- what was run (command, seed, robot, mesh ...), written first; ``--resume``
  refuses a folder whose ``run.json`` differs (the rows would mix two runs);
* ``rows.jsonl`` -- one JSON object per finished task, appended (and flushed to disk) the moment
  it arrives, in completion order; each row is keyed by a field (``problem`` for the benchmark and
  the robustness report, ``task`` for the sweep);
* the summary (``bench.json`` ...), written when the run completes.

``--resume`` reads ``rows.jsonl`` (dropping a line cut short by the interruption), skips the tasks
whose key it holds and appends the others. Rows read back are JSON: NaN and infinities are ``null``
(:func:`planner.io.jsonable.jsonable`); the rows a streamed run returns are normalised the same way, so
a resumed run returns the same rows as an uninterrupted one.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Callable, Sequence
from pathlib import Path

from planner.errors import ProblemFileError
from planner.io.jsonable import jsonable
from planner.runs.executors import make_executor

#: The streamed rows, one JSON object a line.
ROWS_FILE = "rows.jsonl"
#: What was run (compared on ``--resume``).
RUN_FILE = "run.json"


def _normal(obj):
    """``obj`` as it reads back from JSON (NumPy values to Python, non-finite floats to None)."""
    return json.loads(json.dumps(jsonable(obj)))


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def read_rows(path, key: str = "problem") -> dict:
    """The rows of a ``rows.jsonl`` by key (a later row of the same key wins).

    Lines that are not a JSON object holding ``key`` (the cut-off last line of an interrupted
    run) are skipped.

    Parameters
    ----------
    path : path
        The ``rows.jsonl`` file.
    key : str
        The field that names a row.

    Returns
    -------
    dict of str to dict
    """
    rows = {}
    for line in Path(path).read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(row, dict) and key in row:
            rows[str(row[key])] = row
    return rows


class RowStream:
    """An output folder receiving rows as they arrive (module docstring). Use :meth:`open`.

    Attributes
    ----------
    directory : Path
    key : str
        The row field that names a task.
    done : dict of str to dict
        Rows already in ``rows.jsonl`` when the stream was opened (``--resume``), by key.
    """

    def __init__(self, directory: Path, key: str, done: dict):
        self.directory = Path(directory)
        self.key = key
        self.done = dict(done)
        self._file = (self.directory / ROWS_FILE).open("a")

    @classmethod
    def open(cls, directory, run: dict, force: bool = False, resume: bool = False,
             key: str = "problem") -> RowStream:
        """Open (or, with ``resume``, reopen) the output folder ``directory``.

        Parameters
        ----------
        directory : path
        run : dict
            What is run (JSON-able); written to ``run.json``, compared with it on ``resume``.
        force : bool
            Replace an existing folder (its rows are lost).
        resume : bool
            Keep the rows of an existing folder of the same run and skip their tasks (a missing
            folder starts afresh).
        key : str
            The row field that names a task.

        Raises
        ------
        ProblemFileError
            The folder exists (without ``force`` or ``resume``), is not a folder, or holds another run.
        """
        d = Path(directory)
        run = _normal(run)
        if d.exists() and not d.is_dir():
            raise ProblemFileError(str(d), "--out", "exists and is not a folder")
        done = {}
        if resume and d.exists():
            done = cls._resumable(d, run, key)
        elif d.exists() and force:
            shutil.rmtree(d)
        elif d.exists():
            raise ProblemFileError(str(d), "--out", "the output folder exists; pass --force to replace it "
                                   "or --resume to continue its run")
        d.mkdir(parents=True, exist_ok=True)
        _write_atomic(d / RUN_FILE, json.dumps(run, indent=2) + "\n")
        return cls(d, key, done)

    @staticmethod
    def _resumable(d: Path, run: dict, key: str) -> dict:
        """The rows of an existing folder ``d`` of the same ``run``; rewrites ``rows.jsonl`` without torn lines."""
        run_file = d / RUN_FILE
        if run_file.exists():
            try:
                old = json.loads(run_file.read_text())
            except json.JSONDecodeError as exc:
                raise ProblemFileError(str(run_file), "", f"unreadable ({exc}); cannot resume") from None
            for k in sorted(set(old) | set(run)):
                if old.get(k) != run.get(k):
                    raise ProblemFileError(str(run_file), k, f"this folder holds a run with {k} = {old.get(k)!r}, "
                                           f"not {run.get(k)!r}; resume with the same options or use another --out")
        rows_file = d / ROWS_FILE
        done = read_rows(rows_file, key) if rows_file.exists() else {}
        _write_atomic(rows_file, "".join(json.dumps(r) + "\n" for r in done.values()))
        return done

    def append(self, row: dict) -> dict:
        """Append one row to ``rows.jsonl`` and flush it to disk; returns the row as written (JSON)."""
        row = _normal(row)
        self._file.write(json.dumps(row) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        return row

    def write_json(self, name: str, obj) -> Path:
        """Write ``obj`` as ``name`` in the folder (atomically: a temporary file renamed into place)."""
        path = self.directory / name
        _write_atomic(path, json.dumps(jsonable(obj), indent=2) + "\n")
        return path

    def close(self) -> None:
        """Close ``rows.jsonl``."""
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def collect_rows(fn: Callable, items: Sequence, keys: Sequence[str], scheduler=None, workers: int | None = None,
                 stream: RowStream | None = None, progress: bool = True, desc: str = "tasks",
                 unit: str = "task") -> list:
    """``[fn(item) for item in items]`` on a scheduler, each row streamed as it arrives.

    Parameters
    ----------
    fn : callable
        A module-level function of one item returning a dict (a row).
    items : sequence
        Picklable task arguments.
    keys : sequence of str
        The name of each task's row (the value of ``stream.key`` in the row ``fn`` returns).
    scheduler : str or SchedulerSpec, optional
        Where to run (:func:`planner.runs.executors.make_executor`; default ``processes``).
    workers : int, optional
        Worker count when the spec gives none.
    stream : RowStream, optional
        Where rows go as they arrive; its rows from an earlier run are reused, their tasks skipped.
    progress : bool
        tqdm progress bar over the tasks still to run.
    desc, unit : str
        The bar's label and unit.

    Returns
    -------
    list
        The rows, in the order of ``items`` (as JSON reads them back when ``stream`` is given).
    """
    items, keys = list(items), [str(k) for k in keys]
    if stream is not None and len(set(keys)) != len(keys):
        dup = next(k for k in keys if keys.count(k) > 1)
        raise ProblemFileError(str(stream.directory), "--out", f"two tasks are both named {dup!r}: "
                               f"{ROWS_FILE} keys its rows by name")
    done = stream.done if stream is not None else {}
    out = [done.get(k) for k in keys]
    todo = [i for i, k in enumerate(keys) if k not in done]
    if todo:
        with make_executor(scheduler, workers=workers) as ex:
            for j, row in ex.map_unordered(fn, [items[i] for i in todo], progress=progress, desc=desc, unit=unit):
                out[todo[j]] = stream.append(row) if stream is not None else row
    return out


def stream_from_args(args, run: dict, key: str = "problem") -> RowStream | None:
    """The :class:`RowStream` of a command's ``--out``, ``--force`` and ``--resume`` (``None`` without ``--out``).

    Raises
    ------
    ProblemFileError
        ``--resume`` without ``--out`` or with ``--force``, or the folder cannot be used (exit 2).
    """
    out, force, resume = getattr(args, "out", None), getattr(args, "force", False), getattr(args, "resume", False)
    if resume and not out:
        raise ProblemFileError("--resume", "", "needs --out DIR (the folder whose rows.jsonl it continues)")
    if resume and force:
        raise ProblemFileError("--resume", "", "contradicts --force (which discards the folder's rows)")
    return RowStream.open(out, run, force=force, resume=resume, key=key) if out else None

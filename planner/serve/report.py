"""``omniplan solve --html FILE``: one self-contained HTML file with the page's field view, playback and
plots of a plan (the page's scripts and style inlined, the plan embedded): it opens without a server or a
network, for sharing a plan."""

from __future__ import annotations

import json
import os
import re
import tempfile
from pathlib import Path

from planner.errors import ProblemFileError
from planner.io.jsonable import jsonable
from planner.serve.view import baseline_view, plan_view, robot_view

__all__ = ["MARKERS", "SCRIPTS", "STATIC", "report_html", "write_report"]

#: The page's files (``index.html``, ``style.css`` and the scripts :data:`SCRIPTS`).
STATIC = Path(__file__).resolve().parent / "static"

#: The page's scripts, in the order ``static/index.html`` loads them: the report inlines each in its place.
#: A script added to (or removed from) the page is added here too, or :func:`report_html` refuses.
SCRIPTS = ("dom.js", "api.js", "problem.js", "status.js", "field.js", "plots.js", "panel.js", "files.js", "app.js")


def _script_marker(name: str) -> str:
    """The line of ``static/index.html`` that loads the script ``name``."""
    return f'<script src="static/{name}"></script><!--OMNIPLAN:JS-->'


#: The lines of ``static/index.html`` the report replaces: the style, the embedded data, each script
#: (keyed by its file name).
MARKERS = {"css": '<link rel="stylesheet" href="static/style.css"><!--OMNIPLAN:CSS-->',
           "data": "<!--OMNIPLAN:DATA-->",
           **{name: _script_marker(name) for name in SCRIPTS}}


def _script_safe(text: str) -> str:
    """``text`` that cannot end the ``<script>`` element it is placed in."""
    return text.replace("</", "<\\/")


def report_html(problem, report, problem_data: dict, problem_name: str, robot_name: str) -> str:
    """The report's HTML text.

    Parameters
    ----------
    problem : Problem
    report : SolveReport
        What ``omniplan solve`` found (:func:`planner.io.report.solve_report`).
    problem_data : dict
        The problem file as plain data (drawn as the page draws it).
    problem_name, robot_name : str
        The file names shown.
    """
    page = (STATIC / "index.html").read_text(encoding="utf-8")
    loaded = re.findall(r"""<script\b[^>]*\bsrc\s*=\s*["']?([^"'\s>]+)""", page)
    if loaded != [f"static/{name}" for name in SCRIPTS]:
        raise RuntimeError(f"planner/serve/static/index.html loads the scripts {loaded}, but "
                           f"planner/serve/report.py's SCRIPTS inlines {list(SCRIPTS)}: make them agree, in order")
    for key, marker in MARKERS.items():
        if marker not in page:
            raise RuntimeError(f"planner/serve/static/index.html lacks the {key} marker {marker!r}")
    css = (STATIC / "style.css").read_text(encoding="utf-8")
    scripts = {name: (STATIC / name).read_text(encoding="utf-8") for name in SCRIPTS}
    data = {"problem_data": problem_data, "problem_name": problem_name, "robot_name": robot_name,
            "summary": report.summary,
            "view": {"robot": robot_view(problem.robot), "plan": plan_view(problem, report.result, "solve"),
                     "baseline": baseline_view(report.baseline)}}
    blob = json.dumps(jsonable(data), separators=(",", ":"))
    page = (page.replace(MARKERS["css"], f"<style>\n{css}\n</style>")
            .replace(MARKERS["data"], f"<script>window.OMNIPLAN_REPORT = {_script_safe(blob)};</script>"))
    for name, text in scripts.items():
        page = page.replace(MARKERS[name], f"<script>\n{_script_safe(text)}\n</script>")
    return page


def write_report(path, html: str) -> Path:
    """Write ``html`` to ``path`` atomically (a temporary file renamed: never half-written).

    Raises
    ------
    ProblemFileError
        The folder does not exist or cannot be written (``--html``).
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ProblemFileError(str(path), "--html", f"the folder {folder} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=folder)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(html)
        os.replace(tmp, path)
    except OSError as exc:
        raise ProblemFileError(str(path), "--html", f"cannot write: {exc.strerror or exc}") from None
    return path

"""``omniplan serve``'s arguments, checked before any server starts, and ``solve --html``'s."""

import json
import re

import pytest

from planner.cli.main import main
from planner.cli.serve import is_loopback
from tests.conftest import ROOT


@pytest.mark.parametrize("host, loopback", [("127.0.0.1", True), ("127.1.2.3", True), ("localhost", True),
                                            ("::1", True), ("[::1]", True), ("0.0.0.0", False),
                                            ("192.168.1.5", False), ("::", False), ("example.org", False)])
def test_loopback_names(host, loopback):
    assert is_loopback(host) is loopback


def test_bad_arguments_are_exit_2_before_the_server_starts(capsys, tmp_path):
    assert main(["serve", str(tmp_path / "missing.yaml")]) == 2
    assert "missing.yaml: PROBLEM: does not exist" in capsys.readouterr().err
    assert main(["serve", "--port", "70000"]) == 2
    assert "expected a port 1..65535" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text((ROOT / "problems" / "table3.yaml").read_text().replace("robot: ", "robot: nowhere/"))
    assert main(["serve", str(bad), "--json"]) == 2
    err = json.loads(capsys.readouterr().out)["error"]
    assert err["field"] == "robot" and err["file"] == str(bad)


def test_solve_html_refuses_a_missing_folder_before_solving(capsys, tmp_path):
    out = tmp_path / "nowhere" / "report.html"
    assert main(["solve", str(ROOT / "problems" / "table3.yaml"), "--html", str(out), "--json"]) == 2
    err = json.loads(capsys.readouterr().out)["error"]
    assert err["field"] == "--html" and "does not exist" in err["reason"]
    assert not out.parent.exists()


def test_solve_html_writes_one_self_contained_file(capsys, tmp_path):
    out = tmp_path / "report.html"
    assert main(["solve", str(ROOT / "problems" / "table3.yaml"), "--html", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    html = out.read_text()
    assert rep["html"] == str(out)
    assert "<script src=" not in html and 'rel="stylesheet"' not in html     # inlined, nothing to fetch
    external = r"""(src|href)\s*=\s*["']?(https?:)?//|url\(["']?(https?:)?//|@import|fetch\(["']https?:"""
    assert not re.search(external, html)
    data = json.loads(html.split("window.OMNIPLAN_REPORT = ", 1)[1].split(";</script>", 1)[0])
    assert data["summary"]["optimal"]["duration_s"] == pytest.approx(rep["optimal"]["duration_s"], rel=1e-12)
    assert data["view"]["plan"]["t_s"][-1] == pytest.approx(rep["optimal"]["duration_s"], abs=1e-5)
    assert data["problem_data"]["goal"]["speed"] == 0.3          # the file as written, for the field view
    assert [p.name for p in tmp_path.iterdir()] == ["report.html"]        # no temporary file left behind


def test_the_report_inlines_exactly_the_scripts_the_page_loads():
    """``planner.serve.report.SCRIPTS`` and ``index.html``'s ``<script src>`` list agree, in order; a page
    that loads another script is refused loudly (the report would miss it)."""
    from planner.serve import report

    page = (report.STATIC / "index.html").read_text()
    loaded = re.findall(r'<script src="static/([\w.]+)"></script>', page)
    assert tuple(loaded) == tuple(report.SCRIPTS)
    assert all((report.STATIC / name).is_file() for name in loaded)

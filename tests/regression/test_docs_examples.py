"""The README's and the documentation's Python examples run as written (from the repository root).

Each ``python`` block of a page runs in one namespace, in order, so a page's later blocks may use
its earlier ones; a block that prints nothing is still executed. A block whose first line is
``# not run`` (with its reason) is skipped: the bag reader of ``outputs.md``, which reads what a shell
command above it writes.
"""

import re

import pytest

from tests.conftest import ROOT

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def _pages_with_code():
    return [p for p in PAGES if BLOCK.search(p.read_text())]


@pytest.mark.slow
@pytest.mark.parametrize("page", _pages_with_code(), ids=lambda p: p.name)
def test_examples_run(page, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    namespace = {"__name__": f"docs_{page.stem}"}
    for i, code in enumerate(BLOCK.findall(page.read_text())):
        if code.startswith("# not run"):
            continue
        exec(compile(code, f"{page.name}[block {i}]", "exec"), namespace)


def test_every_page_with_python_is_covered():
    assert {p.name for p in _pages_with_code()} >= {"README.md", "limits.md"}

"""The real-browser tests: headless Chromium (Debian's ``chromium``) driven by Playwright, against
``omniplan serve`` started in this process on a free loopback port.

Without a browser or Playwright every test here is skipped, with the reason and how to get them (shown
by pytest's ``-rs`` summary, which ``pyproject.toml`` turns on): never silently.
"""

import os
import shutil
import socket
import threading
import time

import pytest

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage"]
HOW = ("install a browser to run them: as root `apt-get install -y chromium` (Debian's package, "
       "/usr/bin/chromium; or set OMNIPLAN_CHROMIUM to another Chromium) and `pip install -e \".[dev]\"` (Playwright)")


def chromium_path() -> str | None:
    """The Chromium to drive: ``$OMNIPLAN_CHROMIUM``, else ``chromium`` on the PATH."""
    return os.environ.get("OMNIPLAN_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="session")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip(f"browser tests skipped: Playwright is not installed; {HOW}")
    exe = chromium_path()
    if exe is None:
        pytest.skip(f"browser tests skipped: no Chromium found; {HOW}")
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=exe, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class RunningServer:
    """``uvicorn`` serving ``app`` in a thread on 127.0.0.1 (stopped by :meth:`stop`)."""

    def __init__(self, app):
        import uvicorn

        self.port = free_port()
        self.server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=self.port, log_level="warning"))
        self.thread = threading.Thread(target=self.server.run, daemon=True)
        self.thread.start()
        deadline = time.monotonic() + 30
        while not self.server.started:
            if time.monotonic() > deadline or not self.thread.is_alive():
                raise RuntimeError("the test server did not start")
            time.sleep(0.05)
        self.url = f"http://127.0.0.1:{self.port}/"

    def stop(self):
        self.server.should_exit = True
        self.thread.join(10)

"""Browser-test support shared by the tuner pages' tests: Debian's chromium driven by Playwright.

:func:`tuner_page` serves a tuner session on 127.0.0.1, opens it in a headless
chromium whose every request goes through a route that lets only 127.0.0.1 /
localhost through (and records the rest), waits for the first update and its
slow part, and yields a :class:`Page` to read and move the page's Bokeh models.

Without chromium (or Playwright) the test is skipped with the reason, unless
``DVSC_REQUIRE_BROWSER=1`` (CI sets it: ``.ci/run`` installs chromium), then it fails.
"""

from __future__ import annotations

import html
import os
import re
import shutil
import tempfile
from contextlib import contextmanager
from urllib.parse import urlparse

import numpy as np
import pytest

from dvsc.tune.server import start_server

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--disable-default-apps", "--disable-extensions"]
LOCAL_HOSTS = {"127.0.0.1", "localhost"}
WAIT_MS = 90_000  # one update takes ~0.1-0.5 s; a loaded CI machine gets a wide margin


def _chromium() -> str:
    reason = None
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        reason = "the Python package playwright is not installed (pip install playwright; no browser download needed)"
    exe = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None)
    if reason is None and exe is None:
        reason = "no chromium executable (install Debian's: apt-get install chromium)"
    if reason is not None:
        if os.environ.get("DVSC_REQUIRE_BROWSER") == "1":
            pytest.fail(f"DVSC_REQUIRE_BROWSER=1 but {reason}")
        pytest.skip(reason)
    return exe


class Page:
    """The tuner page and what the tests read from it."""

    def __init__(self, page, server, external):
        self.page, self.server, self.external = page, server, external

    def js(self, code: str, arg=None):
        return self.page.evaluate(code, arg)

    def model(self, name: str, attr: str):
        return self.js("([n, a]) => { const v = Bokeh.documents[0].get_model_by_name(n)[a];"
                       " return (v && v.length !== undefined && typeof v !== 'string') ? Array.from(v) : v }",
                       [name, attr])

    def tags(self) -> list:
        return self.model("status", "tags")

    def set(self, name: str, value, attr: str = "value") -> None:
        self.js("([n, a, v]) => { Bokeh.documents[0].get_model_by_name(n)[a] = v }", [name, attr, value])

    def wait_update(self, before: int, *, slow: int | None = None) -> None:
        self.page.wait_for_function(
            "([n, s]) => { const t = Bokeh.documents[0].get_model_by_name('status').tags;"
            " return t[0] > n && (s === null || t[1] > s) && "
            "Bokeh.documents[0].get_model_by_name('status').text.startsWith('up to date') }",
            arg=[before, slow], timeout=WAIT_MS)

    def settle(self, widgets: dict, expected, *, slow: bool = False) -> None:
        """Set widget values and wait until the page shows ``expected`` settings (and their slow part)."""
        for name, value in widgets.items():
            self.set(name, value)
        self.page.wait_for_function(
            "([lab, slow]) => { const m = Bokeh.documents[0].get_model_by_name('status');"
            " return m.tags[2] === lab && m.text.startsWith('up to date') && (!slow || m.tags[3] === lab) }",
            arg=[expected.label(), slow], timeout=WAIT_MS)

    def readout(self) -> dict[str, str]:
        text = self.model("readout", "text")
        return {html.unescape(k): html.unescape(v) for k, v in re.findall(r"<th>(.*?)</th><td>(.*?)</td>", text)}

    def readout_rows(self) -> dict[str, tuple]:
        """A readout table of several columns (the two-actuator page): row name -> the cells' texts."""
        text = self.model("readout", "text")
        rows = {}
        for row in re.findall(r"<tr>(.*?)</tr>", text):
            head = re.findall(r"<th>(.*?)</th>", row)
            cells = re.findall(r"<td[^>]*>(.*?)</td>", row)
            if head and cells:
                rows[html.unescape(head[0])] = tuple(html.unescape(c) for c in cells)
        return rows

    def column(self, source: str, col: str) -> np.ndarray:
        v = self.js("([n, c]) => Array.from(Bokeh.documents[0].get_model_by_name(n).data[c])", [f"src_{source}", col])
        return np.array([np.nan if x is None else x for x in v], float)


@contextmanager
def tuner_page(session, *, viewport=(1600, 1000)):
    """Serve ``session``, open it in chromium and yield a :class:`Page` once the first update and slow part are shown."""
    exe = _chromium()
    from playwright.sync_api import sync_playwright

    server = start_server(session, port=0)
    external: list[str] = []

    def route(r):
        u = urlparse(r.request.url)
        if u.scheme in ("data", "blob") or u.hostname in LOCAL_HOSTS:
            r.continue_()
        else:
            external.append(r.request.url)
            r.abort()

    profile = tempfile.mkdtemp(prefix="dvsc-tune-chromium-")
    try:
        with sync_playwright() as pw:
            ctx = pw.chromium.launch_persistent_context(profile, executable_path=exe, headless=True, args=CHROMIUM_ARGS,
                                                        viewport={"width": viewport[0], "height": viewport[1]})
            try:
                ctx.route("**/*", route)
                page = ctx.new_page()
                page.goto(server.url)
                p = Page(page, server, external)
                page.wait_for_function("() => window.Bokeh && Bokeh.documents.length > 0", timeout=WAIT_MS)
                p.wait_update(0, slow=0)
                yield p
            finally:
                ctx.close()
    finally:
        server.stop()
        shutil.rmtree(profile, ignore_errors=True)
    assert external == [], f"the page asked for non-local addresses: {external}"


def served_command(cmd: list, cwd, on_url, *, start_timeout: float = 240.0) -> tuple:
    """Run ``dvsc tune ...`` (``cmd``) in a process of its own until it serves, call ``on_url(url)``, stop it with
    SIGINT; ``(stderr lines up to the URL, return code, the rest of stderr)``."""
    import signal
    import subprocess
    import time

    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.Popen(cmd, cwd=cwd, env=env, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        lines, url, t0 = [], None, time.monotonic()
        while url is None and time.monotonic() - t0 < start_timeout:
            line = p.stderr.readline()
            if not line:
                break
            lines.append(line)
            m = re.search(r"serving .* at (http://127\.0\.0\.1:\d+/)", line)
            url = m.group(1) if m else None
        assert url is not None, "".join(lines)
        on_url(url)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    return lines, p.returncode, err

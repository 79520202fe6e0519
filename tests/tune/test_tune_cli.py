"""``dvsc tune FILE``: checked like ``dvsc check`` before anything starts, a port in use named, a real run served."""

from __future__ import annotations

import os
import re
import socket
import sys
import threading
import urllib.request

import pytest
import typer
from typer.testing import CliRunner

from dvsc.commands import project as project_cmd
from dvsc.commands import tune as tune_cmd

from browser_support import served_command
from tune_helpers import CHAPTER5, ROOT

BAD = """
[plant]
kind = "tf"
num = [1]
den = [1, 0, 0]
ts = 1e-3
[target]
method = "kalman"
Q = -1
[dvsc]
alpha = 1.5
dt = 1e-3
phi = 1e-3
[hyperplane]
method = "qltr"
rho = [1e4]
[observer]
augmentaton = "bias"
"""


@pytest.fixture(scope="module")
def app():
    a = typer.Typer()
    project_cmd.register(a)
    tune_cmd.register(a)
    return a


@pytest.fixture(autouse=True)
def _blas_env(monkeypatch):
    """The command sets OPENBLAS_NUM_THREADS & co. for its process: keep this test process's environment as it was."""
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        if var in os.environ:
            monkeypatch.setenv(var, os.environ[var])
        else:
            monkeypatch.delenv(var, raising=False)


@pytest.fixture
def no_server(monkeypatch):
    """Fail the test if anything designs or serves."""
    from dvsc.tune import server, session

    def boom(*a, **k):
        raise AssertionError("the tuner started work it should not have")

    monkeypatch.setattr(session.TuneSession, "warm_up", boom)
    monkeypatch.setattr(server, "start_server", boom)
    monkeypatch.setattr(server, "serve", boom)


def test_invalid_file_gets_the_check_problems_and_exit_2(app, tmp_path, no_server):
    bad = tmp_path / "bad.toml"
    bad.write_text(BAD)
    check = CliRunner().invoke(app, ["check", str(bad)])
    tune = CliRunner().invoke(app, ["tune", str(bad), "--no-browser", "--port", "0"])
    assert check.exit_code == 2 and tune.exit_code == 2
    assert tune.stderr == check.stderr
    assert "3 problem(s)" in tune.stderr and "observer.augmentaton" in tune.stderr and "dvsc.alpha" in tune.stderr
    assert not [t for t in threading.enumerate() if t.name == "dvsc-tune-server"]


def test_port_in_use_is_one_line_naming_it(app, no_server):
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen()
    port = s.getsockname()[1]
    try:
        r = CliRunner().invoke(app, ["tune", str(CHAPTER5), "--no-browser", "--port", str(port)])
    finally:
        s.close()
    assert r.exit_code != 0
    assert r.stderr.strip().splitlines() == [f"error: port {port} on 127.0.0.1 is in use; choose another with --port"]


def test_help_lists_the_options(app):
    r = CliRunner().invoke(app, ["tune", "--help"])
    assert r.exit_code == 0 and "--port" in r.output and "--no-browser" in r.output


_MAIN = ("import sys, typer\n"
         "from dvsc.commands import project, tune\n"
         "app = typer.Typer(); project.register(app); tune.register(app)\n"
         "try:\n    app(sys.argv[1:])\n"
         "except KeyboardInterrupt:\n    sys.stderr.write('interrupted\\n'); sys.exit(130)\n")


def test_command_serves_the_page_until_ctrl_c(tmp_path):
    """The real command in a process of its own: check, design once, serve on 127.0.0.1, stop on SIGINT."""
    def check(url):
        page = urllib.request.urlopen(url, timeout=60).read().decode()
        assert "/static/js/bokeh.min.js" in page and "cdn.bokeh.org" not in page  # BokehJS from the server itself
        js = urllib.request.urlopen(url + re.search(r'src="/(static/js/bokeh\.min\.js[^"]*)"', page).group(1),
                                    timeout=60).read()
        assert len(js) > 100_000

    lines, rc, err = served_command([sys.executable, "-c", _MAIN, "tune", str(CHAPTER5), "--no-browser", "--port",
                                     "0"], ROOT, check)
    assert rc == 130, err
    assert lines[0].startswith(f"... designing {CHAPTER5}")

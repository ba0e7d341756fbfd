"""`gaitstudio serve` as a real process: binds loopback, prints the URL with its token, serves the
page only with it; `--no-token` off loopback is refused (exit 2)."""

from __future__ import annotations

import re
import subprocess
import sys
import time
import urllib.error
import urllib.request

import pytest

from app.cli import main


def test_serve_demo_serves_the_studio_page(tmp_path):
    cmd = [sys.executable, "-m", "app", "--data-dir", str(tmp_path), "serve", "--port", "0"]
    proc = subprocess.Popen(
        [*cmd, "--demo"], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True
    )
    try:
        deadline, url = time.monotonic() + 60, None
        while url is None and time.monotonic() < deadline:
            line = proc.stderr.readline()
            if not line and proc.poll() is not None:
                break
            m = re.search(r"studio on (http://127\.0\.0\.1:\d+/)\?token=([\w.~-]+)", line)
            url, token = m.groups() if m else (None, None)
        assert url, f"no studio URL with a token in the log (exit {proc.poll()})"
        with urllib.request.urlopen(f"{url}?token={token}", timeout=10) as r:
            assert r.status == 200 and b"<html" in r.read().lower()
        with pytest.raises(urllib.error.HTTPError) as e:
            urllib.request.urlopen(url, timeout=10)
        assert e.value.code == 403
    finally:
        proc.terminate()
        proc.wait(10)


def test_no_token_off_loopback_is_refused_before_anything_starts(tmp_path):
    cmd = [sys.executable, "-m", "app", "--data-dir", str(tmp_path), "serve", "--port", "0"]
    out = subprocess.run(
        [*cmd, "--host", "0.0.0.0", "--no-token", "--workers", "0"],
        capture_output=True, text=True, timeout=60, check=False,
    )  # fmt: skip
    assert out.returncode == 2 and "--no-token" in out.stderr and "Traceback" not in out.stderr


def test_an_unknown_lighting_is_refused_with_the_choices(capsys):  # in process: the parser
    with pytest.raises(SystemExit) as e:
        main(["serve", "--lighting", "disco", "--workers", "0"])
    err = capsys.readouterr().err
    assert e.value.code == 2 and "--lighting" in err and "'environment', 'plain'" in err

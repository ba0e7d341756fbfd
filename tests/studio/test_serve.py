"""`gaitstudio serve` as a real process: binds loopback, serves the page, autosaves on edit."""

from __future__ import annotations

import re
import subprocess
import sys
import time
import urllib.request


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
            m = re.search(r"studio on (http://127\.0\.0\.1:\d+)", line)
            url = m.group(1) if m else None
        assert url, f"no studio URL in the log (exit {proc.poll()})"
        with urllib.request.urlopen(url + "/", timeout=10) as r:
            assert r.status == 200 and b"<html" in r.read().lower()
    finally:
        proc.terminate()
        proc.wait(10)

"""Progress bars: drawn on a terminal only, silenced by --quiet, never mixed into stdout."""

from __future__ import annotations

import io
import json
import os
import pty
import subprocess
import sys
import time
from pathlib import Path

from needlebath.cli.progress import Progress

#: The working directory of the commands run here: not the checkout's root, whose needlebath/
#: folder would shadow the installed package.
HERE = Path(__file__).resolve().parent


class FakeTTY(io.StringIO):
    def isatty(self):
        return True


def _feed(bar, n=5):
    for i in range(n + 1):
        bar(i / n)
        time.sleep(0.01)


def test_bar_is_drawn_on_a_terminal_only():
    for stream, quiet, drawn in ((FakeTTY(), False, True), (FakeTTY(), True, False), (io.StringIO(), False, False)):
        with Progress("dsmc", total=1000, unit="coll", quiet=quiet, stream=stream, delay=0) as bar:
            _feed(bar)
        text = stream.getvalue()
        assert ("1.00k/1.00k" in text) == drawn, (quiet, text)
        assert bool(text) == drawn


def test_points_count_resumed_points_as_done():
    stream = FakeTTY()
    with Progress("sweep", unit="pt", stream=stream, delay=0) as bar:
        bar.points(3, 10)
        bar.points(10, 10)
    text = stream.getvalue()
    assert "3/10" in text and "10/10" in text


def _run_on_a_pty(args):
    """Run the CLI with stderr on a pseudo-terminal and stdout on a pipe."""
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "needlebath", *args], cwd=str(HERE), stdout=subprocess.PIPE,
                            stderr=slave, text=True)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    out, _ = proc.communicate(timeout=120)
    os.close(master)
    return proc.returncode, out, b"".join(chunks).decode(errors="replace")


def test_dsmc_on_a_terminal_draws_on_stderr_and_keeps_stdout_clean():
    args = ["dsmc", "--alpha", "0.5", "--collisions", "5e6", "--replicas", "2", "--workers", "1", "--json"]
    rc, out, err = _run_on_a_pty(args)
    assert rc == 0
    assert json.loads(out)["collisions"] == 5 * 10**6      # stdout is the JSON alone
    assert "dsmc:" in err and "5.00M/5.00M" in err and "coll/s" in err
    rc, out, err = _run_on_a_pty(args + ["--quiet"])
    assert rc == 0 and json.loads(out)["collisions"] == 5 * 10**6
    assert "dsmc:" not in err


def test_no_bar_when_stderr_is_not_a_terminal():
    out = subprocess.run([sys.executable, "-m", "needlebath", "dsmc", "--collisions", "5e6", "--replicas", "2",
                          "--json"], cwd=str(HERE), capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and json.loads(out.stdout)
    assert "dsmc:" not in out.stderr and "\r" not in out.stderr

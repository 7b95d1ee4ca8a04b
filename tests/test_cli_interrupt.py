"""SIGTERM, Ctrl-C and a second writer, with real signals on real subprocesses.

The sweep and validate runs use slow stand-in methods (registered by a small driver
script that then calls the real CLI), so the runs are long enough to interrupt and the
tests short; ``baseline`` runs the real regression points and is stopped early.
Every wait is bounded.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

#: The working directory of the commands run here: not the checkout's root, whose needlebath/
#: folder would shadow the installed package.
HERE = Path(__file__).resolve().parent

DRIVER = textwrap.dedent('''
    import math, os, sys, time
    import numpy as np
    from needlebath.result import Cost, Estimate, Provenance, record
    from needlebath.validation import points as runner
    from needlebath.validation import suite

    SLEEP = float(os.environ.get("NB_SLEEP", "0.2"))
    LONG_FROM = float(os.environ.get("NB_LONG_FROM", "2"))   # points from this alpha on take 120 s

    HANG = os.environ.get("NB_HANG") == "1"  # a clean-up that never ends (caught and slept through)

    def slow(scene, seed, collisions=1000, replicas=4, **_):
        try:
            time.sleep(SLEEP if scene.restitution < LONG_FROM else 120.0)
        except KeyboardInterrupt:
            if not HANG:
                raise
            time.sleep(120.0)
        rng = np.random.default_rng(seed)
        g = (1 + scene.restitution) / 2
        e = 0.5 / math.sqrt(collisions)
        return record(scene, Provenance.of("stand-in", seed), Estimate(g + e * rng.normal(), e),
                      Estimate(g + e * rng.normal(), e), Cost(collisions=collisions, wall_seconds=SLEEP))

    def slow_relax(scene, seed, gamma_T0, gamma_R0, times, **_):
        time.sleep(SLEEP)
        from needlebath.result import Relaxation
        t = np.asarray(times)
        return Relaxation(t, 0.5 + 0 * t, 0.5 + 0 * t, 0.01 + 0 * t, 0.01 + 0 * t, scene=scene,
                          cost=Cost(wall_seconds=SLEEP, cpu_seconds=SLEEP),
                          provenance=Provenance.of("stand-in", seed)).to_dict()

    for m in ("theory", "dsmc", "md"):
        runner.register_method(m, slow)
        runner.register_method(m, slow_relax, "relax")
    suite._warm_up = lambda methods, log, workers=1: {}   # nothing to compile for the stand-ins

    from needlebath.cli import main
    sys.exit(main(sys.argv[1:]))
''')


@pytest.fixture
def driver(tmp_path):
    path = tmp_path / "driver.py"
    path.write_text(DRIVER)
    return path


def _start(args, *, driver=None, sleep="0.2", long_from="2", hang=False):
    cmd = [sys.executable, str(driver), *args] if driver else [sys.executable, "-m", "needlebath", *args]
    env = dict(os.environ, NB_SLEEP=sleep, NB_LONG_FROM=long_from, NB_HANG="1" if hang else "0")
    # a session of its own: a signal to its process group is what a terminal's Ctrl-C does;
    # SIGINT at its default, as in a terminal's foreground job (a shell starts background
    # jobs, e.g. a CI runner launched with `&`, with SIGINT ignored, and Python then keeps it
    # ignored: these tests failed so in 3 runs launched that way)
    return subprocess.Popen(cmd, cwd=str(HERE), env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, preexec_fn=_default_sigint)


def _default_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _children(pid: int) -> set[int]:
    out = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            out.update(int(c) for c in (task / "children").read_text().split())
        except OSError:
            pass
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")  # a zombie has ended, only its exit status is left


def _wait_for(cond, timeout=60.0, what="condition"):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")


def _lines(path: Path) -> int:
    return len(path.read_text().splitlines()) if path.exists() else 0


def _finish(proc, timeout=30):
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise AssertionError("the process did not stop")
    return proc.returncode, out, err


def _assert_no_orphans(children):
    _wait_for(lambda: not any(_alive(c) for c in children), timeout=10, what="the workers to end")


@pytest.mark.parametrize("signum,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_sweep_pool_stops_on_signal_keeps_points_and_resumes(driver, tmp_path, signum, code):
    f = tmp_path / "s.jsonl"
    args = ["sweep", "--method", "dsmc", "--alpha", "0:1:40", "--collisions", "1000", "--workers", "2",
            "--resume", str(f), "--json"]
    # the 4 points below alpha = 0.1 take 0.2 s, the others 120 s: the workers are busy
    # with those when the signal comes, and must not be waited for
    proc = _start(args, driver=driver, long_from="0.1")
    _wait_for(lambda: _lines(f) >= 3, what="three finished points")
    children = _children(proc.pid)
    assert len(children) >= 2  # the pool's workers
    if signum == signal.SIGINT:
        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the whole process group gets it
    else:
        proc.send_signal(signum)            # a scheduler's SIGTERM: the parent only
    rc, out, err = _finish(proc)
    assert rc == code
    assert out == ""                       # no partial JSON on stdout
    last = err.strip().splitlines()
    assert len(last) == 1 and "Traceback" not in err, err
    assert f"interrupted by {signal.Signals(signum).name}" in last[0] and str(f) in last[0] \
        and "run the same command again" in last[0]
    _assert_no_orphans(children)
    kept = [json.loads(line) for line in f.read_text().splitlines()]
    assert 3 <= len(kept) <= 4 and all(r["status"] == "ok" for r in kept)
    # resume: the rest only, each point once
    proc = _start(args, driver=driver, sleep="0")
    rc, out, err = _finish(proc)
    assert rc == 0, err
    assert len(json.loads(out)["points"]) == 40
    recs = [json.loads(line) for line in f.read_text().splitlines()]
    assert len(recs) == 40 and len({r["point"] for r in recs}) == 40
    assert recs[:len(kept)] == kept        # the kept points were not recomputed


def test_inline_sweep_stops_on_sigterm_after_the_current_point(driver, tmp_path):
    """One worker (no pool): the signal stops the loop, the finished points stay."""
    f = tmp_path / "s.jsonl"
    proc = _start(["sweep", "--method", "dsmc", "--alpha", "0:1:40", "--collisions", "1000",
                   "--resume", str(f)], driver=driver)
    _wait_for(lambda: _lines(f) >= 2, what="two finished points")
    proc.send_signal(signal.SIGTERM)
    rc, out, err = _finish(proc)
    assert rc == 143 and len(err.strip().splitlines()) == 1
    n = _lines(f)
    assert 2 <= n < 40
    time.sleep(0.5)
    assert _lines(f) == n                  # nothing still running writes to it


def test_second_writer_is_refused_and_a_killed_writer_leaves_no_stale_lock(driver, tmp_path):
    f = tmp_path / "s.jsonl"
    args = ["sweep", "--method", "dsmc", "--alpha", "0:1:40", "--collisions", "1000", "--workers", "2",
            "--resume", str(f)]
    first = _start(args, driver=driver)
    _wait_for(lambda: _lines(f) >= 1, what="the first writer to start")
    second = _start(args, driver=driver)
    rc, out, err = _finish(second)
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and f"pid {first.pid}" in err and "another needlebath" in err
    children = _children(first.pid)
    first.kill()                           # SIGKILL, a crash: no clean-up at all
    _finish(first)
    _assert_no_orphans(children)           # the workers die with their parent (PR_SET_PDEATHSIG)
    n = _lines(f)
    third = _start(args, driver=driver, sleep="0")
    rc, out, err = _finish(third)
    assert rc == 0, err                    # the lock died with its holder
    assert _lines(f) == 40 and n < 40
    assert not Path(f"{f}.lock").exists()  # and its file went with the last holder


def test_validate_sigterm_leaves_no_worker_and_second_out_is_refused(driver, tmp_path):
    out_dir = tmp_path / "v"
    proc = _start(["validate", "--quick", "--out", str(out_dir), "--workers", "2"], driver=driver, sleep="0.1")
    points = out_dir / "points.jsonl"
    _wait_for(lambda: _lines(points) >= 4, what="four validation points")
    other = _start(["validate", "--quick", "--out", str(out_dir), "--workers", "2"], driver=driver)
    rc, out, err = _finish(other)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and f"--out {out_dir}" in err, err
    children = _children(proc.pid)
    assert len(children) >= 2
    proc.send_signal(signal.SIGTERM)
    rc, out, err = _finish(proc)
    assert rc == 143
    line = err.strip().splitlines()[-1]
    assert "interrupted by SIGTERM" in line and "points.jsonl" in line and "run the same command again" in line
    assert "Traceback" not in err
    _assert_no_orphans(children)
    assert all(json.loads(x) for x in points.read_text().splitlines())  # whole lines only
    assert not (out_dir / "points.jsonl.lock").exists()   # released, and its file removed
    from needlebath.validation.executors import output_lock
    with output_lock(points):              # free again
        pass


def test_baseline_second_writer_refused_and_sigterm_stops(tmp_path):
    base = tmp_path / "b.json"
    proc = _start(["baseline", "--out", str(base)])
    lock = tmp_path / "b.json.lock"
    _wait_for(lambda: lock.exists() and lock.read_text().strip() == str(proc.pid), what="the baseline's lock")
    other = _start(["baseline", "--out", str(base)])
    rc, out, err = _finish(other)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and f"pid {proc.pid}" in err, err
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    rc, out, err = _finish(proc)
    assert rc == 143
    line = err.strip().splitlines()[-1]
    assert "interrupted by SIGTERM" in line and "run the same command again" in line and "Traceback" not in err
    assert not base.exists() and not lock.exists()


TIME_LIMIT_DRIVER = textwrap.dedent('''
    import sys, time
    from needlebath.result import Cost, Estimate, Provenance, record
    from needlebath.scene import Scene
    from needlebath.validation import points
    from needlebath.validation.executors import run_points

    def slow(scene, seed, **_):
        time.sleep(120.0)
        return record(scene, Provenance.of("stand-in", seed), Estimate(0.5, 0.1), Estimate(0.5, 0.1), Cost())

    points.register_method("slow", slow)
    print("started", flush=True)
    try:   # each point in a child of its worker (time_limit): a grandchild of this process
        run_points([points.Point.make("slow", Scene(a), time_limit=300.0) for a in (0.1, 0.2, 0.3)], 0, workers=2)
    except KeyboardInterrupt:
        sys.exit(130)
''')


def test_pool_with_time_limited_points_stops_at_once(tmp_path):
    """A point with a time limit runs in a child of its pool worker; when the worker is
    killed that child must die too, or it keeps the worker's pipes (its sentinel among them)
    open and the parent waits for it at exit."""
    path = tmp_path / "driver.py"
    path.write_text(TIME_LIMIT_DRIVER)
    proc = subprocess.Popen([sys.executable, str(path)], cwd=str(HERE), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=_default_sigint)
    assert proc.stdout.readline().strip() == "started"
    _wait_for(lambda: sum(len(_children(c)) for c in _children(proc.pid)) >= 2, what="the points' processes")
    grandchildren = {g for c in _children(proc.pid) for g in _children(c)}
    os.killpg(proc.pid, signal.SIGINT)
    rc, out, err = _finish(proc, timeout=20)   # the points would take 120 s
    assert rc == 130, err
    _assert_no_orphans(grandchildren)


def test_a_hung_clean_up_is_ended_after_the_grace_time(driver, tmp_path):
    """The point in the main process (one worker) swallows Ctrl-C and sleeps on: the command
    still ends, STOP_GRACE (10 s) after the signal, with the one line and status 130, and the
    points finished before it are kept."""
    from needlebath.cli import STOP_GRACE

    f = tmp_path / "s.jsonl"
    args = ["sweep", "--method", "dsmc", "--alpha", "0:1:40", "--collisions", "1000", "--workers", "1",
            "--resume", str(f), "--json"]
    proc = _start(args, driver=driver, long_from="0.1", hang=True)
    _wait_for(lambda: _lines(f) >= 3, what="three finished points")
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)
    rc, out, err = _finish(proc, timeout=STOP_GRACE + 20)
    waited = time.monotonic() - t0
    assert rc == 130 and out == ""
    last = err.strip().splitlines()
    assert len(last) == 1 and "interrupted by SIGINT" in last[0] and "Traceback" not in err, err
    assert waited >= STOP_GRACE - 0.5  # the clean-up had its grace time
    assert _lines(f) >= 3

"""Sweep machinery: per-point seeds, executors (inline, process pool, dask) and resumption.

Driven by a tiny stochastic stand-in method registered here, so these tests do not wait
for the real methods; the CLI tests at the end use the theory when it is importable.
"""

from __future__ import annotations

import json
import subprocess
import sys

import distributed
import numpy as np
import pytest

from helpers import fake
from needlebath.scene import InputError, Scene
from needlebath.validation import points as runner
from needlebath.validation.executors import load_results, run_point, run_points
from needlebath.validation.points import Point, grid_points, point_key, point_seed

def _points(**kw):
    return grid_points("fake", alpha=[0.2, 0.6, 0.9], mass_ratio=[0.5, 2.0], collisions=400, replicas=4, **kw)


def _values(records):
    return [(r["point"], r["seed"], r["gamma_T"], r["gamma_T_err"], r["gamma_R"]) for r in records]


def test_point_seed_depends_on_point_and_root_only():
    pts = _points()
    seeds = [point_seed(7, p) for p in pts]
    assert len(set(seeds)) == len(pts)                         # distinct points, distinct streams
    assert [point_seed(7, p) for p in reversed(pts)] == seeds[::-1]  # not the order
    assert point_seed(8, pts[0]) != seeds[0]                   # the root seed matters
    same = Point.make("fake", Scene(0.2, 0.5), collisions=400, replicas=4)
    assert point_key(same) == point_key(pts[0]) and point_seed(7, same) == seeds[0]


def test_grid_is_outer_product_and_validates():
    pts = _points(inertia=[1 / 12, 1 / 16])
    assert len(pts) == 12
    assert {(p.scene.restitution, p.scene.mass_ratio, p.scene.inertia) for p in pts} == {
        (a, m, i) for a in (0.2, 0.6, 0.9) for m in (0.5, 2.0) for i in (1 / 12, 1 / 16)}
    with pytest.raises(InputError):
        grid_points("fake", alpha=[0.5, 1.5])
    with pytest.raises(InputError):
        run_points(_points(), seed=-1)


def test_same_numbers_inline_pool_and_reversed_order():
    pts = _points()
    inline = run_points(pts, 11)
    pooled = run_points(pts, 11, workers=2)
    backwards = run_points(pts[::-1], 11)[::-1]
    assert _values(inline) == _values(pooled) == _values(backwards)


def test_dask_local_cluster_gives_the_same_numbers():
    pts = _points()
    local = run_points(pts, 3)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=":0", host="127.0.0.1", protocol="tcp",
                                  scheduler_port=0) as cluster:
        on_dask = run_points(pts, 3, scheduler=cluster.scheduler_address)
    assert _values(on_dask) == _values(local)


def test_unreachable_scheduler_is_one_line_input_error():
    with pytest.raises(InputError, match="cannot reach the dask scheduler"):
        from needlebath.validation.executors import executor
        with executor(scheduler="tcp://127.0.0.1:9", timeout=1):
            pass


def test_resume_after_interruption_runs_only_missing_points(tmp_path):
    pts = _points()
    full_file = tmp_path / "full.jsonl"
    uninterrupted = run_points(pts, 5, results=full_file)
    lines = full_file.read_text().splitlines(keepends=True)
    assert len(lines) == len(pts)
    k = 2
    cut = tmp_path / "cut.jsonl"
    cut.write_text("".join(lines[:k]) + lines[k][: len(lines[k]) // 2])  # k points + a partial line
    new = []
    resumed = run_points(pts, 5, results=cut, on_record=new.append)
    assert len(new) == len(pts) - k                           # only the missing points ran
    assert {r["point"] for r in new}.isdisjoint({json.loads(l)["point"] for l in lines[:k]})
    assert _values(resumed) == _values(uninterrupted)
    again = []
    run_points(pts, 5, results=cut, on_record=again.append)
    assert again == []                                        # nothing left to do
    assert len(load_results(cut)) == len(pts)
    assert all(json.loads(l) for l in cut.read_text().splitlines())  # no partial line left


def test_resume_with_another_root_seed_recomputes(tmp_path):
    pts = _points()
    f = tmp_path / "r.jsonl"
    run_points(pts, 1, results=f)
    new = []
    run_points(pts, 2, results=f, on_record=new.append)
    assert len(new) == len(pts)


def test_damaged_middle_line_is_an_input_error(tmp_path):
    f = tmp_path / "bad.jsonl"
    run_points(_points(), 1, results=f)
    lines = f.read_text().splitlines(keepends=True)
    f.write_text(lines[0] + "{not json\n" + "".join(lines[1:]))
    with pytest.raises(InputError, match="line 2"):
        load_results(f)


def test_failing_method_is_a_recorded_failure_not_a_crash():
    rec = run_point(Point.make("broken", Scene(0.5)), 0)
    assert rec["status"] == "failed" and rec["failure"] == "collapse"
    assert rec["gamma_T"] is None and "collapse" in rec["message"]


def _cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "needlebath", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=str(__import__("pathlib").Path(__file__).parent))  # not the root: see test_layout


@pytest.mark.parametrize("args", [
    ["sweep", "--method", "theory", "--alpha", "0.5,1.5"],
    ["sweep", "--method", "theory", "--alpha", "nan"],
    ["sweep", "--method", "dsmc", "--alpha", "0.5", "--collisions", "0"],
    ["sweep", "--method", "dsmc", "--alpha", "0.5", "--mass-ratio", "-1"],
])
def test_cli_bad_input_is_one_line(args):
    out = _cli(*args)
    assert out.returncode == 2
    assert len(out.stderr.strip().splitlines()) == 1 and "Traceback" not in out.stderr


def test_cli_sweep_json_and_resume(tmp_path, capsys):
    from helpers import fake_dsmc
    from needlebath.cli import main
    saved = dict(runner._ADAPTERS)
    runner.register_method("dsmc", fake_dsmc)
    try:
        f = tmp_path / "s.jsonl"
        argv = ["sweep", "--method", "dsmc", "--alpha", "0.2:0.8:3", "--mass-ratio", "1,2", "--collisions", "1e4",
                "--replicas", "4", "--seed", "9", "--resume", str(f), "--json"]
        assert main(argv) == 0
        first = json.loads(capsys.readouterr().out)
        assert len(first["points"]) == 6
        for key in ("gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err", "collisions", "wall_seconds",
                    "collisions_per_second", "scene", "seed", "version", "parameters", "method"):
            assert all(key in p for p in first["points"]), key
        assert len(f.read_text().splitlines()) == 6
        assert main(argv) == 0                       # resumed: read back, same numbers
        assert json.loads(capsys.readouterr().out) == first
        assert len(f.read_text().splitlines()) == 6
        assert main(argv[:-1]) == 0                  # the table
        assert "gamma_T" in capsys.readouterr().out
        assert main(["sweep", "--method", "dsmc", "--alpha", "0.5", "--collisions", "3", "--replicas", "4"]) == 2
    finally:
        runner._ADAPTERS.clear(); runner._ADAPTERS.update(saved)


def busy(scene, seed, **_):
    """30 CPU seconds of work, unless it is stopped."""
    import os
    import time
    with open(os.environ["NB_SLEEPY_PID"], "w") as fh:  # the point's own process
        fh.write(str(os.getpid()))
    t0 = time.process_time()
    while time.process_time() - t0 < 30:
        pass
    open(os.environ["NB_SLEEPY_PID"] + ".done", "w").close()  # only if it was waited for


def sleepy(scene, seed, **kw):
    """2 wall seconds that cost no CPU, then a result."""
    import time
    time.sleep(2.0)
    return fake(scene, seed, **kw)


def _alive(pid):
    from pathlib import Path
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except OSError:
        return False


def test_time_limit_kills_a_point_after_its_cpu_seconds_and_calls_it_slow(tmp_path, monkeypatch):
    import os
    pid_file = tmp_path / "pid"
    monkeypatch.setenv("NB_SLEEPY_PID", str(pid_file))
    runner.register_method("busy", busy)
    runner.register_method("sleepy", sleepy)
    rec = run_point(Point.make("busy", Scene(0.5), time_limit=0.5), 0)
    child = int(pid_file.read_text())
    assert child != os.getpid() and not _alive(child)   # the point ran in a child that was killed,
    assert not (tmp_path / "pid.done").exists()          # not waited for
    assert rec["status"] == "failed" and rec["failure"] == "slow" and "time limit" in rec["message"]
    assert "within 1 CPU s" in rec["message"]           # the limit is CPU time, in whole seconds
    # a point that waits without computing is not slow: the limit does not depend on the machine's load
    assert run_point(Point.make("sleepy", Scene(0.5), collisions=400, replicas=4, time_limit=1), 0)["status"] == "ok"
    ok = run_point(Point.make("fake", Scene(0.5), collisions=400, replicas=4, time_limit=20), 0)
    plain = run_point(Point.make("fake", Scene(0.5), collisions=400, replicas=4), 0)
    assert ok["status"] == "ok"
    # the limit is part of the point's identity (a resumed sweep with another limit recomputes)
    assert ok["point"] != plain["point"]
    stall = run_point(Point.make("broken", Scene(0.5), time_limit=20), 0)
    assert stall["failure"] == "collapse" and "collapse" in stall["message"]


def picky(scene, seed, collisions=1, **_):
    raise InputError(f"collisions must be at least 100, got {collisions}")


def test_input_error_of_a_point_stops_the_sweep_in_one_line():
    runner.register_method("picky", picky)
    with pytest.raises(InputError, match="at least 100"):
        run_points([Point.make("picky", Scene(0.5), collisions=5)], 0)
    with pytest.raises(InputError, match="at least 100"):
        run_point(Point.make("picky", Scene(0.5), collisions=5, time_limit=20), 0)


def slow_fake(scene, seed, **kw):
    import os
    import time
    marks = os.environ.get("NB_STARTED")
    if marks:  # one file per point started, from whichever worker process
        open(os.path.join(marks, str(seed)), "w").close()
    time.sleep(0.15)
    return fake(scene, seed, **kw)


def test_interrupted_pool_sweep_keeps_finished_points_and_does_not_wait(tmp_path, monkeypatch):
    """An exception while collecting (here from on_record, as Ctrl-C would) cancels the rest."""
    import time
    runner.register_method("slow_fake", slow_fake)
    pts = grid_points("slow_fake", alpha=np.linspace(0.1, 0.9, 12), collisions=400, replicas=4)
    f = tmp_path / "i.jsonl"
    seen = []

    def stop_after_two(rec):
        seen.append(rec)
        if len(seen) == 2:
            raise KeyboardInterrupt

    started = tmp_path / "started"
    started.mkdir()
    monkeypatch.setenv("NB_STARTED", str(started))
    with pytest.raises(KeyboardInterrupt):
        run_points(pts, 1, workers=2, results=f, on_record=stop_after_two)
    n = len(list(started.iterdir()))
    # 2 finished, at most 2 running and 2 more begun before the workers were terminated
    assert 2 <= n <= 6 < len(pts)                             # the rest of the grid never started
    time.sleep(0.5)
    assert len(list(started.iterdir())) == n                  # no worker is left to start one
    assert len(load_results(f)) == 2                          # the finished points were kept
    resumed = run_points(pts, 1, results=f)
    assert _values(resumed) == _values(run_points(pts, 1))


def test_resume_accept_filter_recomputes_rejected_records(tmp_path):
    pts = _points()
    f = tmp_path / "v.jsonl"
    run_points(pts, 1, results=f)
    new = []
    again = run_points(pts, 1, results=f, on_record=new.append, accept=lambda r: r["scene"]["restitution"] != 0.2)
    assert len(new) == 2 and all(r["scene"]["restitution"] == 0.2 for r in new)
    assert _values(again) == _values(run_points(pts, 1))


def test_cli_sweep_operator_reaches_the_dsmc_and_the_key(capsys):
    from needlebath.cli import main
    base = ["sweep", "--method", "dsmc", "--alpha", "0.5", "--density", "0.1", "--collisions", "2000",
            "--replicas", "2", "--json", "--quiet"]
    keys = {}
    for op in ("contact", "encounter", None):
        assert main(base + (["--operator", op] if op else [])) == 0
        (rec,) = json.loads(capsys.readouterr().out)["points"]
        assert rec["status"] == "ok"
        assert rec["parameters"].get("operator", "contact") == (op or "contact")
        keys[op] = rec["point"]
    assert keys["contact"] == keys[None] and '"operator"' not in keys[None]   # the default keeps old keys
    assert '"operator":"encounter"' in keys["encounter"]
    for method in ("md", "theory"):
        assert main(["sweep", "--method", method, "--alpha", "0.5", "--operator", "encounter"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--operator" in err[0]


def test_output_lock_refuses_a_second_holder_and_leaves_no_file(tmp_path):
    import fcntl

    from needlebath.scene import InputError
    from needlebath.validation.executors import output_lock
    target = tmp_path / "points.jsonl"
    lock = tmp_path / "points.jsonl.lock"
    with output_lock(target):
        assert lock.read_text().strip() == str(__import__("os").getpid())
        with output_lock(target):      # re-entrant in the holding process
            pass
        assert lock.exists()
    assert not lock.exists()           # removed on release
    lock.write_text("12345\n")         # a crashed holder's file: no flock on it
    with output_lock(target):
        pass
    assert not lock.exists()
    other = open(lock, "a+")           # another process's lock (flock belongs to the open file)
    fcntl.flock(other.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    other.write("4242\n")
    other.flush()
    with pytest.raises(InputError, match=r"another needlebath process \(pid 4242\)"):
        with output_lock(target, what="the sweep"):
            pass
    other.close()


def test_output_lock_does_not_take_a_file_its_holder_removed(tmp_path, monkeypatch):
    """A process that opened the lock file just before its holder removed it must not lock
    the removed file (two writers would then both hold "the" lock): it opens the path again."""
    import builtins
    import os

    from needlebath.validation import executors
    target = tmp_path / "points.jsonl"
    lock = tmp_path / "points.jsonl.lock"
    real_open, opened = builtins.open, []

    def open_then_lose_the_race(path, *args, **kwargs):
        fh = real_open(path, *args, **kwargs)
        if str(path) == str(lock) and not opened:  # the first holder releases right after our open
            os.unlink(lock)
        opened.append(os.fstat(fh.fileno()).st_ino)
        return fh

    monkeypatch.setattr(builtins, "open", open_then_lose_the_race)
    with executors.output_lock(target):
        assert len(opened) == 2 and lock.exists()
        assert os.stat(lock).st_ino == opened[1]
    assert not lock.exists()

"""The real method adapters of validation/points.py, once each on a tiny budget; failures
against errors.

``record["status"]`` is ``"ok"``, ``"failed"`` (a physical failure: stall, collapse, no
root, slow; data for the stability maps) or ``"error"`` (an exception in our code). An
error makes ``sweep``, ``validate`` and ``regress`` exit non-zero and list the point.
"""

from __future__ import annotations

import json
import math

import pytest

from needlebath import theory
from needlebath.result import VERSION
from needlebath.scene import Scene
from needlebath.validation import points as runner
from needlebath.validation.executors import STATUSES, run_point
from needlebath.validation.points import Point, point_key, point_seed

TIMES = (0.0, 0.5, 1.0)

STEADY = [
    ("theory", Scene(0.5), {}),
    ("dsmc", Scene(0.5), dict(collisions=4000, replicas=2)),
    ("dsmc", Scene(0.5, density=0.1), dict(collisions=2000, replicas=2, operator="encounter")),
    ("md", Scene(0.5, density=0.5), dict(collisions=400, replicas=2)),
]
RELAX = [
    ("theory", Scene(0.5), {}),
    ("dsmc", Scene(0.5), dict(replicas=256)),
    ("dsmc", Scene(0.5, density=0.1), dict(replicas=256, operator="encounter")),
    ("md", Scene(0.5, density=0.5), dict(replicas=2)),
]


def _common(rec, point, root):
    assert rec["status"] == "ok", rec.get("message")
    assert rec["point"] == point_key(point) and rec["root_seed"] == root
    assert rec["scene"] == point.scene.to_dict()
    assert rec["version"] == VERSION
    assert rec["method"] == point.method and rec["task"] == point.task
    assert rec["wall_seconds"] >= 0
    json.dumps(rec, allow_nan=False)  # a results-file line


@pytest.mark.parametrize("method,scene,opts", STEADY, ids=["theory", "dsmc", "dsmc-encounter", "md"])
def test_steady_adapter_runs_and_records_its_fields(method, scene, opts):
    point = Point.make(method, scene, **opts)
    rec = run_point(point, 3)
    _common(rec, point, 3)
    for q in ("gamma_T", "gamma_R"):
        assert 0 < rec[q] < 1.5 and math.isfinite(rec[f"{q}_err"]) and rec[f"{q}_err"] >= 0
    if method == "theory":
        assert rec[f"gamma_T_err"] in (0, 0.0, None)
        return
    assert rec["seed"] == point_seed(3, point)
    assert rec["collisions"] == opts["collisions"] and rec["gamma_T_err"] > 0
    assert rec["parameters"]["replicas"] == opts["replicas"]
    if method == "dsmc":
        assert rec["parameters"].get("operator", "contact") == opts.get("operator", "contact")
    if method == "md":
        assert 0 <= rec["recollision_fraction"] <= 1


@pytest.mark.parametrize("method,scene,opts", RELAX, ids=["theory", "dsmc", "dsmc-encounter", "md"])
def test_relax_adapter_runs_and_records_its_fields(method, scene, opts):
    # an initial state away from the defaults (1, 1) and from the stationary one, so that an
    # adapter that drops it, or a curve that does not move, is seen
    start = {"gamma_T": 2.0, "gamma_R": 0.2}
    point = Point.make(method, scene, task="relax", gamma_T0=start["gamma_T"], gamma_R0=start["gamma_R"],
                       times=TIMES, **opts)
    rec = run_point(point, 4)
    _common(rec, point, 4)
    assert rec["times"] == list(TIMES)
    stationary = theory.solve(scene)
    for q in ("gamma_T", "gamma_R"):
        assert len(rec[q]) == len(TIMES) and all(0 < v < 5 for v in rec[q])
        if method == "theory":
            assert rec[q][0] == pytest.approx(start[q], abs=1e-12) and rec[q][1] != rec[q][0]
        elif method == "dsmc":  # the ensemble starts from Maxwellians at the given gammas
            assert abs(rec[q][0] - start[q]) <= 4 * rec[f"{q}_err"][0]   # k = 4
    if method == "theory":  # the hot needle cools towards the stationary state, not past it
        assert stationary.gamma_T < rec["gamma_T"][-1] < start["gamma_T"]
    if method == "dsmc" and "operator" not in opts:  # ~2 collisions per unit time: it has moved
        assert start["gamma_T"] - rec["gamma_T"][-1] > 4 * rec["gamma_T_err"][-1]  # k = 4
    if method != "theory":
        assert rec["seed"] == point_seed(4, point) and rec["parameters"]["replicas"] == opts["replicas"]
        assert all(e > 0 for e in rec["gamma_T_err"][1:])
        assert rec["cpu_seconds"] > 0
    if method != "theory":  # both ensembles record what they simulated
        assert rec["collisions"] > 0 and rec["events"] >= rec["collisions"]
    if method == "dsmc":
        assert rec["parameters"]["operator"] == opts.get("operator", "contact")


def _type_error(*args, **kwargs):
    raise TypeError("run() got an unexpected keyword argument 'histogram'")


def _stall(*args, **kwargs):
    raise RuntimeError("stall: 10^6 events without advancing time")


def test_adapter_bug_is_an_error_and_physics_is_a_failure(monkeypatch):
    from needlebath import dsmc
    point = Point.make("dsmc", Scene(0.5), collisions=1000, replicas=2)
    monkeypatch.setattr(dsmc, "run", _type_error)
    rec = run_point(point, 0)
    assert rec["status"] == "error" and rec["failure"] == "error" and "TypeError" in rec["message"]
    monkeypatch.setattr(dsmc, "run", _stall)
    rec = run_point(point, 0)
    assert rec["status"] == "failed" and rec["failure"] == "stall"
    assert {"ok", "failed", "error"} == set(STATUSES)


def _nan(scene, seed, **_):
    return {"method": "nan", "scene": scene.to_dict(), "gamma_T": float("nan"), "gamma_R": 0.5}


def test_a_method_returning_nan_is_an_error():
    runner.register_method("nan", _nan)
    rec = run_point(Point.make("nan", Scene(0.5)), 0)
    assert rec["status"] == "error" and "not a finite number" in rec["message"]


@pytest.fixture
def swapped_dsmc():
    saved = dict(runner._ADAPTERS)
    yield lambda fn: runner.register_method("dsmc", fn)
    runner._ADAPTERS.clear(); runner._ADAPTERS.update(saved)


def _bug_at_high_alpha(scene, seed, **kw):
    from helpers import fake
    if scene.restitution > 0.7:
        raise KeyError("gamma")          # a bug
    if scene.restitution < 0.3:
        raise RuntimeError("inelastic collapse detected")   # physics
    return fake(scene, seed, **kw)


def test_sweep_exits_1_on_an_error_and_lists_it_but_not_on_a_failure(swapped_dsmc, capsys):
    from needlebath.cli import main
    swapped_dsmc(_bug_at_high_alpha)
    base = ["sweep", "--method", "dsmc", "--collisions", "400", "--replicas", "2", "--json", "--alpha"]
    assert main(base + ["0.1,0.5"]) == 0          # a collapse is data
    out = capsys.readouterr()
    statuses = [p["status"] for p in json.loads(out.out)["points"]]
    assert statuses == ["failed", "ok"] and "collapse" in out.err
    assert main(base + ["0.1,0.5,0.9"]) == 1
    out = capsys.readouterr()
    assert [p["status"] for p in json.loads(out.out)["points"]] == ["failed", "ok", "error"]
    assert "alpha=0.9" in out.err and "KeyError" in out.err and "1 point(s) ended in an error" in out.err


def test_validate_exits_1_and_lists_error_points(monkeypatch, tmp_path, capsys):
    from needlebath.validation import suite
    from needlebath.cli import main
    bad = {"method": "md", "task": "steady", "status": "error", "failure": "error", "point": "k1",
           "message": "IndexError: index 3 is out of bounds", "scene": Scene(0.5).to_dict()}
    good = dict(bad, status="ok", point="k2", message=None)
    summary = {"timing": {"points": 2, "total_seconds": 1.0}, "verdict": [], "k": 3.0, "missing": [],
               "studies": {"fig2": {"points": [bad, good]}, "fig3": {"points": [bad]}}}
    monkeypatch.setattr(suite, "run_validation", lambda *a, **k: summary)
    assert main(["validate", "--out", str(tmp_path / "v"), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err.count("IndexError") == 1 and "1 point(s) ended in an error" in err
    summary["studies"] = {"fig2": {"points": [good, dict(bad, status="failed", failure="stall")]}}
    assert main(["validate", "--out", str(tmp_path / "v"), "--quiet"]) == 0


def _dsmc_stand_in(scene, seed, **kw):
    from helpers import fake
    return dict(fake(scene, seed, **kw), method="dsmc")


def test_regress_exits_1_when_a_point_now_errs(swapped_dsmc, tmp_path, capsys):
    from needlebath.cli import main
    from needlebath.validation.regress import write_baseline
    swapped_dsmc(_dsmc_stand_in)
    base = tmp_path / "b.json"
    write_baseline([Point.make("dsmc", Scene(0.5), collisions=400, replicas=2)], base)
    assert main(["regress", "--baseline", str(base)]) == 0
    swapped_dsmc(_type_error)
    capsys.readouterr()
    assert main(["regress", "--baseline", str(base)]) == 1
    out = capsys.readouterr()
    assert "TypeError" in out.out + out.err

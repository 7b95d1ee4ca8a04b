"""baseline / regress: pass on an unchanged baseline, fail with a table on a doctored one,
one-line errors on missing or malformed files, JUnit XML."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest

from needlebath.scene import InputError
from needlebath.cli import main
from needlebath.validation.regress import load_baseline, regress


@pytest.fixture
def baseline(fakes, tmp_path):  # noqa: F811
    path = tmp_path / "base.json"
    assert main(["baseline", "--quick", "--out", str(path), "--seed", "4"]) == 0
    return path


def test_unchanged_baseline_passes(baseline, tmp_path, capsys):
    junit = tmp_path / "r.xml"
    assert main(["regress", "--baseline", str(baseline), "--junit", str(junit)]) == 0
    root = ET.parse(junit).getroot()
    suite = root.find("testsuite")
    assert int(suite.get("failures")) == 0 and int(suite.get("tests")) > 0
    assert "0 of" in capsys.readouterr().out


def test_doctored_baseline_fails_with_a_table(baseline, tmp_path, capsys):
    data = json.loads(baseline.read_text())
    stochastic = next(i for i, p in enumerate(data["points"]) if p["gamma_T_err"])
    p = data["points"][stochastic]
    p["gamma_T"] += 10 * p["gamma_T_err"]          # 10 own error bars: > 4 combined (sqrt 2) ones
    exact = next(i for i, p in enumerate(data["points"]) if p["method"] == "theory")
    data["points"][exact]["gamma_R"] *= 1 + 1e-6   # a deterministic value moved beyond round-off
    baseline.write_text(json.dumps(data))
    junit = tmp_path / "r.xml"
    assert main(["regress", "--baseline", str(baseline), "--sigma", "4", "--junit", str(junit)]) == 1
    out = capsys.readouterr().out
    fails = [line for line in out.splitlines() if line.startswith("FAIL")]
    assert len(fails) == 2 and "2 of" in out
    assert ET.parse(junit).getroot().find("testsuite").get("failures") == "2"
    # a threshold that tolerates the doctored 7 sigma but not the exact change still fails on the latter
    ok, rows, _ = regress(baseline, sigma=8)
    assert not ok and sum(not r["passed"] for r in rows) == 1


@pytest.mark.parametrize("content, match", [
    (None, "does not exist"),
    ("{not json", "not JSON"),
    ('{"format": "something else"}', "not a needlebath baseline"),
    ('{"format": "needlebath-baseline/1", "seed": 0, "points": [{"method": "dsmc"}]}', "point 1 is malformed"),
])
def test_missing_or_malformed_baseline_is_one_line(tmp_path, capsys, content, match):
    path = tmp_path / "b.json"
    if content is not None:
        path.write_text(content)
    with pytest.raises(InputError, match=match):
        load_baseline(path)
    assert main(["regress", "--baseline", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0]


def test_bad_sigma(baseline):
    assert main(["regress", "--baseline", str(baseline), "--sigma", "-1"]) == 2


def test_baseline_into_missing_directory_is_one_line(fakes, tmp_path, capsys):  # noqa: F811
    assert main(["baseline", "--out", str(tmp_path / "no" / "such" / "b.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "does not exist" in err[0]


def test_stored_baseline_keys_and_seeds_are_stable():
    """Point keys and derived seeds of the stored baseline (tests/validation/README.md) must not
    change silently: resumed sweeps and CI baselines depend on them."""
    from pathlib import Path

    from needlebath.validation.points import point_seed
    path = Path(__file__).parent / "validation" / "regress_baseline.json"
    seed, points, records = load_baseline(path)   # also checks each stored key against its point
    assert seed == 2026 and len(points) == len(records) >= 20
    for p, r in zip(points, records):
        if r["method"] != "theory":                # the theory records no seed
            assert point_seed(seed, p) == r["seed"], p.describe()


# ---- the stored baseline through a test hook: replayed adapters, planted shifts ----------
STORED = __import__("pathlib").Path(__file__).parent / "validation" / "regress_baseline.json"


def _replay(monkeypatch, shift=None, fail=None):
    """Replace the real adapters by a replay of the stored baseline's records (no
    recomputation), optionally with ``shift(record) -> {quantity: factor}`` applied to the
    replayed values or ``fail(record) -> exception`` raised instead. This is the test hook
    of the physics: what the re-run returns, whatever the method computed."""
    from needlebath.validation import points as runner
    from needlebath.validation.points import Point, point_key

    _, _, records = load_baseline(STORED)
    by_key = {r["point"]: r for r in records}

    def adapter(method):
        def replayed(scene, seed, **opts):
            key = point_key(Point.make(method, scene, **opts))
            rec = {k: v for k, v in by_key[key].items() if k not in ("point", "root_seed", "options")}
            if fail is not None and fail(rec) is not None:
                raise fail(rec)
            for q, factor in (shift(rec) if shift else {}).items():
                rec[q] = rec[q] * factor
            return rec
        return replayed

    for method in ("theory", "dsmc", "md"):
        monkeypatch.setitem(runner._ADAPTERS, (method, "steady"), adapter(method))
    return records


def _contact_dsmc(rec):
    return rec["method"] == "dsmc" and (rec.get("parameters") or {}).get("operator", "contact") == "contact"


def test_replayed_baseline_is_bit_identical(monkeypatch, capsys):
    records = _replay(monkeypatch)
    ok, rows, info = regress(STORED)
    assert ok and info["identical"] == len(rows) == 2 * len(records)
    assert all(r["message"] == "bit-identical" for r in rows)
    assert main(["regress", "--baseline", str(STORED)]) == 0
    assert f"{len(rows)} of {len(rows)} bit-identical" in capsys.readouterr().out


@pytest.mark.parametrize("quantity", ["gamma_T", "gamma_R"])
def test_planted_shift_of_half_a_percent_in_the_dsmc_fails(monkeypatch, quantity):
    """+0.5 % in one gamma of every contact-DSMC point (exact and frozen rate): every one of
    those rows fails at 4 combined error bars, the others stay bit-identical."""
    records = _replay(monkeypatch, shift=lambda r: {quantity: 1.005} if _contact_dsmc(r) else {})
    ok, rows, info = regress(STORED, sigma=4)
    n = sum(_contact_dsmc(r) for r in records)
    assert n >= 14
    bad = [r for r in rows if not r["passed"]]
    assert len(bad) == n and all(r["quantity"] == quantity for r in bad)
    assert min(abs(r["deviation"]) for r in bad) > 4  # k = 4
    assert info["identical"] == len(rows) - n
    assert not ok


@pytest.mark.parametrize("quantity", ["gamma_T", "gamma_R"])
def test_planted_shift_of_one_percent_in_the_md_fails(monkeypatch, quantity):
    """-1 % in one gamma of every MD point: at least the precise MD point (alpha 0.9,
    n L^2 = 3) fails at 4 combined error bars."""
    _replay(monkeypatch, shift=lambda r: {quantity: 0.99} if r["method"] == "md" else {})
    ok, rows, _ = regress(STORED, sigma=4)
    bad = [r for r in rows if not r["passed"]]
    assert not ok and bad and all("md" in r["point"] and r["quantity"] == quantity for r in bad)
    assert any("nL2=3" in r["point"] for r in bad), [r["point"] for r in bad]


def test_shift_within_the_error_bars_passes_and_is_not_called_identical(monkeypatch):
    _replay(monkeypatch, shift=lambda r: ({"gamma_T": 1 + r["gamma_T_err"] / r["gamma_T"]}
                                          if r["method"] == "dsmc" else {}))
    ok, rows, info = regress(STORED, sigma=4)
    assert ok and 0 < info["identical"] < len(rows)
    moved = [r for r in rows if not r["identical"]]
    assert all(0.5 < abs(r["deviation"]) < 1.0 for r in moved)  # one own error bar: 1/sqrt 2 combined


def test_error_and_failed_points_fail_the_regression_and_are_listed(monkeypatch, capsys, tmp_path):
    """An exception in our code (status "error") and a physical failure (status "failed",
    a stall) each fail the regression; both are listed, errors apart from failures."""
    def fail(rec):
        if rec["method"] == "md" and rec["scene"]["restitution"] == 0.5:
            return TypeError("unsupported operand type(s)")  # a bug
        if rec["method"] == "md" and rec["scene"]["restitution"] == 1.0:
            return RuntimeError("MD event budget exceeded: a stall")  # physics
        return None

    _replay(monkeypatch, fail=fail)
    ok, rows, info = regress(STORED)
    assert not ok
    assert len(info["error_points"]) == 1 and len(info["failed_points"]) == 1
    junit = tmp_path / "j.xml"
    assert main(["regress", "--baseline", str(STORED), "--junit", str(junit)]) != 0
    out = capsys.readouterr().out
    assert "raised an error in the code" in out and "failed (physical failure)" in out
    assert sum(line.startswith("ERR") for line in out.splitlines()) == 2
    suite = ET.parse(junit).getroot().find("testsuite")
    assert suite.get("errors") == "2" and suite.get("failures") == "2"

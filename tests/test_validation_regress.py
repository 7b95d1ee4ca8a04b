"""baseline / regress: pass on an unchanged baseline, fail with a table on a doctored one,
one-line errors on missing or malformed files, JUnit XML."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest

from test_validation_report import fakes  # noqa: F401 - fixture: stand-in methods
from needlebath.scene import InputError
from needlebath.validation.cli import main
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

    from needlebath.validation.runner import point_seed
    path = Path(__file__).parent / "validation" / "regress_baseline.json"
    seed, points, records = load_baseline(path)   # also checks each stored key against its point
    assert seed == 2026 and len(points) == len(records) >= 20
    for p, r in zip(points, records):
        if r["method"] != "theory":                # the theory records no seed
            assert point_seed(seed, p) == r["seed"], p.describe()

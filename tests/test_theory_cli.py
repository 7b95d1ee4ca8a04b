"""``needlebath theory``: output, JSON, grids, relaxation and one-line errors."""

import json
import os
import shutil
import subprocess
import sys

import pytest

from needlebath.cli import main

# brute-force reference values of tests/test_theory_solve.py (paper's scene, alpha = 0.5,
# M = m, I = 1/12), not recomputed here
PAPER = dict(gamma_T=0.518953617780095, gamma_R=0.480019244382603, a=0.63203937074015,
             b=0.683304100540647, k=1.5)


def run_cli(capsys, *argv):
    """main(argv) -> (status, stdout, stderr); argparse errors raise SystemExit(2)."""
    try:
        status = main(list(argv))
    except SystemExit as exc:
        status = exc.code
    out, err = capsys.readouterr()
    return status, out, err


def test_json_single_scene(capsys):
    status, out, err = run_cli(capsys, "theory", "--alpha", "0.5", "--mass-ratio", "1",
                               "--inertia", "1/12", "--json")
    assert status == 0 and err == ""
    d = json.loads(out)
    for key, ref in PAPER.items():
        assert d[key] == pytest.approx(ref, rel=1e-12)
    assert d["scene"] == {"restitution": 0.5, "mass_ratio": 1.0, "inertia": 1 / 12,
                          "density": 1.0, "temperature": 1.0}
    assert d["method"] == "theory" and d["seed"] is None and d["gamma_T_err"] == 0.0
    assert d["collision_frequency"] > 0


def test_readable_single_scene(capsys):
    status, out, err = run_cli(capsys, "theory", "--alpha", "0.5", "--inertia", "1/12")
    assert status == 0
    assert "gamma_T = 0.51895361778009" in out and "gamma_R = 0.48001924438260" in out
    assert "k       = 1.5" in out and "a, b: eqs (16)-(17)" in out


def test_grid_table_and_json(capsys):
    status, out, _ = run_cli(capsys, "theory", "--alpha", "0:1:11")
    assert status == 0
    rows = [line.split() for line in out.splitlines()[1:] if line.strip() and line.split()[0][0].isdigit()]
    assert len(rows) == 11
    assert float(rows[-1][4]) == 1.0 and float(rows[-1][5]) == 1.0  # alpha = 1: equipartition
    assert float(rows[5][4]) == pytest.approx(PAPER["gamma_T"], rel=1e-12)
    status, out, _ = run_cli(capsys, "theory", "--alpha", "0.2,0.5", "--mass-ratio", "0.1:10:3:log", "--json")
    points = json.loads(out)["points"]
    assert status == 0 and len(points) == 6
    assert [p["scene"]["mass_ratio"] for p in points[:3]] == pytest.approx([0.1, 1.0, 10.0])
    assert points[4]["gamma_T"] == pytest.approx(PAPER["gamma_T"], rel=1e-12)
    assert points[4]["collision_frequency"] == pytest.approx(
        json.loads(_single(capsys))["collision_frequency"], rel=1e-12)


def _single(capsys):
    main(["theory", "--json"])
    return capsys.readouterr()[0]


def test_relax_table_and_json(capsys):
    status, out, _ = run_cli(capsys, "theory", "--relax", "--gamma-T0", "2", "--gamma-R0", "0.1",
                             "--t-max", "50", "--points", "6", "--json")
    assert status == 0
    d = json.loads(out)
    assert d["times"] == pytest.approx([0, 10, 20, 30, 40, 50])
    assert d["gamma_T"][0] == 2.0 and d["gamma_R"][0] == 0.1
    assert d["gamma_T"][-1] == pytest.approx(PAPER["gamma_T"], rel=1e-8)
    assert d["gamma_R"][-1] == pytest.approx(PAPER["gamma_R"], rel=1e-8)
    status, out, _ = run_cli(capsys, "theory", "--relax", "--gamma-T0", "2", "--gamma-R0", "0.1",
                             "--density", "2", "--points", "4")
    assert status == 0
    rows = [line.split() for line in out.splitlines() if line.strip() and line.split()[0][0].isdigit()]
    assert len(rows) == 4 and float(rows[0][1]) == 2.0


@pytest.mark.parametrize("argv", [
    ["--alpha", "1.5"], ["--alpha", "nan"], ["--alpha", "-0.1"], ["--mass-ratio", "-1"],
    ["--mass-ratio", "0"], ["--inertia", "0"], ["--inertia", "abc"], ["--alpha", "0.5,x"],
    ["--density", "inf"], ["--relax", "--gamma-T0", "0"], ["--relax", "--gamma-R0", "-1"],
    ["--relax", "--t-max", "0"], ["--relax", "--points", "1"], ["--relax", "--alpha", "0:1:3"],
    ["--gamma-T0", "1"], ["--alpha", "0:1:1000", "--mass-ratio", "1:2:1000"], ["--alpha", "0:1:0"],
    # extreme inputs: k far outside the validated range, absurd times and temperatures
    ["--inertia", "1e-100"], ["--inertia", "1e-280"], ["--inertia", "1e-100", "--relax"],
    ["--alpha", "0.5,0.6", "--inertia", "1e-100"],
    ["--relax", "--t-max", "1e300"], ["--relax", "--gamma-T0", "1e300"], ["--relax", "--gamma-R0", "1e300"],
])
def test_bad_arguments_one_line_exit_2(capsys, argv):
    status, out, err = run_cli(capsys, "theory", *argv)
    assert status == 2
    assert out == ""
    assert err.count("\n") == 1 and "error" in err and "Traceback" not in err


def _script():
    found = os.path.join(os.path.dirname(sys.executable), "needlebath")
    return found if os.path.exists(found) else shutil.which("needlebath")


@pytest.mark.skipif(_script() is None, reason="needlebath script not installed")
def test_installed_script_subprocess():
    out = subprocess.run([_script(), "theory", "--alpha", "0.5", "--json"], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["gamma_T"] == pytest.approx(PAPER["gamma_T"], rel=1e-12)
    bad = subprocess.run([_script(), "theory", "--alpha", "1.5"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.strip().count("\n") == 0 and "restitution" in bad.stderr


def test_extreme_input_errors_name_the_reason(capsys):
    status, _, err = run_cli(capsys, "theory", "--inertia", "1e-100")
    assert status == 2 and "k = L^2/(4 I (1/m + 1/M))" in err and "1e+07" in err


def test_default_relax_reaches_the_stationary_state(capsys):
    # light needle: the slowest mode is 15 x slower than the loss rate of gamma_T
    status, out, err = run_cli(capsys, "theory", "--relax", "--alpha", "0.9", "--mass-ratio", "100",
                               "--points", "3", "--json")
    assert status == 0, err
    rec = json.loads(out)
    st = rec["stationary"]
    assert rec["gamma_T"][-1] == pytest.approx(st["gamma_T"], rel=1e-2)
    assert rec["gamma_R"][-1] == pytest.approx(st["gamma_R"], rel=1e-2)
    # and far from it at t_max / 20 (the run is not needlessly long either)
    early = json.loads(run_cli(capsys, "theory", "--relax", "--alpha", "0.9", "--mass-ratio", "100",
                               "--points", "2", "--json", "--t-max", str(rec["t_max"] / 20))[1])
    assert abs(early["gamma_T"][-1] / st["gamma_T"] - 1) > 1e-2

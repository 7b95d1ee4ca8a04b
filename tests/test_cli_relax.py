"""``needlebath dsmc --relax`` and ``needlebath md --relax``: the table, the JSON record,
one-line errors, and numbers that do not depend on the number of workers."""

from __future__ import annotations

import json

import pytest

from needlebath.cli import main

#: Short relaxations: a dilute bath (n L^2 = 0.2) from a hot, slowly turning start.
DSMC = ["dsmc", "--relax", "--density", "0.2", "--gamma-T0", "3", "--gamma-R0", "0.2", "--t-max", "2",
        "--points", "5", "--replicas", "128", "--seed", "7"]
MD = ["md", "--relax", "--density", "0.2", "--gamma-T0", "3", "--gamma-R0", "0.2", "--t-max", "2",
      "--points", "5", "--replicas", "4", "--seed", "7", "--quiet"]


def run_cli(capsys, argv):
    try:
        status = main(argv)
    except SystemExit as exc:
        status = exc.code
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize("argv", [DSMC, DSMC + ["--operator", "encounter"], MD], ids=["dsmc", "encounter", "md"])
def test_relax_json_is_the_relaxation_record(capsys, argv):
    status, out, err = run_cli(capsys, argv + ["--json"])
    assert status == 0, err
    rec = json.loads(out)
    for key in ("method", "task", "scene", "times", "gamma_T", "gamma_R", "gamma_T_err", "gamma_R_err",
                "replicas", "collisions", "seed", "version", "parameters", "cpu_seconds"):
        assert key in rec, key
    assert rec["task"] == "relax" and rec["method"] == argv[0] and rec["seed"] == 7
    assert rec["times"] == pytest.approx([0.0, 0.5, 1.0, 1.5, 2.0])
    assert rec["scene"]["density"] == 0.2
    p = rec["parameters"]
    assert p["gamma_T0"] == 3.0 and p["gamma_R0"] == 0.2
    if argv[0] == "dsmc":
        assert rec["parameters"]["operator"] == ("encounter" if "encounter" in argv else "contact")
    # the ensemble starts from the Maxwellian at (3, 0.2): its means within k = 4 error bars
    assert abs(rec["gamma_T"][0] - 3.0) <= 4 * rec["gamma_T_err"][0]
    assert abs(rec["gamma_R"][0] - 0.2) <= 4 * rec["gamma_R_err"][0]
    assert all(e > 0 for e in rec["gamma_T_err"])


@pytest.mark.parametrize("argv", [DSMC, MD], ids=["dsmc", "md"])
def test_relax_table_has_a_row_per_time_with_error_bars(capsys, argv):
    status, out, err = run_cli(capsys, argv)
    assert status == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("relaxation of the") and "n L^2 = 0.2" in lines[0]
    assert "gamma_T0 = 3" in lines[1] and "L sqrt(M/T)" in lines[1]
    assert lines[2].split() == ["t", "gamma_T", "+-", "gamma_R", "+-"]
    rows = [line.split() for line in lines[3:]]
    assert len(rows) == 5 and all(len(r) == 5 for r in rows)
    assert [float(r[0]) for r in rows] == pytest.approx([0.0, 0.5, 1.0, 1.5, 2.0])
    rec = json.loads(run_cli(capsys, argv + ["--json"])[1])
    for row, gt, et in zip(rows, rec["gamma_T"], rec["gamma_T_err"]):   # the table prints the record
        assert float(row[1]) == pytest.approx(gt, abs=1e-6) and float(row[2]) == pytest.approx(et, abs=1e-6)


@pytest.mark.parametrize("argv", [DSMC, MD], ids=["dsmc", "md"])
def test_relax_same_seed_same_numbers_on_one_and_two_workers(capsys, argv):
    recs = []
    for workers in ("1", "2"):
        status, out, err = run_cli(capsys, argv + ["--workers", workers, "--json"])
        assert status == 0, err
        recs.append(json.loads(out))
    for q in ("gamma_T", "gamma_R", "gamma_T_err", "gamma_R_err"):
        assert recs[0][q] == recs[1][q], q
    assert recs[0]["collisions"] == recs[1]["collisions"]


@pytest.mark.parametrize("argv", [
    ["dsmc", "--relax", "--gamma-T0", "0"], ["dsmc", "--relax", "--gamma-R0", "-1"],
    ["dsmc", "--relax", "--t-max", "0"], ["dsmc", "--relax", "--t-max", "1e300"],
    ["dsmc", "--relax", "--points", "1"], ["dsmc", "--relax", "--histograms"],
    ["dsmc", "--relax", "--burn-in-time", "3"], ["dsmc", "--gamma-T0", "2"], ["dsmc", "--t-max", "2"],
    ["dsmc", "--relax", "--replicas", "0"], ["dsmc", "--relax", "--operator", "encounter", "--rate", "frozen"],
    ["md", "--relax", "--gamma-T0", "1e300"], ["md", "--relax", "--replicas", "1", "--t-max", "1"],
    ["md", "--relax", "--box", "1"], ["md", "--relax", "--walls", "specular", "--far-bath", "implicit"],
    ["md", "--gamma-R0", "2"], ["md", "--relax", "--collapse-speed", "-1"],
])
def test_relax_bad_input_is_one_line_exit_2(capsys, argv):
    status, out, err = run_cli(capsys, argv)
    assert status == 2, (argv, err)
    assert out == "" and err.count("\n") == 1 and "error" in err and "Traceback" not in err


def test_theory_relax_json_names_its_task(capsys):
    status, out, err = run_cli(capsys, ["theory", "--relax", "--points", "3", "--json"])
    assert status == 0 and json.loads(out)["task"] == "relax" and "kind" not in json.loads(out)

"""``needlebath md``: text and JSON output, bad input exits 2 with one line."""

import json

import pytest

from needlebath.cli import main


def test_md_json(capsys):
    rc = main(["md", "--alpha", "0.8", "--density", "0.5", "--collisions", "3000", "--replicas", "2",
               "--seed", "5", "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err", "collisions", "wall_seconds",
                "collisions_per_second", "recollision_fraction", "contact_time_fraction", "bath",
                "scene", "seed", "version", "box", "walls", "burn_in_time", "burn_in_collisions"):
        assert key in d, key
    assert d["seed"] == 5 and d["scene"]["restitution"] == 0.8 and d["scene"]["density"] == 0.5
    assert d["walls"] == "thermal" and d["box"] == 20.0 and d["far_bath"] == "implicit"
    assert 0.5 < d["gamma_T"] < 1.0


def test_md_text(capsys):
    rc = main(["md", "--alpha", "1", "--density", "0.5", "--collisions", "2000", "--replicas", "2",
               "--walls", "specular", "--box", "6"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "gamma_T" in out and "gamma_R" in out and "walls=specular" in out and "box=6 L" in out


@pytest.mark.parametrize("argv", [
    ["md", "--density", "-1", "--collisions", "100"],
    ["md", "--density", "0", "--collisions", "100"],
    ["md", "--box", "2", "--collisions", "100"],
    ["md", "--collisions", "-3"],
    ["md", "--collisions", "100", "--replicas", "0"],
    ["md", "--alpha", "nan", "--collisions", "100"],
    ["md", "--alpha", "1.5", "--collisions", "100"],
    ["md", "--walls", "sticky", "--collisions", "100"],
    ["md", "--collapse-speed", "-1", "--collisions", "100"],
])
def test_md_bad_input(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        rc = main(argv)
        raise SystemExit(rc)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error" in err


def test_md_json_reports_far_bath(capsys):
    """The default (thermal walls) is explicit_md.DEFAULT_FAR_BATH; --far-bath explicit and
    implicit are both reachable; the mode that ran is in the record and in its provenance
    parameters."""
    base = ["md", "--alpha", "0.8", "--density", "0.5", "--collisions", "2000", "--replicas", "2",
            "--seed", "5", "--json"]
    seen = {}
    for extra in ([], ["--far-bath", "explicit"], ["--far-bath", "implicit"]):
        assert main(base + extra) == 0
        d = json.loads(capsys.readouterr().out)
        seen[tuple(extra)] = d["far_bath"]
        assert d["diagnostics"]["far_bath"] == d["far_bath"] == d["parameters"]["far_bath"]
    from needlebath.explicit_md import DEFAULT_FAR_BATH
    assert seen == {(): DEFAULT_FAR_BATH, ("--far-bath", "explicit"): "explicit",
                    ("--far-bath", "implicit"): "implicit"}


def test_md_implicit_with_specular_walls_is_an_input_error(capsys):
    with pytest.raises(SystemExit) as exc:
        raise SystemExit(main(["md", "--walls", "specular", "--far-bath", "implicit",
                               "--collisions", "100"]))
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "implicit" in err


def test_md_no_returns(capsys):
    """--no-returns runs the overlap-only MD (in the record, its parameters and the text);
    the default record says returns true; with the explicit far bath it is one-line input
    error."""
    base = ["md", "--alpha", "0.8", "--density", "0.5", "--collisions", "2000", "--replicas", "2",
            "--seed", "5"]
    assert main(base + ["--json", "--no-returns"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["returns"] is False and d["parameters"]["returns"] is False and d["returning_fraction"] == 0.0
    assert main(base + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out)["returns"] is True
    assert main(base + ["--no-returns"]) == 0
    assert "overlap-only" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        raise SystemExit(main(base + ["--far-bath", "explicit", "--no-returns"]))
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "implicit" in err


def test_md_one_replica_gets_a_blocking_error_bar(capsys):
    """--replicas 1 runs (it was refused) and reports the blocking error of its time series."""
    assert main(["md", "--alpha", "0.5", "--collisions", "4000", "--replicas", "1", "--seed", "2",
                 "--json", "--quiet"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["parameters"]["replicas"] == 1
    for q in ("gamma_T", "gamma_R"):
        assert d["error_bars"][q]["method"] == "blocking"
        assert d[f"{q}_err"] == d["error_bars"][q]["blocking_error"] > 0

"""``needlebath plot``: sweep and points files drawn as error-bar curves."""

from __future__ import annotations

import json

import numpy as np
import pytest

from needlebath.scene import InputError
from needlebath.validation import plot
from needlebath.validation import points as runner
from needlebath.cli import main
from needlebath.validation.executors import run_points
from needlebath.validation.points import grid_points
from helpers import fake

runner.register_method("fake", fake)


def _other(scene, seed, **kw):
    return dict(fake(scene, seed, **kw), method="other")


runner.register_method("other", _other)


@pytest.fixture
def sweep_file(tmp_path):
    """Two methods over a linear alpha grid, and a geometric m/M grid, as one JSON Lines file."""
    f = tmp_path / "s.jsonl"
    pts = (grid_points("fake", alpha=np.linspace(0.1, 0.9, 5), collisions=400, replicas=4)
           + grid_points("other", alpha=np.linspace(0.1, 0.9, 5), collisions=400, replicas=4))
    run_points(pts, 1, results=f)
    return f


def _lines_with_errors(ax):
    return [c for c in ax.containers if hasattr(c, "has_yerr")]


def test_curves_one_per_method_and_quantity_with_error_bars(sweep_file):
    recs = plot.load_points(sweep_file)
    ax = plot.curves(recs, "alpha", ["gamma_T", "gamma_R"])
    conts = _lines_with_errors(ax)
    assert len(conts) == 4                                      # 2 methods x 2 quantities
    assert all(c.has_yerr for c in conts)
    labels = sorted(t.get_text() for t in ax.get_legend().get_texts())
    assert labels == ["gamma_R (method=fake)", "gamma_R (method=other)", "gamma_T (method=fake)",
                      "gamma_T (method=other)"]
    x, y = conts[0].lines[0].get_data()
    np.testing.assert_allclose(x, np.linspace(0.1, 0.9, 5))
    by_alpha = {r["scene"]["restitution"]: r for r in recs if r["method"] == "fake"}
    np.testing.assert_allclose(y, [by_alpha[a]["gamma_T"] for a in x])  # the records' values
    assert ax.get_xscale() == "linear"
    one = plot.curves(recs, "alpha", ["gamma_T"], by=["task"])      # every point in one curve
    assert len(_lines_with_errors(one)) == 1


def test_geometric_grid_gets_a_log_axis(tmp_path):
    f = tmp_path / "m.jsonl"
    run_points(grid_points("fake", alpha=[0.5], mass_ratio=np.geomspace(0.01, 100, 5), collisions=400,
                           replicas=4), 0, results=f)
    ax = plot.curves(plot.load_points(f), "mass_ratio", ["gamma_T"])
    assert ax.get_xscale() == "log"
    assert plot.is_geometric([1, 2, 4, 8]) and not plot.is_geometric([1, 2, 3, 4])
    assert not plot.is_geometric([0.1, 1]) and not plot.is_geometric([0, 1, 2])
    assert plot.curves(plot.load_points(f), "mass_ratio", ["gamma_T"], xscale="linear").get_xscale() == "linear"


@pytest.mark.parametrize("fmt,magic", [("png", b"\x89PNG\r\n\x1a\n"), ("svg", b"<svg"), ("pdf", b"%PDF-")])
def test_cli_writes_each_format(sweep_file, tmp_path, capsys, fmt, magic):
    out = tmp_path / f"fig.{fmt}"
    assert main(["plot", str(sweep_file), "--x", "alpha", "--y", "gamma_T,gamma_R", "--by", "method",
                 "--out", str(out)]) == 0
    data = out.read_bytes()
    assert (magic in data[:400]) if fmt == "svg" else data.startswith(magic)
    assert f"wrote {out}" in capsys.readouterr().out
    other = tmp_path / "fig_noext"
    assert main(["plot", str(sweep_file), "--out", str(other), "--format", fmt]) == 0
    data = other.read_bytes()
    assert (magic in data[:400]) if fmt == "svg" else data.startswith(magic)


def test_cli_reads_sweep_json_output(sweep_file, tmp_path):
    recs = [json.loads(line) for line in sweep_file.read_text().splitlines()]
    j = tmp_path / "s.json"
    j.write_text(json.dumps({"points": recs}, indent=2))             # what `sweep --json` prints
    out = tmp_path / "f.png"
    assert main(["plot", str(j), "--y", "gamma_T", "--out", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("argv", [["--y", "gamma_X"], ["--x", "alfa"], ["--by", "methd"]])
def test_bad_field_is_one_line_listing_the_fields(sweep_file, tmp_path, capsys, argv):
    assert main(["plot", str(sweep_file), *argv, "--out", str(tmp_path / "f.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fields present" in err[0]
    for name in ("gamma_T", "gamma_R", "restitution", "collisions"):
        assert name in err[0]
    assert not (tmp_path / "f.png").exists()


def test_bad_files_are_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"a": 1}\nnot json\n{"b": 2}\n')
    assert main(["plot", str(bad), "--out", str(tmp_path / "f.png")]) == 2
    assert "line 2" in capsys.readouterr().err
    assert main(["plot", str(tmp_path / "missing.jsonl"), "--out", str(tmp_path / "f.png")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    with pytest.raises(InputError, match="format"):
        plot.save(plot.curves([{"scene": {"restitution": 0.5}, "gamma_T": 1.0}], "alpha", ["gamma_T"]),
                  tmp_path / "f.gif")

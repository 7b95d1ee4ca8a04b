"""dsmc.run / dsmc.relax as a user sees them: reproducibility whatever the workers, input
validation, the result record, histograms, relaxation against the theory, compilation on a
read-only filesystem, and the CLI."""

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from needlebath import dsmc
from needlebath import theory
from needlebath.dsmc import replica
from needlebath.scene import InputError, Scene
from needlebath.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _same(a, b):
    assert a.gamma_T == b.gamma_T and a.gamma_R == b.gamma_R
    assert np.array_equal(a.replica_gamma_T, b.replica_gamma_T)
    assert a.cost.collisions == b.cost.collisions and a.cost.events == b.cost.events


def test_same_seed_same_numbers_whatever_the_workers(monkeypatch):
    scene = Scene(0.7, mass_ratio=0.5, inertia=1 / 16, density=2.0)
    runs = [dsmc.run(scene, 90_001, replicas=5, seed=17, workers=w, histograms=True) for w in (1, 2, 3)]
    for r in runs[1:]:
        _same(runs[0], r)
        for k in ("v_normal", "v_axial", "omega"):
            assert np.array_equal(runs[0].histograms[k].density, r.histograms[k].density)
    # chunking of the kernel calls does not change a single number either
    monkeypatch.setattr(replica, "CHUNK", 1000)
    _same(runs[0], dsmc.run(scene, 90_001, replicas=5, seed=17, workers=2, histograms=True))
    # and a different seed does
    other = dsmc.run(scene, 90_001, replicas=5, seed=18)
    assert other.gamma_T != runs[0].gamma_T
    assert runs[0].cost.collisions == 90_001


@pytest.mark.parametrize("kwargs,match", [
    ({"collisions": -5}, "collisions"),
    ({"collisions": 0}, "collisions"),
    ({"collisions": 1.5}, "collisions"),
    ({"collisions": float("nan")}, "collisions"),
    ({"collisions": 10**13}, "collisions"),
    ({"collisions": True}, "collisions"),
    ({"collisions": "many"}, "collisions"),
    ({"collisions": 3, "replicas": 4}, "collisions"),
    ({"replicas": 0}, "replicas"),
    ({"workers": 0}, "workers"),
    ({"rate": "bogus"}, "rate"),
    ({"seed": -1}, "seed"),
    ({"seed": 1.5}, "seed"),
    ({"start": (float("nan"), 1.0)}, "gamma_T"),
    ({"burn_in_time": -1.0}, "burn_in_time"),
    ({"burn_in_collisions": -1}, "burn_in_collisions"),
    ({"burn_in_time": 1.0, "burn_in_collisions": 10}, "not both"),
    ({"progress": 3}, "progress"),
    ({"histograms": "yes"}, "histograms"),
    ({"collisions": 150, "replicas": 2, "histograms": True}, "histograms"),
])
def test_bad_input_raises_input_error(kwargs, match):
    args = {"collisions": 1000, **kwargs}
    collisions = args.pop("collisions")
    with pytest.raises(InputError, match=match):
        dsmc.run(Scene(0.5), collisions, **args)


def test_bad_scene_and_relax_input():
    with pytest.raises(InputError, match="scene"):
        dsmc.run({"restitution": 0.5}, 1000)
    with pytest.raises(InputError):
        Scene(float("nan"))
    for times in ([1.0, 0.5], [-1.0, 1.0], [0.0, float("nan")], [], "abc"):
        with pytest.raises(InputError, match="times"):
            dsmc.relax(Scene(0.5), 1.0, 1.0, times, replicas=2)
    with pytest.raises(InputError, match="gamma_T0"):
        dsmc.relax(Scene(0.5), -1.0, 1.0, [0.0, 1.0], replicas=2)
    with pytest.raises(InputError, match="replicas"):
        dsmc.relax(Scene(0.5), 1.0, 1.0, [0.0, 1.0], replicas=0)


def test_result_record_and_cost():
    seen = []
    r = dsmc.run(Scene(0.5), 200_000, replicas=2, seed=3, progress=seen.append)
    d = r.to_dict()
    json.dumps(d, allow_nan=False)
    for key in ("gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err", "collisions", "wall_seconds",
                "collisions_per_second", "compile_seconds", "cpu_seconds", "events", "encounters", "hops",
                "autocorrelation_time", "burn_in_time", "burn_in_collisions", "burn_in_plan", "replicas", "rate", "workers", "scene", "seed", "version"):
        assert key in d, key
    assert d["collisions"] == 200_000 and d["rate"] == "exact" and d["replicas"] == 2
    assert d["autocorrelation_time"]["gamma_T"]["collisions"] > 0
    assert r.cost.events > r.cost.collisions
    assert r.burn_in_time > 0 and r.burn_in_collisions > 0
    assert seen and seen[-1] == 1.0
    p = dict(r.provenance.parameters)
    assert p["rate"] == "exact" and p["replicas"] == 2 and p["collisions"] == 200_000
    with pytest.raises(Exception):
        r.gamma_T = None  # frozen


def test_one_replica_uses_the_blocking_error():
    r = dsmc.run(Scene(0.5), 400_000, replicas=1, seed=4)
    a = r.autocorrelation_time["gamma_T"]
    assert r.gamma_T.error == a.error_blocking and math.isfinite(a.error_blocking)


def test_replica_and_blocking_errors_agree():
    # two estimates of the same error bar: spread of 16 replica means (relative error
    # ~ 1/sqrt(2*15) = 18 %) and pooled blocking plateaus
    r = dsmc.run(Scene(0.5, density=3.0), 3_200_000, replicas=16, seed=5, workers=2)
    for q in ("gamma_T", "gamma_R"):
        ratio = getattr(r, q).error / r.autocorrelation_time[q].error_blocking
        assert 0.5 < ratio < 1.6  # ~ k = 3 in units of the 18 % relative error


def test_histograms_are_normalised_and_consistent_with_gamma():
    r = dsmc.run(Scene(0.5), 2_000_000, replicas=8, seed=6, workers=2, histograms=True)
    h = r.histograms
    for k in ("v_normal", "v_axial", "omega"):
        width = np.diff(h[k].edges)
        assert np.sum(h[k].density * width) == pytest.approx(1.0, abs=1e-6)
        assert np.all(h[k].error >= 0) and h[k].error.max() > 0
    # grid-time samples estimate the same time average as sum E dt / sum dt
    mean_var = 0.5 * (h["v_normal"].variance.value + h["v_axial"].variance.value)
    err = 0.5 * math.hypot(h["v_normal"].variance.error, h["v_axial"].variance.error)
    assert abs(mean_var - r.gamma_T.value) <= 4 * math.hypot(err, r.gamma_T.error)  # k = 4
    w = h["omega"].variance
    assert abs(w.value * r.scene.inertia - r.gamma_R.value) <= 4 * math.hypot(w.error * r.scene.inertia, r.gamma_R.error)  # k = 4
    # the distributions are close to Gaussian at M = m (|excess kurtosis| < 0.1)
    assert abs(h["v_normal"].excess_kurtosis.value) < 0.1


def test_relaxation_follows_the_theory_at_low_density():
    """theory.relax assumes a Gaussian velocity at all times; at n L^2 = 0.1 (the needle
    turns many times between collisions) and from the bath temperature the DSMC ensemble
    (100 000 replicas, error bars 0.3-0.45 %) follows it at t = 5, 15, 40 (a third, one
    and three slowest decay times) within k = 4, no allowance (1.3-1.8 %; the old test
    allowed 2 % + 4 error bars of 3000 replicas, ~10-13 %). Measured: at most 1.9 error
    bars (gamma_R -0.86(45) % at t = 5). From (2, 2) the ansatz is off by -3.4(5) % in
    gamma_R at t = 15: transients are not Gaussian."""
    scene = Scene(0.5, mass_ratio=1.0, inertia=1 / 12, density=0.1)
    times = [0.0, 5.0, 15.0, 40.0]
    ens = dsmc.relax(scene, 1.0, 1.0, times, replicas=100_000, seed=1, workers=2)
    th = theory.relax(scene, 1.0, 1.0, times)
    assert np.all(np.abs(ens.gamma_T - th.gamma_T) <= 4 * ens.gamma_T_err)  # k = 4
    assert np.all(np.abs(ens.gamma_R - th.gamma_R) <= 4 * ens.gamma_R_err)  # k = 4
    assert np.all(ens.gamma_T_err < 0.005 * th.gamma_T) and np.all(ens.gamma_R_err < 0.005 * th.gamma_R)
    # reproducible whatever the workers
    a = dsmc.relax(scene, 2.0, 0.3, times, replicas=3000, seed=8, workers=2)
    b = dsmc.relax(scene, 2.0, 0.3, times, replicas=3000, seed=8, workers=1)
    assert np.array_equal(a.gamma_T, b.gamma_T) and np.array_equal(a.gamma_R_err, b.gamma_R_err)


def test_axial_velocity_lags_at_high_density():
    # at n = 20 collisions cool v.u_perp long before the needle has turned (rotation time
    # sqrt(I / (gamma_R T)) ~ 0.4): gamma_T stays near (gamma_T0 + gamma_perp)/2, far above
    # the isotropic theory (measured: 1.20 +- 0.025 against 0.60 at t = 0.3)
    scene = Scene(0.6, density=20.0)
    times = np.array([0.0, 0.15, 0.3])
    ens = dsmc.relax(scene, 2.0, 0.3, times, replicas=2000, seed=9, workers=2)
    th = theory.relax(scene, 2.0, 0.3, times)
    assert np.all(ens.gamma_T[1:] - th.gamma_T[1:] > 10 * ens.gamma_T_err[1:])  # k = 10
    assert np.all(ens.gamma_T[1:] > 1.0)


def _make_unwritable(path: Path):
    """A path under a regular file: no directory can be created there, even by root."""
    blocker = path / "blocker"
    blocker.parent.mkdir(parents=True, exist_ok=True)
    blocker.write_text("not a directory")
    return blocker / "cache"


def test_compiles_where_no_cache_is_writable(tmp_path):
    # copy the packages in their installed layout (the methods inside needlebath/), make every
    # numba cache location unusable, and run the copy from PYTHONPATH
    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(ROOT / "needlebath", tmp_path / "needlebath", ignore=ignore)
    for pkg in ("dsmc", "theory"):
        shutil.copytree(ROOT / pkg, tmp_path / "needlebath" / pkg, ignore=ignore)
    for pkg in ("needlebath", "needlebath/dsmc"):
        (tmp_path / pkg / "__pycache__").write_text("a file where the in-tree cache would go")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(_make_unwritable(tmp_path)),
               XDG_CACHE_HOME=str(_make_unwritable(tmp_path / "x")), HOME=str(_make_unwritable(tmp_path / "h")),
               PYTHONPATH=str(tmp_path), PYTHONDONTWRITEBYTECODE="1")
    code = ("from needlebath import dsmc, Scene; "
            f"assert dsmc.__file__.startswith({str(tmp_path)!r}), dsmc.__file__; "
            "r = dsmc.run(Scene(0.5), 20000, replicas=2, seed=1); "
            "print(r.gamma_T.value, r.cost.compile_seconds)")
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    value, compile_seconds = map(float, out.stdout.split())
    assert 0.2 < value < 1.0 and compile_seconds > 0


# --- CLI ---------------------------------------------------------------------------

def test_cli_text_and_json(capsys):
    assert main(["dsmc", "--alpha", "0.5", "--collisions", "1e5", "--replicas", "2", "--seed", "3"]) == 0
    text = capsys.readouterr().out
    assert "gamma_T" in text and "autocorrelation time" in text
    assert main(["dsmc", "--alpha", "0.5", "--mass-ratio", "2", "--inertia", "1/16", "--density", "3",
                 "--collisions", "1e5", "--replicas", "2", "--seed", "3", "--workers", "2",
                 "--rate", "frozen", "--histograms", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err", "collisions", "wall_seconds",
                "collisions_per_second", "autocorrelation_time", "scene", "seed", "version"):
        assert key in d
    assert d["scene"]["inertia"] == pytest.approx(1 / 16) and d["rate"] == "frozen" and d["seed"] == 3
    assert "histograms" in d
    # same as the library call
    r = dsmc.run(Scene(0.5, 2.0, 1 / 16, 3.0), 100_000, replicas=2, seed=3, rate="frozen")
    assert d["gamma_T"] == r.gamma_T.value


@pytest.mark.parametrize("argv", [
    ["--collisions", "-5"], ["--collisions", "1e13"], ["--collisions", "nan"], ["--rate", "magic"],
    ["--replicas", "0"], ["--alpha", "1.5"], ["--alpha", "nan"], ["--inertia", "-1"],
    ["--collisions", "3", "--replicas", "4"],
    ["--burn-in-time", "-1"], ["--burn-in-time", "nan"], ["--burn-in-time", "1e13"], ["--density", "1e300"],
    ["--density", "1e-16"], ["--inertia", "1e8"], ["--replicas", "20000"],
])
def test_cli_bad_input_one_line_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        status = main(["dsmc", *argv])
        raise SystemExit(status)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err and "\n" not in err and "Traceback" not in err


def test_cli_one_replica_burn_in_and_error_bar_source(capsys):
    assert main(["dsmc", "--collisions", "1e5", "--replicas", "1", "--burn-in-time", "20", "--seed", "2"]) == 0
    text = capsys.readouterr().out
    assert "nan" not in text and "n/a (one replica)" in text
    assert "blocking error" in text and "burn-in per replica: 20 L sqrt(M/T)" in text
    assert "+- 0.0000 " not in text and "+- 0.00000 " not in text
    assert main(["dsmc", "--collisions", "1e5", "--replicas", "1", "--burn-in-time", "20", "--seed", "2",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["burn_in_time"] == 20.0 and d["burn_in_collisions"] > 0
    assert d["error_bars"]["gamma_T"]["method"] == "blocking"


def test_memory_does_not_grow_with_run_length():
    import tracemalloc

    def peak(n):
        dsmc.run(Scene(0.5), 1000, replicas=2, seed=1, histograms=True)  # compiled, warm
        tracemalloc.start()
        dsmc.run(Scene(0.5), n, replicas=2, seed=1, histograms=True)
        _, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return top

    small, large = peak(20_000), peak(2_000_000)
    assert large < small + 200_000  # bytes: no per-collision storage

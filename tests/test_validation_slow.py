"""The real thing, opt-in (`pytest -m slow`): `needlebath validate --quick` within its CPU
budget, and `needlebath regress` against the stored baseline in tests/validation/."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).parent
ROOT = HERE.parent


def _needlebath(*args, timeout):
    return subprocess.run([sys.executable, "-m", "needlebath", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=str(HERE))  # not the root: its needlebath/ would shadow the package


#: The project's C yardstick (an independent plain DSMC; its driver compiles it with cc -O2 and
#: prints "... N Mcoll/s ...", N in million collisions per CPU second).
YARDSTICK = ROOT / "benchmarks" / "yardstick.py"
#: The budget of `validate --quick` in CPU seconds of the whole process tree, as a multiple of
#: the yardstick's CPU seconds for 1e7 collisions: 480 CPU s (4 minutes on 2 cores) where the
#: yardstick takes 2.7 s (3.7 Mcoll/s). Measured: a first run (numba compiling every kernel) took
#: 334 CPU s, about 125 of them, on a shared 2-core machine (the yardstick then was the same loop
#: built with -O3 -march=native, measured 5 % faster than the -O2 build benchmarks/yardstick.py makes).
BUDGET_YARDSTICKS = 180
#: Without a yardstick (no compiler), the budget in CPU seconds.
BUDGET_CPU_SECONDS = 480


def _yardstick_seconds():
    """CPU seconds the C yardstick takes for 1e7 collisions, or None when it cannot run."""
    import re
    if not YARDSTICK.is_file():
        return None
    out = subprocess.run([sys.executable, str(YARDSTICK)], capture_output=True, text=True, timeout=120)
    m = re.search(r"([0-9.]+) Mcoll/s", out.stdout)
    return 10.0 / float(m.group(1)) if out.returncode == 0 and m else None


@pytest.mark.slow
def test_validate_quick_within_budget(tmp_path):
    """The whole quick report within a CPU budget (never wall seconds: the machine may be shared)."""
    import resource
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = _needlebath("validate", "--quick", "--out", str(tmp_path / "v"), "--fresh", timeout=1800)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    assert out.returncode == 0, out.stderr[-2000:]
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)  # the tree: workers are reaped
    yard = _yardstick_seconds()
    if yard is None:
        assert cpu <= BUDGET_CPU_SECONDS, f"validate --quick took {cpu:.0f} CPU s (budget {BUDGET_CPU_SECONDS})"
    else:
        assert cpu <= BUDGET_YARDSTICKS * yard, (f"validate --quick took {cpu:.0f} CPU s = {cpu / yard:.0f} yardsticks "
                                                 f"(budget {BUDGET_YARDSTICKS}; one yardstick {yard:.2f} CPU s)")
    res = json.loads((tmp_path / "v" / "results.json").read_text())
    html = (tmp_path / "v" / "report.html").read_text()
    assert "data:image/png;base64," in html and "<script" not in html
    # theory against DSMC on the paper's Figs 2-3: the Gaussian theory is known to be off by a few 0.1 %
    # at M = m, i.e. up to a few error bars at this budget; MD may legitimately differ (finite density)
    import re
    for v in res["verdict"]:
        if v["study"] in ("fig2", "fig3") and v["DSMC − theory"] != "-":
            sig = [abs(float(x)) for x in re.findall(r"\(([+-]?[0-9.]+)σ\)", v["DSMC − theory"])]
            assert max(sig) <= 6, v  # k = 6
            rel = [abs(float(x)) for x in re.findall(r"([+-][0-9.]+)%", v["DSMC − theory"])]
            assert max(rel) <= 1.0, v  # the paper: "never greater than 1 %"


@pytest.mark.slow
def test_regress_against_stored_baseline(tmp_path):
    base = HERE / "validation" / "regress_baseline.json"
    assert base.is_file(), "the stored baseline is missing (see tests/validation/README.md)"
    out = _needlebath("regress", "--baseline", str(base), "--junit", str(tmp_path / "j.xml"), timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-1000:]

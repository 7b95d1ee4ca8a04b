"""The real thing, opt-in (`pytest -m slow`): `needlebath validate --quick` within its time
budget, and `needlebath regress` against the stored baseline in tests/validation/."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

HERE = Path(__file__).parent
ROOT = HERE.parent


def _needlebath(*args, timeout):
    return subprocess.run([sys.executable, "-m", "needlebath", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=str(ROOT))


@pytest.mark.slow
def test_validate_quick_within_budget(tmp_path):
    t0 = time.perf_counter()
    out = _needlebath("validate", "--quick", "--out", str(tmp_path / "v"), "--fresh", timeout=600)
    wall = time.perf_counter() - t0
    assert out.returncode == 0, out.stderr[-2000:]
    assert wall <= 240, f"validate --quick took {wall:.0f} s (budget 240 s)"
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
    if not base.exists():
        pytest.skip("no stored baseline (see tests/validation/README.md)")
    out = _needlebath("regress", "--baseline", str(base), "--junit", str(tmp_path / "j.xml"), timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-1000:]

"""CI regression: write a baseline of the regression scenes, re-run them and compare.

A baseline is JSON: ``{"format": "needlebath-baseline/1", "seed", "version", "points": [...]}``
where each point is a sweep record (its ``point`` key, ``options``, scene and method let it
be re-run exactly, with the same derived seed). :func:`regress` re-runs every point.
Re-runs use the same seeds, so unchanged code gives the same numbers bit for bit: such a
quantity is reported as ``bit-identical``. Any other is compared with the combined error
test: it is flagged when it moved by more than ``sigma`` combined error bars; a
deterministic quantity (zero error bars, the theory) is flagged when it moves beyond
round-off. A point whose re-run failed (record status ``"failed"``: a physical failure
such as a stall) or raised an error in our code (status ``"error"``) fails the regression
and is listed with its status.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

from needlebath.result import VERSION, jsonable
from needlebath.scene import InputError, Scene
from needlebath.validation.budget import theory_point
from needlebath.validation.executors import run_points
from needlebath.validation.points import Point, method_function, point_key

__all__ = ["regress_points", "write_baseline", "load_baseline", "regress", "format_table", "junit_xml", "FORMAT"]

FORMAT = "needlebath-baseline/1"
#: Relative tolerance for quantities without an error bar (the deterministic theory).
EXACT_RTOL = 1e-9


def regress_points() -> list[Point]:
    """The CI regression set (about two minutes on one core, compilation included).

    The budgets are chosen so that ``regress`` (4 combined error bars) sees a shift of
    0.5 % in any contact-DSMC gamma and of 1 % in the precise MD point's gammas
    (tests/validation/README.md lists the smallest shift each point sees):

    - theory on Fig. 2's alphas and on m/M = 0.1, 10 with I = 1/12, 1/16 (exact);
    - exact contact DSMC on alpha in {0.1, 0.5, 0.9, 1} x m/M in {0.1, 1, 10}, 16 replicas
      (the replica error, not the larger of it and blocking), collisions per scene scaled
      from the errors measured with the previous budgets to an error bar of about 0.062 %;
      the frozen-rate variant at n L^2 = 0.1 and 10, likewise;
    - the encounter DSMC (the exact dilute limit) at alpha = 0.5 and 0.9, M = m;
    - MD: one precise point (alpha = 0.9, n L^2 = 3, 3e6 collisions, 10 replicas: error
      bars ~0.14 %) and three short runs at n L^2 = 0.1 (alpha = 1 checks equipartition
      with the walls), which see shifts of 2-4 %.

    Returns
    -------
    list of Point
        The regression set, in a fixed order.
    """
    pts = [theory_point(Scene(restitution=a)) for a in (0.1, 0.5, 0.9, 1.0)]
    pts += [theory_point(Scene(restitution=0.9, mass_ratio=m, inertia=i)) for m in (0.1, 10.0) for i in (1 / 12, 1 / 16)]
    # millions of collisions per (alpha, m/M): N (error at N / 0.062 %)^2, rounded up
    exact = {(0.1, 0.1): 53, (0.1, 1.0): 11, (0.1, 10.0): 15, (0.5, 0.1): 35, (0.5, 1.0): 10,
             (0.5, 10.0): 21, (0.9, 0.1): 25, (0.9, 1.0): 16, (0.9, 10.0): 39, (1.0, 0.1): 20,
             (1.0, 1.0): 11, (1.0, 10.0): 85}
    for (a, m), millions in exact.items():
        pts.append(Point.make("dsmc", Scene(restitution=a, mass_ratio=m), collisions=millions * 1_000_000,
                              replicas=16, rate="exact"))
    for n, millions in ((0.1, 10), (10.0, 54)):
        pts.append(Point.make("dsmc", Scene(restitution=0.5, density=n), collisions=millions * 1_000_000,
                              replicas=16, rate="frozen"))
    for a in (0.5, 0.9):
        pts.append(Point.make("dsmc", Scene(restitution=a, density=1.0), operator="encounter",
                              collisions=2_000_000, replicas=8))
    pts.append(Point.make("md", Scene(restitution=0.9, density=3.0), collisions=3_000_000, replicas=10,
                          walls="thermal"))
    for a in (0.5, 0.9, 1.0):
        pts.append(Point.make("md", Scene(restitution=a, density=0.1), collisions=200_000, replicas=4,
                              walls="thermal"))
    return pts


def write_baseline(points: list[Point], path, *, seed: int = 0, workers: int = 1, progress=None) -> dict:
    """Run ``points`` and write them as a baseline file; returns the baseline dict.

    Parameters
    ----------
    points : list of Point
        The points to run.
    path : str or pathlib.Path
        The baseline file to write (JSON).
    seed : int
        The root seed every point's seed derives from.
    workers : int
        Local worker processes.
    progress : callable, optional
        Called with the fraction of points done (or a Progress bar, told the points done).

    Returns
    -------
    dict
        format, version, seed, wall_seconds (s) and the points' records.
    """
    path = Path(path)
    if not path.resolve().parent.is_dir():
        raise InputError(f"directory {path.parent} does not exist")
    if path.is_dir():
        raise InputError(f"{path} is a directory")
    if not points:
        raise InputError("no regression point to run")
    t0 = time.perf_counter()
    records = run_points(points, seed, workers=workers, progress=progress)
    failed = [r for r in records if r.get("status") != "ok"]
    if failed:
        raise InputError(f"baseline point failed ({failed[0].get('failure')}): {failed[0].get('message')}")
    out = {"format": FORMAT, "version": VERSION, "seed": seed, "wall_seconds": time.perf_counter() - t0,
           "points": records}
    try:
        path.write_text(json.dumps(jsonable(out), indent=1, allow_nan=False) + "\n")
    except OSError as exc:
        raise InputError(f"cannot write the baseline {path}: {exc.strerror or exc}") from None
    return out


def load_baseline(path) -> tuple[int, list[Point], list[dict]]:
    """(seed, points, records) of a baseline file; InputError naming what is wrong.

    Parameters
    ----------
    path : str or pathlib.Path
        The baseline file.

    Returns
    -------
    seed : int
        Its root seed.
    points : list of Point
        Its points.
    records : list of dict
        Their stored records.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"baseline {path} does not exist")
    try:
        data = json.loads(path.read_text())
    except OSError as exc:
        raise InputError(f"cannot read the baseline {path}: {exc.strerror or exc}") from None
    except (ValueError, UnicodeDecodeError) as exc:
        raise InputError(f"baseline {path} is not JSON ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise InputError(f"baseline {path} is not a needlebath baseline (expected format {FORMAT!r})")
    seed = data.get("seed")
    recs = data.get("points")
    if not isinstance(seed, int) or seed < 0 or not isinstance(recs, list) or not recs:
        raise InputError(f"baseline {path} has no seed or no points")
    points = []
    for i, r in enumerate(recs):
        try:
            scene = Scene.from_dict(r["scene"])
            opts = r.get("options") or {}
            p = Point.make(r["method"], scene, task=r.get("task", "steady"),
                           **{k: (tuple(v) if isinstance(v, list) else v) for k, v in opts.items()})
            if point_key(p) != r["point"]:
                raise ValueError("its point key does not match its scene and options")
            for q in ("gamma_T", "gamma_R"):
                float(r[q])
                float(r.get(f"{q}_err") or 0.0)
        except InputError as exc:
            raise InputError(f"baseline {path}, point {i + 1}: {exc}") from None
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"baseline {path}, point {i + 1} is malformed: {exc}") from None
        points.append(p)
    return seed, points, recs


def _rows(old: list[dict], new: list[dict], sigma: float) -> list[dict]:
    rows = []
    for o, n in zip(old, new):
        label = Point.make(o["method"], Scene.from_dict(o["scene"]), task=o.get("task", "steady"),
                           **{k: (tuple(v) if isinstance(v, list) else v)
                              for k, v in (o.get("options") or {}).items()}).describe()
        for q in ("gamma_T", "gamma_R"):
            ov, oe = float(o[q]), float(o.get(f"{q}_err") or 0.0)
            status = n.get("status", "ok")
            if status != "ok" or n.get(q) is None:
                status = status if status in ("failed", "error") else "error"
                rows.append(dict(point=label, quantity=q, baseline=ov, baseline_err=oe, value=None, err=None,
                                 deviation=math.inf, passed=False, identical=False, status=status,
                                 message=f"{status} now ({n.get('failure')}): {n.get('message')}"))
                continue
            nv, ne = float(n[q]), float(n.get(f"{q}_err") or 0.0)
            identical = nv == ov and ne == oe
            err = math.hypot(oe, ne)
            diff = nv - ov
            if identical:
                dev, passed = 0.0, True
            elif err > 0:
                dev = diff / err
                passed = abs(dev) <= sigma
            else:
                tol = EXACT_RTOL * max(1.0, abs(ov))
                dev = 0.0 if diff == 0 else diff / tol
                passed = abs(diff) <= tol
            if identical:
                message = "bit-identical"
            elif passed:
                message = f"moved {diff:+.3g} ({dev:+.1f} combined error bars): within {sigma:g}"
            else:
                message = f"moved {diff:+.3g} ({dev:+.1f} combined error bars)"
            rows.append(dict(point=label, quantity=q, baseline=ov, baseline_err=oe, value=nv, err=ne,
                             deviation=dev, passed=passed, identical=identical, status="ok",
                             message=message))
    return rows


def regress(path, *, sigma: float = 4.0, workers: int = 1, progress=None) -> tuple[bool, list[dict], dict]:
    """Re-run a baseline's points with its seed; (all passed, rows, info).

    Parameters
    ----------
    path : str or pathlib.Path
        The baseline file.
    sigma : float
        How many combined error bars a quantity may move, > 0.
    workers : int
        Local worker processes that re-run the points (the numbers do not depend on them).
    progress : callable, optional
        Called with the fraction of points done (or a Progress bar, told the points done).

    Returns
    -------
    passed : bool
        Whether every quantity is within ``sigma`` (theory: a relative 1e-9).
    rows : list of dict
        One per (point, quantity): baseline, value, their errors, deviation, passed, message.
    info : dict
        seed, sigma, points, wall_seconds (s), identical, error_points, failed_points.
    """
    if not (isinstance(sigma, (int, float)) and math.isfinite(sigma) and sigma > 0):
        raise InputError(f"--sigma must be a positive number, got {sigma!r}")
    seed, points, old = load_baseline(path)
    for p in points:
        method_function(p)  # an unknown method: InputError before anything runs
    t0 = time.perf_counter()
    new = run_points(points, seed, workers=workers, progress=progress)
    rows = _rows(old, new, sigma)
    info = {"seed": seed, "sigma": sigma, "points": len(points), "wall_seconds": time.perf_counter() - t0,
            "identical": sum(r["identical"] for r in rows),
            "error_points": sorted({r["point"] for r in rows if r["status"] == "error"}),
            "failed_points": sorted({r["point"] for r in rows if r["status"] == "failed"})}
    return all(r["passed"] for r in rows), rows, info


def _v(value, err):
    if value is None:
        return "-"
    return f"{value:.5f}" if not err else f"{value:.5f} ± {err:.5f}"


def format_table(rows: list[dict], sigma: float, *, failures_only: bool = False) -> str:
    """Readable table of the comparison, failures marked (only them with ``failures_only``).

    Parameters
    ----------
    rows : list of dict
        As :func:`regress` returns them.
    sigma : float
        The threshold, in combined error bars.
    failures_only : bool
        Only the rows that moved beyond it.

    Returns
    -------
    str
        The table, one line a row.
    """
    head = f"{'':4} {'point':<52} {'qty':<8} {'baseline':>20} {'now':>20} {'dev (σ)':>8}"
    lines = [head, "-" * len(head)]
    for r in rows:
        if failures_only and r["passed"]:
            continue
        dev = r["deviation"]
        d = "inf" if not math.isfinite(dev) else ("=" if r.get("identical") else f"{dev:+.1f}")
        status = r.get("status", "ok")
        mark = "ok" if r["passed"] else ("ERR" if status == "error" else "FAIL")
        lines.append(f"{mark:4} {r['point'][:52]:<52} {r['quantity']:<8} "
                     f"{_v(r['baseline'], r['baseline_err']):>20} {_v(r['value'], r['err']):>20} {d:>8}"
                     + (f"  {r['message']}" if status != "ok" else ""))
    bad = sum(not r["passed"] for r in rows)
    same = sum(bool(r.get("identical")) for r in rows)
    errors = sorted({r["point"] for r in rows if r.get("status") == "error"})
    failed = sorted({r["point"] for r in rows if r.get("status") == "failed"})
    if errors:
        lines.append(f"{len(errors)} point(s) raised an error in the code: " + "; ".join(errors))
    if failed:
        lines.append(f"{len(failed)} point(s) failed (physical failure): " + "; ".join(failed))
    lines.append(f"{bad} of {len(rows)} quantities moved beyond {sigma:g} combined error bars"
                 + (" (exact quantities: beyond round-off)" if bad else "")
                 + f"; {same} of {len(rows)} bit-identical")
    return "\n".join(lines)


def junit_xml(rows: list[dict], info: dict) -> str:
    """JUnit XML: one testcase per (point, quantity), a <failure> for each that moved.

    Parameters
    ----------
    rows : list of dict
        As :func:`regress` returns them.
    info : dict
        As :func:`regress` returns it.

    Returns
    -------
    str
        The XML document.
    """
    errs = sum(r.get("status") == "error" for r in rows)
    fails = sum(not r["passed"] for r in rows) - errs
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<testsuites><testsuite name="needlebath-regress" tests="{len(rows)}" failures="{fails}" errors="{errs}" '
           f'time="{info.get("wall_seconds", 0.0):.3f}">']
    for r in rows:
        name = quoteattr(f"{r['point']} {r['quantity']}")
        out.append(f'<testcase classname="needlebath.regress" name={name}>')
        if not r["passed"]:
            msg = (f"{r['quantity']}: baseline {_v(r['baseline'], r['baseline_err'])}, now {_v(r['value'], r['err'])}; "
                   f"{r['message']}; threshold {info['sigma']:g} sigma")
            tag = "error" if r.get("status") == "error" else "failure"
            out.append(f"<{tag} message={quoteattr(msg)}>{escape(msg)}</{tag}>")
        out.append("</testcase>")
    out.append("</testsuite></testsuites>")
    return "\n".join(out) + "\n"

"""``needlebath validate``: run the studies of :mod:`validation.scenes`, judge, chart, report.

The report is a ladder of four methods, each dropping one approximation of the one before:

====  ==========================================  =============================================
rung  method                                      drops, compared with the rung before
====  ==========================================  =============================================
1     ``theory`` (contact operator, Gaussian      -
      ansatz)
2     ``dsmc``, operator ``contact`` (exact for   the Gaussian ansatz
      the paper's equation)
3     ``dsmc``, operator ``encounter`` (exact     the single-contact collision (recollisions,
      dilute limit)                               chatter, sliding with the same point)
4     ``md`` at bath density n (the physical      the dilute limit (depletion, cold
      system)                                     neighbourhood, overlapping encounters)
====  ==========================================  =============================================

Each neighbouring pair therefore measures one approximation, and the report names a cause
for a gap only through the pair that isolates it (:data:`PAIRS`); the three differences add
up to the theory-to-MD gap (:func:`attribute`).

The points of every study go through :func:`validation.sweep.run_points` (same seeds, same
executors, resumable through ``OUT/points.jsonl``); then each study is turned into tables,
charts and verdicts from the records alone. A method (or operator) that is not available
yet is skipped and the report says which scenes are missing and why.
"""

from __future__ import annotations

import dataclasses
import json
import math
import platform
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from needlebath.result import VERSION, jsonable
from needlebath.scene import InputError, Scene
from needlebath.validation import charts, scenes
from needlebath.validation.report import Figure, Section, Table, write_report
from needlebath.validation.runner import available, point_key, register_method
from needlebath.validation.scenes import rung
from needlebath.validation.sweep import output_lock, run_points

__all__ = ["run_validation", "analyse", "K_AGREE", "compare", "verdict", "pair_cell", "attribute",
           "density_slope", "RUNGS", "PAIRS"]

#: Agreement threshold in combined error bars for verdicts and maps.
K_AGREE = 3.0
#: Relative error bar above which a map cell is "slow" (at the map's budget).
SLOW_TARGET = {"theory": math.inf, "dsmc": 0.01, "md": 0.05}
#: The ladder, from the paper's theory to the physical system.
RUNGS = ("theory", "dsmc", "encounter", "md")
RUNG_LABEL = {"theory": "theory", "dsmc": "contact DSMC", "encounter": "encounter DSMC", "md": "MD"}
#: Neighbouring rungs (upper, lower) and the one approximation their difference measures.
PAIRS = (("dsmc", "theory", "Gaussian ansatz"), ("encounter", "dsmc", "recollisions"),
         ("md", "encounter", "density"))
#: The verdict table's column (and results.json key) of each pair.
PAIR_KEY = {"Gaussian ansatz": "DSMC − theory", "recollisions": "encounter − DSMC", "density": "MD − encounter"}
PAIR_TITLE = {"Gaussian ansatz": "Gaussian ansatz (DSMC − theory)",
              "recollisions": "recollisions (encounter − contact DSMC)",
              "density": "density (MD − encounter)"}
#: Relative departure that the dilute-limit breakdown and the validity map look for.
ONE_PERCENT = 0.01
_Q = (("gamma_T", "γT"), ("gamma_R", "γR"))


def _ok(rec):
    return rec is not None and rec.get("status", "ok") == "ok" and rec.get("gamma_T") is not None


def compare(a: dict, b: dict, quantity: str):
    """(a - b, combined error, deviation in error bars, relative difference) for ``quantity``."""
    x, y = a[quantity], b[quantity]
    ex, ey = a.get(f"{quantity}_err") or 0.0, b.get(f"{quantity}_err") or 0.0
    err = math.hypot(ex, ey)
    diff = x - y
    dev = diff / err if err > 0 else (0.0 if diff == 0 else math.copysign(math.inf, diff))
    return diff, err, dev, diff / y if y else math.nan


def _fmt(rec, q):
    if not _ok(rec):
        return "-" if rec is None else f"failed ({rec.get('failure')})"
    e = rec.get(f"{q}_err") or 0.0
    return f"{rec[q]:.4f}" if e == 0 else f"{rec[q]:.4f} ± {e:.4f}"


def _scene_label(s: dict, density=False):
    lab = f"alpha={s['restitution']:g}, m/M={s['mass_ratio']:g}, I={_frac(s['inertia'])}"
    return lab + (f", nL²={s['density']:g}" if density else "")


def _frac(i):
    for d in (12, 16, 48, 24):
        if abs(i - 1 / d) < 1e-12:
            return f"1/{d}"
    return f"{i:.4g}"


_LABEL = {"theory": "theory", "dsmc": "DSMC", "encounter": "encounter", "md": "MD"}


def pair_cell(upper: dict | None, lower: dict | None, k: float = K_AGREE) -> str:
    """One verdict cell: upper − lower for γT and γR, in % of lower and in combined error bars.

    ``"agree within k=3: γT +0.12% (+1.3σ), γR -0.05% (-0.4σ)"`` when both are within k
    error bars, ``"differ: ..."`` otherwise, ``"-"`` when either record is missing.
    """
    if not (_ok(upper) and _ok(lower)):
        return "-"
    parts, worst = [], 0.0
    for q, name in _Q:
        diff, err, dev, rel = compare(upper, lower, q)
        parts.append(f"{name} {100 * rel:+.2f}% ({dev:+.1f}σ)")
        worst = max(worst, abs(dev))
    head = f"agree within k={k:g}" if worst <= k else "differ"
    return f"{head}: " + ", ".join(parts)


def verdict(recs: dict, k: float = K_AGREE):
    """Agreement along the ladder on one scene: (text, worst deviation in error bars).

    ``recs`` maps rung (``theory``, ``dsmc``, ``encounter``, ``md``) to record (None when not
    run). Only neighbouring rungs are compared (:data:`PAIRS`), since each such pair differs
    by one approximation; pairs with a zero combined error bar are skipped.
    """
    pairs = []
    for hi, lo, name in PAIRS:
        a, b = recs.get(hi), recs.get(lo)
        if not (_ok(a) and _ok(b)):
            continue
        for q, qname in _Q:
            diff, err, dev, rel = compare(a, b, q)
            if err > 0:
                pairs.append((abs(dev), f"{_LABEL[hi]} − {_LABEL[lo]} {qname} {100 * rel:+.2f}% ({dev:+.1f}σ)"))
    missing = [m for m in recs if not _ok(recs[m])]
    if not pairs:
        return "no comparison possible" + (f" ({', '.join(missing)} missing)" if missing else ""), math.nan
    worst = max(pairs)
    tail = f"; {', '.join(missing)} missing" if missing else ""
    if worst[0] <= k:
        return f"agree (k={k:g}; worst {worst[0]:.1f}σ){tail}", worst[0]
    bad = [p for p in sorted(pairs, reverse=True) if p[0] > k]
    return "differ: " + "; ".join(p[1] for p in bad[:2]) + (f" (+{len(bad) - 2} more)" if len(bad) > 2 else "") + tail, worst[0]


def attribute(scene_recs: list, quantity: str, *, align: bool = False, k: float = K_AGREE) -> dict | None:
    """Split the theory-to-MD gap of one or more scenes into the three approximations.

    Parameters
    ----------
    scene_recs : list of dict
        One ``{rung: record}`` per scene, with all four rungs. A record shared by several
        scenes (the same dict object, e.g. one encounter limit for many MD densities) is
        one random variable: the error propagation accounts for the correlation.
    quantity : str
        ``gamma_T`` or ``gamma_R``.
    align : bool
        For a summary over scenes: keep only the scenes whose own gap MD − theory exceeds
        ``k`` error bars, and count each scene's differences with the sign of its gap, so
        that gaps of opposite signs add up instead of cancelling (``total`` is then the sum
        of the |gaps|; the shares still add up to 1).

    Returns
    -------
    dict or None
        ``total`` = sum over scenes of (MD − theory), ``total_err``, ``total_rel`` (in units
        of the summed theory values), and ``parts``: for each pair of :data:`PAIRS`,
        ``diff`` (summed upper − lower), ``err``, and ``share`` = diff / total with
        ``share_err`` (linear propagation with the full Jacobian over the distinct records).
        The three diffs add up to ``total`` exactly, so the shares add up to 1. None when a
        rung is missing in any scene.
    """
    if not scene_recs:
        return None
    index, values, errors = {}, [], []

    def idx(rec):
        if id(rec) not in index:
            index[id(rec)] = len(values)
            values.append(float(rec[quantity]))
            errors.append(float(rec.get(f"{quantity}_err") or 0.0))
        return index[id(rec)]

    rows, signs = [], []
    for recs in scene_recs:
        if not all(_ok(recs.get(r)) for r in RUNGS):
            return None
        if align:
            gap = recs["md"][quantity] - recs["theory"][quantity]
            gap_err = math.hypot(recs["md"].get(f"{quantity}_err") or 0.0, recs["theory"].get(f"{quantity}_err") or 0.0)
            if not abs(gap) > k * gap_err:
                continue
            signs.append(math.copysign(1.0, gap))
        else:
            signs.append(1.0)
        rows.append([idx(recs[r]) for r in RUNGS])
    if not rows:
        return None
    x, s = np.array(values), np.array(errors)
    n = len(x)
    # gradients of the summed differences d_i = sum_s sign_s (x[rung i+1] - x[rung i]) and of the total
    grad_d = np.zeros((3, n))
    grad_t = np.zeros(n)
    ref = 0.0
    for row, sign in zip(rows, signs):
        for i in range(3):
            grad_d[i, row[i + 1]] += sign
            grad_d[i, row[i]] -= sign
        grad_t[row[3]] += sign
        grad_t[row[0]] -= sign
        ref += x[row[0]]
    d = grad_d @ x
    total = float(grad_t @ x)
    total_err = float(np.sqrt(np.sum((grad_t * s) ** 2)))
    parts = []
    for i, (hi, lo, name) in enumerate(PAIRS):
        if total != 0:
            g = grad_d[i] / total - d[i] * grad_t / total ** 2
            share, share_err = float(d[i] / total), float(np.sqrt(np.sum((g * s) ** 2)))
        else:
            share = share_err = math.nan
        parts.append({"approximation": name, "pair": PAIR_KEY[name], "diff": float(d[i]),
                      "err": float(np.sqrt(np.sum((grad_d[i] * s) ** 2))), "share": share, "share_err": share_err})
    return {"quantity": quantity, "scenes": len(rows), "aligned": align, "total": total, "total_err": total_err,
            "total_rel": total / ref if ref else math.nan, "total_sigma": total / total_err if total_err > 0 else math.inf,
            "parts": parts}


def _attribution_text(att, k=K_AGREE, of=None) -> str:
    """'MD − theory −7.0% (−14σ): Gaussian ansatz 3 ± 2 %, recollisions 60 ± 5 %, density 37 ± 6 %'."""
    if att is None:
        return "-" if of is None else f"no scene with |MD − theory| beyond k={k:g}"
    if att["aligned"]:
        head = (f"mean |MD − theory| {100 * att['total_rel']:.2f}% over {att['scenes']} of {of} scenes with a gap "
                f"beyond k={k:g}")
        return head + ": " + ", ".join(f"{p['approximation']} {100 * p['share']:.0f} ± {100 * p['share_err']:.0f} %"
                                       for p in att["parts"])
    head = f"MD − theory {100 * att['total_rel']:+.2f}% ({att['total_sigma']:+.1f}σ)"
    if not abs(att["total_sigma"]) > k:
        return head + f": within k={k:g}, nothing to attribute"
    return head + ": " + ", ".join(f"{p['approximation']} {100 * p['share']:.0f} ± {100 * p['share_err']:.0f} %"
                                   for p in att["parts"])


def density_slope(densities, values, errors, limit: float, limit_err: float, n_max: float) -> dict | None:
    """The leading density correction: weighted least squares of y = y0 + c n.

    The data are the MD values at the densities n L^2 <= ``n_max`` and the encounter limit,
    taken as the point n = 0 with its own error bar (so the common error of the limit enters
    the fit once, not once per density).

    Returns
    -------
    dict or None
        ``slope`` c (per unit n L^2) and ``slope_err``, ``intercept`` y0 and
        ``intercept_err``, ``intercept_minus_limit`` (y0 - limit in error bars of that
        difference: the limit is one of the fitted points, Cov(y0, limit) = Var(y0), so
        Var(y0 - limit) = limit_err^2 - Var(y0)),
        ``chi2``, ``dof``, the ``densities`` used and ``n_max``. None with fewer than one MD
        density, or a zero error bar.
    """
    n = [0.0] + [float(d) for d, v, e in zip(densities, values, errors) if d <= n_max]
    y = [float(limit)] + [float(v) for d, v, e in zip(densities, values, errors) if d <= n_max]
    s = [float(limit_err)] + [float(e) for d, v, e in zip(densities, values, errors) if d <= n_max]
    if len(n) < 2 or not all(e > 0 and math.isfinite(e) for e in s):
        return None
    n, y, w = np.array(n), np.array(y), 1.0 / np.array(s) ** 2
    A = np.stack([np.ones_like(n), n], axis=1)
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    beta = cov @ (A.T @ (w * y))
    chi2 = float(np.sum(w * (y - A @ beta) ** 2))
    return {"slope": float(beta[1]), "slope_err": float(math.sqrt(cov[1, 1])), "intercept": float(beta[0]),
            "intercept_err": float(math.sqrt(cov[0, 0])), "chi2": chi2, "dof": len(n) - 2,
            "densities": [float(v) for v in n[1:]], "n_max": float(n_max),
            "intercept_minus_limit": float((beta[0] - limit) / math.sqrt(max(limit_err ** 2 - cov[0, 0], 1e-300)))}


# --- the encounter solver at a smaller collapse speed v_c ----------------------------------

def _encounter_small_vc(scene, seed, collisions=10**5, replicas=4, **_):
    """The encounter DSMC at v_c = :data:`scenes.SMALL_COLLAPSE_SPEED` (the encounter map's
    check of where the collapse regularisation matters); a method of its own, since the
    sweep's points carry no v_c option."""
    from needlebath import dsmc
    return dsmc.run(scene, int(collisions), replicas=int(replicas), seed=seed, workers=1, operator="encounter",
                    collapse_speed=scenes.SMALL_COLLAPSE_SPEED).to_dict()


register_method(scenes.SMALL_VC_METHOD, _encounter_small_vc)


# --- the run ------------------------------------------------------------------------------



def _warm_up(rungs, log):
    """Compile the numba kernels in this process before forking workers (they inherit them)."""
    import warnings
    out = {}
    with warnings.catch_warnings():  # tiny warm-up runs have tiny statistics: quiet here only
        warnings.simplefilter("ignore", RuntimeWarning)
        for method in rungs:
            t0 = time.perf_counter()
            try:
                if method == "dsmc":
                    from needlebath import dsmc
                    dsmc.run(Scene(0.5), 400, replicas=2, seed=0, workers=1)
                    dsmc.run(Scene(0.5), 400, replicas=2, seed=0, workers=1, histograms=True)
                    dsmc.run(Scene(0.5), 400, replicas=2, seed=0, workers=1, rate="frozen")
                    dsmc.relax(Scene(0.5), 1.0, 1.0, [0.0, 0.1], replicas=2, seed=0)
                elif method == "encounter":
                    from needlebath import dsmc
                    dsmc.run(Scene(0.5), 400, replicas=2, seed=0, workers=1, operator="encounter")
                    dsmc.relax(Scene(0.5), 1.0, 1.0, [0.0, 0.1], replicas=2, seed=0, operator="encounter")
                elif method == "md":
                    from needlebath import explicit_md
                    explicit_md.run(Scene(0.5, density=0.1), 100, replicas=2, seed=0, workers=1)
                    if hasattr(explicit_md, "relax"):
                        explicit_md.relax(Scene(0.5, density=0.1), 1.0, 1.0, [0.0, 0.1], replicas=2, seed=0)
                elif method == "theory":
                    from needlebath import theory
                    theory.solve(Scene(0.5))
            except Exception as exc:  # the real points will record the failure
                log(f"warm-up of {method} failed: {type(exc).__name__}: {exc}")
            out[method] = time.perf_counter() - t0
    return out


def _cost_guess(p) -> float:
    """Rough CPU seconds of a point (measured rates on a laptop), to start long points first."""
    o = dict(p.options)
    if p.method in ("dsmc", scenes.SMALL_VC_METHOD):
        if p.task != "steady":
            return o.get("replicas", 0) * 5e-4
        if rung(p) == "encounter":  # 1e5 (alpha = 0) to 1e6 (alpha = 0.9) encounters per second
            return o.get("collisions", 0) / 1e5 * (1.0 - 0.85 * p.scene.restitution)
        return o.get("collisions", 0) / 5e6
    if p.method == "md":
        # MD events per collision grow with the density; alpha = 0 tends to stall (~5 s)
        return o.get("collisions", 0) / 2e5 * (1 + 0.3 * p.scene.density) + (5.0 if p.scene.restitution == 0 else 0)
    return 1e-3


def run_validation(budget: scenes.Budget, out_dir, *, seed: int = 0, workers: int = 2,
                   scheduler: str | None = None, progress=None, log=lambda msg: None,
                   methods=("theory", "dsmc", "md"), resume: bool = True) -> dict:
    """Run every study at ``budget``, write results.json, report.html, report.md and PNGs.

    ``methods`` may leave out ``theory``, ``dsmc`` (both DSMC rungs) or ``md``. Returns
    the summary written to ``results.json``.
    """
    t_start = time.perf_counter()
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / ".write-test").write_text("")
        (out / ".write-test").unlink()
    except OSError as exc:
        raise InputError(f"cannot write to --out {out}: {exc.strerror or exc}") from None
    all_studies = scenes.studies(budget)
    status = {}
    for r in RUNGS:
        method = "dsmc" if r == "encounter" else r
        for task in ("steady", "relax"):
            if method not in methods:
                status[(r, task)] = (False, "excluded by the caller")
            elif r == "encounter":
                status[(r, task)] = available("dsmc", task)  # the encounter rung is the dsmc's operator
            else:
                status[(r, task)] = available(method, task)
    points, seen, missing = [], set(), []
    for st in all_studies:
        for p in st.points:
            ok, why = status.get((rung(p), p.task), (False, "unknown"))
            if not ok:
                missing.append({"study": st.name, "method": rung(p), "task": p.task,
                                "scene": p.scene.to_dict(), "reason": why})
                continue
            key = point_key(p)
            if key not in seen:
                seen.add(key)
                points.append(p)
    # long points first, so the pool is not left waiting on one at the end
    points.sort(key=lambda p: -_cost_guess(p))
    used = sorted({rung(p) for p in points})
    t0 = time.perf_counter()
    compile_seconds = _warm_up(used, log) if not scheduler else {}
    t_warm = time.perf_counter() - t0
    results_file = out / "points.jsonl"
    with output_lock(results_file, "validate --out"):  # re-entrant: the CLI may hold it already
        if not resume and results_file.exists():
            results_file.unlink()  # only once no other writer can be appending to it
        t0 = time.perf_counter()
        # points of another needlebath version are recomputed, never mixed into this report
        records = run_points(points, seed, workers=workers, scheduler=scheduler, results=results_file,
                             progress=progress, accept=lambda rec: rec.get("version") == VERSION)
        t_points = time.perf_counter() - t0
    by_key = {point_key(p): r for p, r in zip(points, records)}
    t0 = time.perf_counter()
    cpu_by_rung = {}
    for p, r in zip(points, records):
        cpu_by_rung[rung(p)] = cpu_by_rung.get(rung(p), 0.0) + float(r.get("cpu_seconds") or 0.0)
    cost = {"points": len(points), "points_seconds": t_points, "workers": workers, "scheduler": scheduler,
            "cpu_seconds": float(sum((r.get("cpu_seconds") or 0.0) for r in records)),
            "cpu_seconds_by_rung": cpu_by_rung}
    summary = analyse(all_studies, by_key, budget=budget, seed=seed, missing=missing, out_dir=out, cost=cost)
    t_report = time.perf_counter() - t0
    summary["timing"] = {"warm_up_seconds": t_warm, "compile_seconds_by_method": compile_seconds,
                         "points_seconds": t_points, "report_seconds": t_report,
                         "total_seconds": time.perf_counter() - t_start, "workers": workers,
                         "scheduler": scheduler, "points": len(points),
                         "cpu_seconds_of_points": cost["cpu_seconds"], "cpu_seconds_by_rung": cpu_by_rung}
    try:
        summary["timing"]["load_average"] = list(__import__("os").getloadavg())
    except OSError:  # pragma: no cover - not available on this platform
        pass
    (out / "results.json").write_text(json.dumps(jsonable(summary), indent=1, allow_nan=False) + "\n")
    return summary


# --- analysis -----------------------------------------------------------------------------

def _get(by_key, p):
    return by_key.get(point_key(p))


def _theory_curve(x, restitution, mass_ratio, inertia):
    try:
        from needlebath import theory
        g = theory.solve_grid(restitution=np.asarray(restitution, float), mass_ratio=np.asarray(mass_ratio, float),
                              inertia=np.asarray(inertia, float))
        return {"x": np.asarray(x, float), "gamma_T": np.asarray(g["gamma_T"], float),
                "gamma_R": np.asarray(g["gamma_R"], float)}
    except Exception:  # theory not available: the points alone are drawn
        return None


def _series(recs, xkey):
    s = {"x": [], "gamma_T": [], "gamma_T_err": [], "gamma_R": [], "gamma_R_err": []}
    for r in recs:
        if not _ok(r):
            continue
        s["x"].append(r["scene"][xkey])
        for q in ("gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err"):
            s[q].append(r.get(q) or 0.0)
    return s


def _pair_series(groups, keys, xkey, quantity):
    """Residual panel data: each neighbouring pair's difference in % of the lower rung."""
    out = {}
    for hi, lo, name in PAIRS:
        s = {"x": [], "rel": [], "rel_err": []}
        for k in keys:
            a, b = groups[k].get(hi), groups[k].get(lo)
            if _ok(a) and _ok(b) and b[quantity]:
                diff, err, dev, rel = compare(a, b, quantity)
                s["x"].append(groups[k]["scene"][xkey])
                s["rel"].append(100 * rel)
                s["rel_err"].append(100 * err / abs(b[quantity]))
        if s["x"]:
            out[f"{name}: {RUNG_LABEL[hi]} − {RUNG_LABEL[lo]}"] = s
    return out


def _ladder_figure(name, title, caption, theory_curve, groups, keys, xkey, xlabel, xlog):
    fig, axes = charts.new_figure(3, 1, height_ratios=(3, 1.4, 1.4), size=(6.8, 9.0))
    series = {}
    for r in ("dsmc", "encounter", "md"):
        s = _series([groups[k].get(r) for k in keys], xkey)
        if s["x"]:
            series[RUNG_LABEL[r]] = s
    if theory_curve is None:
        th = [groups[k].get("theory") for k in keys]
        theory_curve = {"x": [r["scene"][xkey] for r in th if _ok(r)], "gamma_T": [r["gamma_T"] for r in th if _ok(r)],
                        "gamma_R": [r["gamma_R"] for r in th if _ok(r)]}
    charts.temperatures(xkey, theory_curve, series, xlabel=xlabel, xlog=xlog, ax=axes[0, 0], title=title)
    for i, (q, qname) in enumerate(_Q):
        charts.ladder_residuals(_pair_series(groups, keys, xkey, q), quantity=q, xlabel=xlabel, xlog=xlog,
                                ax=axes[i + 1, 0], legend=i == 0)
    return Figure(f"{name}.png", charts.png_bytes(fig), caption)


VERDICT_HEADER = ["scene", "theory γT", "theory γR", "DSMC γT", "DSMC γR", "encounter γT", "encounter γR",
                  "MD γT", "MD γR", "DSMC − theory", "encounter − DSMC", "MD − encounter", "verdict"]
#: The same columns as shown in the report (the pairs named for the approximation they measure).
VERDICT_TITLES = VERDICT_HEADER[:9] + [PAIR_TITLE[n] for _, _, n in PAIRS] + ["verdict"]


def _verdict_rows(rows_in, density=False):
    rows = []
    for scene, recs in rows_in:
        text, _ = verdict(recs)
        rows.append([_scene_label(scene, density)] + [_fmt(recs.get(m), q) for m in RUNGS for q, _ in _Q]
                    + [pair_cell(recs.get(hi), recs.get(lo)) for hi, lo, _ in PAIRS] + [text])
    return rows


def _md_density(st, by_key):
    ns = sorted({p.scene.density for p in st.points if p.method == "md"})
    return ", ".join(f"{n:g}" for n in ns) or "-"


def _steady_study(st, by_key, kind):
    xkey = "restitution" if kind == "alpha" else "mass_ratio"
    groups = {}
    for p in st.points:
        sc = dataclasses.replace(p.scene, density=1.0)
        key = (sc.restitution, sc.mass_ratio, sc.inertia)
        groups.setdefault(key, {"scene": sc.to_dict()})[rung(p)] = _get(by_key, p)
    keys = sorted(groups, key=lambda k: k[0] if kind == "alpha" else k[1])
    if kind == "alpha":
        xs = np.linspace(0.0, 1.0, 101)
        curve = _theory_curve(xs, xs, np.ones_like(xs), np.full_like(xs, st.meta["inertia"]))
        xlabel, xlog = "normal restitution alpha (dimensionless)", False
    else:
        xs = np.geomspace(min(k[1] for k in keys), max(k[1] for k in keys), 81)
        curve = _theory_curve(xs, np.full_like(xs, 0.9), xs, np.full_like(xs, 1 / 12))
        xlabel, xlog = "mass ratio m/M (dimensionless)", True
    caption = (f"{st.title}. Top: line, theory; markers, contact DSMC (circles), encounter DSMC (diamonds) and MD at "
               f"n L^2 = {_md_density(st, by_key)} (triangles); filled gamma_T, open gamma_R. Lower panels: each rung "
               f"minus the rung before, in % with one combined error bar. Each difference measures one approximation: "
               f"DSMC − theory the Gaussian ansatz, encounter − contact DSMC the single-contact collision "
               f"(recollisions, chatter, sliding with the same point), MD − encounter the finite density.")
    fig = _ladder_figure(st.name, st.title, caption, curve, groups, keys, xkey, xlabel, xlog)
    rows = [(groups[k]["scene"], {m: groups[k].get(m) for m in RUNGS}) for k in keys]
    return fig, rows


def _hist_study(st, by_key):
    figs, table = [], []
    theo = {p.scene.restitution: _get(by_key, p) for p in st.points if p.method == "theory"}
    for var, xlabel, q, fig_no in (("v_normal", "normal velocity v·u_perp / sqrt(T/M)", "gamma_T", 5),
                                   ("omega", "angular velocity omega / sqrt(T/I)", "gamma_R", 6)):
        curves = []
        for p in st.points:
            if p.method != "dsmc":
                continue
            r = _get(by_key, p)
            if not _ok(r) or not r.get("histograms") or var not in r["histograms"]:
                continue
            h = dict(r["histograms"][var])
            t = theo.get(p.scene.restitution)
            var_theory = t[q] if _ok(t) else None
            if var == "omega":
                h = _omega_in_reduced_units(h, p.scene, var_theory)
            curves.append({"label": f"alpha={p.scene.restitution:g}", "edges": h["edges"], "density": h["density"],
                           "error": h["error"], "variance": var_theory})
            mv, kv = h.get("variance") or {}, h.get("excess_kurtosis") or {}
            table.append([f"alpha={p.scene.restitution:g}", var,
                          f"{mv.get('value', float('nan')):.4f} ± {mv.get('error', float('nan')):.4f}",
                          "-" if var_theory is None else f"{var_theory:.4f}",
                          f"{kv.get('value', float('nan')):+.4f} ± {kv.get('error', float('nan')):.4f}"])
        if curves:
            ax = charts.histogram(curves, xlabel=xlabel)
            ax.set_title(f"Fig. {fig_no}: distribution of {var} (DSMC, M = m, I = 1/12)", fontsize=10)
            figs.append(Figure(f"fig{fig_no}.png", charts.png_bytes(ax),
                               f"Fig. {fig_no}: DSMC {var} distribution (solid, log scale) against the Gaussian at the "
                               f"theory's temperature (dashed); look at the tails, where a Gaussian parabola and the "
                               f"data part."))
    return figs, Table(["alpha", "variable", "measured variance (units T/M or T/I)", "theory (gamma)",
                        "excess kurtosis (0 for a Gaussian)"], table,
                       "Variance and excess kurtosis of the measured distributions")


def _omega_in_reduced_units(h, scene, gamma_R):
    """Express an omega histogram in units of sqrt(T/I), so that its variance is gamma_R.

    Histograms record omega itself (``needlebath.result.Histogram``: variance gamma_R T/I).
    """
    scale = math.sqrt(scene.inertia / scene.temperature)  # omega -> omega sqrt(I/T)
    out = dict(h)
    out["edges"] = [e * scale for e in h["edges"]]
    out["density"] = [d / scale for d in h["density"]]
    out["error"] = [e / scale for e in h["error"]]
    v = h.get("variance") or {}
    if v.get("value") is not None:
        out["variance"] = {"value": v["value"] * scale ** 2, "error": (v.get("error") or 0.0) * scale ** 2}
    return out


def _pm(v, e, fmt=".4f"):
    if v is None or not math.isfinite(v):
        return "-"
    return f"{v:{fmt}} ± {e:{fmt}}" if e else f"{v:{fmt}}"


def _first(st, by_key, r, **scene):
    for p in st.points:
        if rung(p) == r and all(getattr(p.scene, k) == v for k, v in scene.items()):
            return _get(by_key, p)
    return None


def _density_study(st, by_key):
    """Dilute-limit breakdown: MD(n) against the encounter limit, the density slope, n at 1 %."""
    configs, n_max = st.meta["configs"], st.meta["fit_max_density"]
    rows, slopes, diag_rows, diag_curves = [], [], [], []
    fig, axes = charts.new_figure(len(configs), 2, size=(12.5, 3.6 * len(configs)))
    for i, (a, m, ns) in enumerate(configs):
        t = _first(st, by_key, "theory", restitution=a, mass_ratio=m)
        d = _first(st, by_key, "dsmc", restitution=a, mass_ratio=m)
        e = _first(st, by_key, "encounter", restitution=a, mass_ratio=m)
        mds = sorted([(p.scene.density, _get(by_key, p)) for p in st.points
                      if rung(p) == "md" and p.scene.restitution == a and p.scene.mass_ratio == m],
                     key=lambda x: x[0])
        label = f"alpha={a:g}, m/M={m:g}"
        for n, r in mds:
            scene = dict(Scene(restitution=a, mass_ratio=m, inertia=1 / 12, density=n).to_dict())
            rows.append((scene, {"theory": t, "dsmc": d, "encounter": e, "md": r}))
        good = [(n, r) for n, r in mds if _ok(r)]
        overlap = _diag(e, "overlap_density") if _ok(e) else None
        for j, (q, qname) in enumerate(_Q):
            fit = None
            if _ok(e):
                fit = density_slope([n for n, _ in good], [r[q] for _, r in good],
                                    [r.get(f"{q}_err") or 0.0 for _, r in good], e[q], e.get(f"{q}_err") or 0.0, n_max)
            entry = {"restitution": a, "mass_ratio": m, "inertia": 1 / 12, "quantity": q, "fit": fit,
                     "limit": e[q] if _ok(e) else None, "limit_err": (e.get(f"{q}_err") or 0.0) if _ok(e) else None,
                     "overlap_density": overlap, "n_one_percent": None, "n_one_percent_err": None,
                     "first_density_beyond_one_percent": None}
            if fit is not None and e[q]:
                entry["relative_slope"] = fit["slope"] / e[q]
                entry["relative_slope_err"] = fit["slope_err"] / abs(e[q])
                if abs(fit["slope"]) > K_AGREE * fit["slope_err"]:
                    n1 = ONE_PERCENT * abs(e[q]) / abs(fit["slope"])
                    entry["n_one_percent"], entry["n_one_percent_err"] = n1, n1 * fit["slope_err"] / abs(fit["slope"])
            if _ok(e):
                for n, r in good:
                    diff, err, dev, rel = compare(r, e, q)
                    if abs(rel) > ONE_PERCENT and abs(diff) - ONE_PERCENT * abs(e[q]) > K_AGREE * err:
                        entry["first_density_beyond_one_percent"] = n
                        break
            slopes.append(entry)
            charts.density_breakdown(
                {"density": [n for n, _ in good], "value": [r[q] for _, r in good],
                 "err": [r.get(f"{q}_err") or 0.0 for _, r in good]}, quantity=q,
                encounter=(e[q], e.get(f"{q}_err") or 0.0) if _ok(e) else None,
                contact=(d[q], d.get(f"{q}_err") or 0.0) if _ok(d) else None,
                theory=t[q] if _ok(t) else None, overlap_density=overlap, fit=fit, ax=axes[i, j],
                title=f"{label}, I = 1/12: {q}", legend=False)
        diag_curves.append({"label": label, "density": [n for n, _ in good],
                            "recollision_fraction": [_diag(r, "recollision_fraction") for _, r in good],
                            "contact_time_fraction": [_diag(r, "contact_time_fraction") for _, r in good],
                            "limit_recollision_fraction": _diag(e, "recollision_fraction") if _ok(e) else None})
        if _ok(e):
            diag_rows.append([label, "→ 0 (encounter DSMC)", _num(_diag(e, "recollision_fraction")),
                              _num(_diag(e, "hops_per_collision")), "-", _num(_diag(e, "contacts_per_encounter")),
                              _num(_diag(e, "miss_fraction")), _num(_diag(e, "encounter_time")), _num(overlap),
                              _num(_diag(e, "capped_encounters"))])
        for n, r in good:
            diag_rows.append([label, f"{n:g} (MD)", _num(_diag(r, "recollision_fraction")),
                              _num(_diag(r, "hops_per_collision")), _num(_diag(r, "contact_time_fraction")),
                              "-", "-", "-", "-", "-"])
    handles = {}
    for ax in axes.flat:  # one legend for the figure: every item any panel drew
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.legend(list(handles.values()), list(handles), loc="outside lower center", ncol=4, fontsize=8)
    figs = [Figure("density_breakdown.png", charts.png_bytes(fig),
                   "MD (triangles) against its dilute limit, the encounter DSMC (green band, one error bar; dotted: "
                   "±1 %), and the paper's equation, the contact DSMC (hatched blue band), with the theory dashed. "
                   "Dash-dotted: the fitted leading density correction; dotted purple: the encounter solver's overlap "
                   "density. The MD's departure from the green band is the density effect; the gap between the green "
                   "and blue bands is the recollision effect, present at every density.")]
    ax = charts.contact_diagnostics(diag_curves)
    ax.set_title("Recollisions: MD against n L^2 (solid) and the encounter limit (dashed)", fontsize=9)
    figs.append(Figure("density_diagnostics.png", charts.png_bytes(ax),
                       "MD recollision fraction (solid) and time in sustained contact (dotted) against n L^2; dashed: "
                       "the encounter DSMC's recollision fraction (same definition), which the MD should reach as "
                       "n L^2 -> 0."))
    slope_rows = []
    for s in slopes:
        f = s["fit"]
        lab = f"alpha={s['restitution']:g}, m/M={s['mass_ratio']:g}"
        if f is None:
            slope_rows.append([lab, s["quantity"], _pm(s["limit"], s["limit_err"])] + ["-"] * 7 + [_num(s["overlap_density"])])
            continue
        n1 = (f"{s['n_one_percent']:.3g} ± {s['n_one_percent_err']:.2g}" if s["n_one_percent"] is not None
              else f"not resolved (|slope| ≤ {K_AGREE:g}σ)")
        first = s["first_density_beyond_one_percent"]
        slope_rows.append([lab, s["quantity"], _pm(s["limit"], s["limit_err"]),
                           ", ".join(f"{n:g}" for n in f["densities"]),
                           f"{f['slope']:+.4f} ± {f['slope_err']:.4f}",
                           f"{100 * s['relative_slope']:+.2f} ± {100 * s['relative_slope_err']:.2f}",
                           f"{f['intercept_minus_limit']:+.1f}σ", f"{f['chi2']:.1f}/{f['dof']}", n1,
                           "none measured" if first is None else f"{first:g}", _num(s["overlap_density"])])
    tables = [Table(["needle (I = 1/12)", "quantity", "dilute limit (encounter DSMC)", "MD densities in the fit",
                     "slope d(MD)/d(n L²)", "relative slope (% per unit n L²)", "intercept − limit", "χ²/dof",
                     "n L² where MD departs 1 % (from the slope)",
                     f"first measured n L² beyond 1 % (by > {K_AGREE:g}σ)", "overlap density (encounter)"],
                    slope_rows,
                    f"The leading density correction: weighted least squares of a line y0 + c n through the MD at "
                    f"n L² ≤ {n_max:g} and the encounter limit as the point n = 0 (its error counted once); "
                    f"'intercept − limit' tests that the MD extrapolates to the encounter limit"),
              Table(["needle", "n L²", "recollision fraction", "hops per collision", "contact time fraction",
                     "contacts per encounter", "miss fraction", "encounter time", "overlap density",
                     "capped encounters"], diag_rows,
                    "Contact diagnostics: the MD at each density and the encounter DSMC (n L² → 0)")]
    return figs, rows, tables, slopes


def _diag(rec, key):
    if not rec:
        return None
    for where in (rec, rec.get("diagnostics") or {}):
        v = where.get(key)
        if isinstance(v, dict):
            v = v.get("value")
        if v is not None:
            return v
    return None


def _relax_study(st, by_key):
    curves, notes = {}, []
    for p in st.points:
        r = _get(by_key, p)
        if r is None or r.get("status") != "ok":
            if r is not None:
                notes.append(f"{RUNG_LABEL[rung(p)]} relaxation failed: {r.get('message')}")
            continue
        label = "theory" if p.method == "theory" else f"{RUNG_LABEL[rung(p)]} (n L^2 = {p.scene.density:g})"
        curves[label] = {k: r.get(k) for k in ("times", "gamma_T", "gamma_R", "gamma_T_err", "gamma_R_err")}
        # plot against n t, the Boltzmann equation's own clock
        curves[label]["times"] = [t * p.scene.density for t in r["times"]]
        if label == "theory":
            curves[label]["gamma_T_err"] = curves[label]["gamma_R_err"] = None
    if not curves:
        return [], notes, []
    ax = charts.relaxation(curves)
    ax.set_title(st.title, fontsize=10)
    rows = []
    pairs = [(label, "theory") for label in curves if label != "theory"]
    for hi, lo in (("MD", "encounter DSMC"), ("encounter DSMC", "contact DSMC")):
        for a in curves:
            for b in curves:
                if a.startswith(hi + " (") and b.startswith(lo + " (") and a.split(" (")[1] == b.split(" (")[1]:
                    pairs.append((a, b))
    for a, b in pairs:
        if a not in curves or b not in curves or curves[a].get("gamma_T_err") is None:
            continue
        ca, cb = curves[a], curves[b]
        if len(ca["gamma_T"]) != len(cb["gamma_T"]):
            continue
        for q in ("gamma_T", "gamma_R"):
            ea = np.asarray(ca[f"{q}_err"], float)
            eb = np.zeros_like(ea) if cb.get(f"{q}_err") is None else np.asarray(cb[f"{q}_err"], float)
            err = np.hypot(ea, eb)
            diff = np.asarray(ca[q], float) - np.asarray(cb[q], float)
            finite = np.isfinite(diff) & (err > 0)
            dev = diff[finite] / err[finite]
            worst = float(np.max(np.abs(dev))) if finite.any() else math.nan
            frac = float(np.mean(np.abs(dev) <= K_AGREE)) if finite.any() else math.nan
            rows.append([a, b, q, f"{worst:.1f}", f"{100 * frac:.0f}%", f"{float(np.nanmax(np.abs(diff))):.4f}"])
    fig = Figure("relaxation.png", charts.png_bytes(ax),
                 "Relaxation of gamma_T (solid/filled) and gamma_R (dashed/open) from a hot, non-rotating start, "
                 "against n t; look at whether each ensemble follows the rung below it at all times, not only at the "
                 "end. The theory's ODEs assume an isotropic needle velocity (orientation averaged out, eq 9), true "
                 "when the needle turns many times between collisions (low n L^2); the contact DSMC at n L^2 = 1 "
                 "shows what that assumption costs. The encounter DSMC is the MD's dilute limit on the MD's clock.")
    table = Table(["ensemble", "against", "quantity", "worst |dev| (combined error bars)", f"times within k={K_AGREE:g}",
                   "worst |difference|"], rows,
                  "Relaxation curves against the theory and against the rung below them, on the same n t grid")
    return [fig], notes, [table]


FROZEN = "frozen"


def _frozen_study(st, by_key):
    t = next((_get(by_key, p) for p in st.points if p.method == "theory"), None)
    series, rows = {}, []
    for rate, label in (("exact", "dsmc"), (FROZEN, "dsmc frozen")):
        s = {"density": [], "dev_T": [], "err_T": [], "dev_R": [], "err_R": []}
        for p in st.points:
            if p.method != "dsmc" or dict(p.options).get("rate") != rate:
                continue
            r = _get(by_key, p)
            if not (_ok(r) and _ok(t)):
                continue
            s["density"].append(p.scene.density)
            for q, d, e in (("gamma_T", "dev_T", "err_T"), ("gamma_R", "dev_R", "err_R")):
                s[d].append(100 * (r[q] - t[q]) / t[q])
                s[e].append(100 * (r.get(f"{q}_err") or 0.0) / t[q])
        if s["density"]:
            series[label] = s
    by_n = {}
    for p in st.points:
        if p.method == "dsmc":
            by_n.setdefault(p.scene.density, {})[dict(p.options).get("rate")] = _get(by_key, p)
    for n in sorted(by_n):
        e, f = by_n[n].get("exact"), by_n[n].get(FROZEN)
        if _ok(e) and _ok(f):
            row = [f"{n:g}"]
            for q in ("gamma_T", "gamma_R"):
                diff, err, dev, rel = compare(f, e, q)
                row += [f"{100 * rel:+.2f}% ({dev:+.1f}σ)"]
            row.append("agree" if all(abs(compare(f, e, q)[2]) <= K_AGREE for q in ("gamma_T", "gamma_R"))
                       else "differ")
            rows.append(row)
    figs = []
    if series:
        ax = charts.frozen_rate(series)
        ax.set_title(st.title + " (alpha = 0.5, M = m)", fontsize=9)
        figs.append(Figure("frozen_rate.png", charts.png_bytes(ax),
                           "Deviation from the theory of the exact (thinning) DSMC and of the paper's frozen-rate "
                           "variant; the exact one must not depend on n L^2, look at how far the frozen one drifts."))
    return figs, Table(["n L^2", "frozen - exact γT", "frozen - exact γR", f"within k={K_AGREE:g}"], rows,
                       "Frozen-rate DSMC against exact DSMC at the same density (combined error bars)")


def _work_precision_study(st, by_key):
    ref_p = next(p for p in st.points if p.method == "dsmc" and dict(p.options)["collisions"] == st.meta["reference_collisions"])
    ref = _get(by_key, ref_p)
    if not _ok(ref):
        return [], None, [], ["the high-precision DSMC reference is missing: no work-precision chart"]
    levels = {}  # (variant, collisions) -> records of the independent repeats
    for p in st.points:
        if p is ref_p:
            continue
        r = _get(by_key, p)
        if not _ok(r):
            continue
        label = "theory" if p.method == "theory" else ("md" if p.method == "md" else
                                                        ("dsmc" if dict(p.options).get("rate") == "exact" else "dsmc frozen"))
        levels.setdefault((label, dict(p.options).get("collisions", 0)), []).append(r)
    agg = {}
    for (label, coll), recs in sorted(levels.items(), key=lambda kv: (kv[0][0], kv[0][1])):
        entry = {"variant": label, "collisions": coll or None, "repeats": len(recs),
                 "cpu_seconds": float(np.mean([r.get("cpu_seconds") or r.get("wall_seconds") or 0.0 for r in recs]))}
        for q in ("gamma_T", "gamma_R"):
            d = np.array([r[q] - ref[q] for r in recs])
            e = np.array([r.get(f"{q}_err") or 0.0 for r in recs])
            mean_err = math.hypot(float(np.sqrt(np.mean(e ** 2)) / math.sqrt(len(recs))), ref.get(f"{q}_err") or 0.0)
            entry[q] = {"rms_error": float(np.sqrt(np.mean(d ** 2))), "error_bar": float(np.mean(e)),
                        "bias": float(np.mean(d)), "bias_err": mean_err,
                        "bias_sigma": float(np.mean(d) / mean_err) if mean_err > 0 else math.inf}
        agg.setdefault(label, []).append(entry)
    figs, text, rows, numbers = [], [], [], []
    fig, axes = charts.new_figure(1, 2, size=(12.5, 5.6))
    for j, q in enumerate(("gamma_T", "gamma_R")):
        series = {label: {"cpu": [max(e["cpu_seconds"], 1e-6) for e in es],
                          "abs_error": [e[q]["rms_error"] for e in es],
                          "error_bar": [e[q]["error_bar"] for e in es]} for label, es in agg.items()}
        ax = charts.work_precision(series, quantity=q, ax=axes[0, j])
        ax.axhline(ref.get(f"{q}_err") or 0.0, color="tab:green", lw=1, ls="-.",
                   label=f"reference error bar ({ref['collisions']:.0e} collisions)")
        ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
        ax.set_title(f"{q}: speed against accuracy (alpha=0.5, M=m)", fontsize=10)
    for label, es in agg.items():
        for e in es:
            cells = [label, f"{e['collisions']:.0e}" if e["collisions"] else "-", str(e["repeats"]),
                     f"{e['cpu_seconds']:.3g}"]
            for q in ("gamma_T", "gamma_R"):
                g = e[q]
                cells += [f"{g['rms_error']:.2e}", f"{g['error_bar']:.1e}",
                          f"{g['bias']:+.2e} ± {g['bias_err']:.1e} ({g['bias_sigma']:+.1f}σ)"]
            rows.append(cells)
            numbers.append(e)
        cpu = np.array([e["cpu_seconds"] for e in es])
        bars = np.array([math.hypot(e["gamma_T"]["error_bar"], e["gamma_R"]["error_bar"]) for e in es])
        good = (cpu > 0) & (bars > 0)
        slope = ""
        if good.sum() >= 2:
            fit = float(np.polyfit(np.log(cpu[good]), np.log(bars[good]), 1)[0])
            slope = f"; its error bar falls as CPU^{fit:.2f}"
            for e in es:
                e["error_bar_slope"] = fit
        last = es[-1]
        bias = ", ".join(f"{name} {last[q]['bias']:+.2e} ± {last[q]['bias_err']:.1e} ({last[q]['bias_sigma']:+.1f}σ)"
                         for q, name in (("gamma_T", "γT"), ("gamma_R", "γR")))
        where = "theory" if label == "theory" else f"{label} at {last['collisions']:.0e} collisions"
        text.append(f"{where} ({last['cpu_seconds']:.3g} CPU s per run): bias {bias}{slope}.")
    figs.append(Figure("work_precision.png", charts.png_bytes(fig),
                       "RMS |error| over independent runs against CPU seconds, measured against a high-precision exact "
                       "DSMC; statistical errors fall along the grey 1/sqrt(cost) slope, a curve that flattens has hit "
                       "its bias floor (the theory is a single point: its bias)."))
    table = Table(["variant", "collisions", "runs", "CPU s per run", "RMS |ΔγT|", "γT error bar", "mean ΔγT (bias)",
                   "RMS |ΔγR|", "γR error bar", "mean ΔγR (bias)"], rows,
                  f"Against the reference DSMC, {ref['collisions']:.0e} collisions: γT = {ref['gamma_T']:.5f} ± "
                  f"{ref['gamma_T_err']:.5f}, γR = {ref['gamma_R']:.5f} ± {ref['gamma_R_err']:.5f}; the bias is the mean "
                  f"difference over the runs, its σ combines their error bars and the reference's")
    return figs, table, numbers, ["Bias floors and convergence: " + " ".join(text)]


def _wp_dilute_study(st, by_key):
    """Every rung's error against a high-precision encounter limit, in a dilute bath."""
    ref_n = st.meta["reference_collisions"]
    ref_p = next(p for p in st.points if rung(p) == "encounter" and p.opts.get("collisions") == ref_n)
    ref = _get(by_key, ref_p)
    if not _ok(ref):
        return [], None, {}, ["the high-precision encounter reference is missing: no chart against the dilute limit"]
    levels = {}  # (rung, collisions) -> records of the independent repeats
    for p in st.points:
        if p is ref_p:
            continue
        r = _get(by_key, p)
        if _ok(r):
            levels.setdefault((rung(p), p.opts.get("collisions", 0)), []).append(r)
    order = {r: i for i, r in enumerate(RUNGS)}
    agg = {}
    for (r, coll), recs in sorted(levels.items(), key=lambda kv: (order[kv[0][0]], kv[0][1])):
        entry = {"rung": r, "collisions": coll or None, "repeats": len(recs),
                 "cpu_seconds": float(np.mean([x.get("cpu_seconds") or x.get("wall_seconds") or 0.0 for x in recs]))}
        for q, _ in _Q:
            d = np.array([x[q] - ref[q] for x in recs]) / ref[q]
            e = np.array([x.get(f"{q}_err") or 0.0 for x in recs]) / ref[q]
            bias_err = math.hypot(float(np.sqrt(np.mean(e ** 2)) / math.sqrt(len(recs))),
                                  (ref.get(f"{q}_err") or 0.0) / ref[q])
            entry[q] = {"rms_rel_error": float(np.sqrt(np.mean(d ** 2))), "rel_error_bar": float(np.mean(e)),
                        "rel_bias": float(np.mean(d)), "rel_bias_err": bias_err}
        entry["worst_rms_rel_error"] = max(entry[q]["rms_rel_error"] for q, _ in _Q)
        agg.setdefault(r, []).append(entry)
    winners = {}
    for target in (0.01, 0.001):
        best = None
        for r, es in agg.items():
            for e in es:
                if e["worst_rms_rel_error"] <= target and (best is None or e["cpu_seconds"] < best["cpu_seconds"]):
                    best = e
        winners[target] = best
    fig, axes = charts.new_figure(1, 2, size=(13, 5.8))
    for j, (q, qname) in enumerate(_Q):
        series = {RUNG_LABEL[r] + (f" (n L^2 = {st.meta['density']:g})" if r == "md" else ""):
                  {"cpu": [max(e["cpu_seconds"], 1e-6) for e in es],
                   "abs_error": [100 * e[q]["rms_rel_error"] for e in es],
                   "error_bar": [100 * e[q]["rel_error_bar"] for e in es]} for r, es in agg.items()}
        ax = charts.work_precision(series, quantity=q, ax=axes[0, j], targets=(1.0, 0.1), unit="%")
        ax.axhline(100 * (ref.get(f"{q}_err") or 0.0) / ref[q], color="tab:green", lw=1, ls="-.",
                   label=f"reference error bar ({ref_n:.0e} encounters)")
        for target, w in winners.items():
            if w is not None:
                ax.annotate(f"{100 * target:g} %: {RUNG_LABEL[w['rung']]}", (max(w["cpu_seconds"], 1e-6),
                            100 * w[q]["rms_rel_error"]), xytext=(8, -12 if target < 0.01 else 8),
                            textcoords="offset points", fontsize=7, color="tab:purple",
                            arrowprops=dict(arrowstyle="->", color="tab:purple", lw=0.6))
        ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
        ax.set_title(f"{q}: error against the encounter limit (n L^2 = {st.meta['density']:g}, "
                     f"alpha = {st.meta['restitution']:g}, M = m)",
                     fontsize=9)
    rows, text = [], []
    for r, es in agg.items():
        for e in es:
            cells = [RUNG_LABEL[r], f"{e['collisions']:.0e}" if e["collisions"] else "-", str(e["repeats"]),
                     f"{e['cpu_seconds']:.3g}"]
            for q, _ in _Q:
                g = e[q]
                cells += [f"{100 * g['rms_rel_error']:.3f}", f"{100 * g['rel_error_bar']:.3f}",
                          f"{100 * g['rel_bias']:+.3f} ± {100 * g['rel_bias_err']:.3f}"]
            rows.append(cells)
        last = es[-1]
        floor = ", ".join(f"{name} {100 * last[q]['rel_bias']:+.2f} ± {100 * last[q]['rel_bias_err']:.2f} %"
                          for q, name in _Q)
        text.append(f"{RUNG_LABEL[r]} ({last['cpu_seconds']:.3g} CPU s per run): mean error {floor}.")
    extrapolated = {}
    for target in winners:
        best = None
        for r, es in agg.items():
            last = es[-1]
            bar = max(last[q]["rel_error_bar"] for q, _ in _Q)
            floor = max(abs(last[q]["rel_bias"]) - 2 * last[q]["rel_bias_err"] for q, _ in _Q)
            if bar > 0 and floor < target:  # no bias floor above the target at 2 error bars
                cpu = last["cpu_seconds"] * (bar / target) ** 2
                if best is None or cpu < best[1]:
                    best = (r, cpu)
        extrapolated[target] = best
    for target, w in winners.items():
        x = extrapolated[target]
        guess = ("" if x is None else f" Extrapolated from the largest runs' error bars (∝ CPU^-1/2, no bias floor "
                 f"above {100 * target:g} % at 2 error bars): {RUNG_LABEL[x[0]]}, about {x[1]:.2g} CPU s per run.")
        text.append(f"Reaches {100 * target:g} % (RMS over runs, γT and γR) for the least CPU: "
                    + (f"no method at this budget.{guess}" if w is None else
                       f"{RUNG_LABEL[w['rung']]}" + (f" at {w['collisions']:.0e} collisions" if w["collisions"] else "")
                       + f", {w['cpu_seconds']:.3g} CPU s per run."))
    figs = [Figure("work_precision_dilute.png", charts.png_bytes(fig),
                   "RMS relative error over independent runs against CPU seconds, measured against a high-precision "
                   "encounter DSMC (the exact dilute limit, the truth the MD approaches as n L^2 -> 0). The theory "
                   "(one point) and the contact DSMC flatten at their floors, the Gaussian ansatz plus the single-contact "
                   "collision; the encounter DSMC falls along 1/sqrt(CPU); the MD converges to the limit plus its "
                   "density correction. Purple: which method reaches 1 % and 0.1 % for the least CPU.")]
    table = Table(["method", "collisions", "runs", "CPU s per run", "RMS |ΔγT| (%)", "γT error bar (%)",
                   "mean ΔγT (%)", "RMS |ΔγR| (%)", "γR error bar (%)", "mean ΔγR (%)"], rows,
                  f"Against the encounter limit, {ref_n:.0e} encounters: γT = {ref['gamma_T']:.5f} ± "
                  f"{ref.get('gamma_T_err') or 0:.5f}, γR = {ref['gamma_R']:.5f} ± {ref.get('gamma_R_err') or 0:.5f}; "
                  f"errors relative to it, the mean's error combines the runs' and the reference's")
    numbers = {"reference": {q: ref[q] for q in ("gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err")},
               "levels": [e for es in agg.values() for e in es],
               "least_cpu": {f"{100 * t:g}%": (None if w is None else {"rung": w["rung"], "collisions": w["collisions"],
                                                                       "cpu_seconds": w["cpu_seconds"]})
                             for t, w in winners.items()},
               "extrapolated_cpu_seconds": {f"{100 * t:g}%": (None if x is None else {"rung": x[0], "cpu_seconds": x[1]})
                                            for t, x in extrapolated.items()}}
    return figs, table, numbers, text


def _classify(rec, ref, method, k=K_AGREE):
    """(category, note): the note gives the worst departure in % and in error bars."""
    if rec is None:
        return "missing", ""
    if not _ok(rec):
        cat = rec.get("failure") or "error"
        return cat, ("killed" if "time limit" in (rec.get("message") or "") else cat)
    note = ""
    if _ok(ref):
        cmp = [compare(rec, ref, q) for q, _ in _Q]
        worst = max(cmp, key=lambda c: abs(c[2]))
        note = f"{100 * worst[3]:+.1f}%\n{abs(worst[2]):.1f}σ"
        if abs(worst[2]) > k:
            return "biased", note
    rel = max((rec.get(f"{q}_err") or 0.0) / abs(rec[q]) for q in ("gamma_T", "gamma_R") if rec[q])
    if rel > SLOW_TARGET[method]:
        return "slow", note
    return "converges", note


_REF_NAME = {"theory": "the exact contact DSMC", "dsmc": "the Gaussian theory",
             "md": "its dilute limit, the encounter DSMC"}


def _map_study(st, by_key):
    method, axis = st.meta["method"], st.meta["axis"]
    alphas, values = st.meta["alphas"], st.meta["values"]
    cats = [["missing"] * len(values) for _ in alphas]
    notes = [[""] * len(values) for _ in alphas]
    pts = list(st.points)
    # scenes.studies lays the map out as (point, its reference) pairs, alpha-major
    for i in range(len(alphas)):
        for j in range(len(values)):
            idx = 2 * (i * len(values) + j)
            cats[i][j], notes[i][j] = _classify(_get(by_key, pts[idx]), _get(by_key, pts[idx + 1]), method)
    xlabel = "mass ratio m/M" if axis == "mass_ratio" else "bath density n L^2"
    ax = charts.stability_map(cats, values, alphas, xlabel=xlabel, notes=notes)
    ref_name = _REF_NAME[method]
    ax.set_title(f"{method}: stability over (alpha, {xlabel}); reference: {ref_name}", fontsize=9)
    slow = (f"; slow = relative error bar above {SLOW_TARGET[method]:.0%} at this budget"
            if math.isfinite(SLOW_TARGET[method]) else "; the theory is never slow")
    caption = (f"Stability map of {method}; each cell gives the worst departure from {ref_name} in % and in "
               f"combined error bars (biased beyond k = {K_AGREE:g}){slow}"
               + (f" or not finished within {st.meta['time_limit']:g} s. " if st.meta.get("time_limit") else ". ")
               + {"dsmc": "For the DSMC a yellow cell is the Gaussian ansatz's error, the DSMC being exact for the "
                          "paper's equation.",
                  "md": "The MD is measured against its own dilute limit: green where it converges to it; a yellow "
                        "cell is the finite density's effect beyond the error bars (the MD − encounter rung), not an "
                        "error of the MD.",
                  }.get(method, "Look for the region where it stops being green."))
    return Figure(f"{st.name}.png", charts.png_bytes(ax), caption), cats


def _validity_study(st, by_key):
    """|contact − encounter| over a scene plane: where the paper's equation is its own dilute limit."""
    axis, alphas, values = st.meta["axis"], st.meta["alphas"], st.meta["values"]
    pts = list(st.points)
    worst = np.full((len(alphas), len(values)), np.nan)
    within = np.zeros((len(alphas), len(values)), dtype=bool)
    notes = [[""] * len(values) for _ in alphas]
    rows, cells = [], []
    for i, a in enumerate(alphas):
        for j, v in enumerate(values):
            idx = 2 * (i * len(values) + j)
            c, e = _get(by_key, pts[idx]), _get(by_key, pts[idx + 1])
            if not (_ok(c) and _ok(e)):
                notes[i][j] = "missing" if c is None or e is None else "failed"
                continue
            cmp = {q: compare(c, e, q) for q, _ in _Q}
            w = max(cmp.values(), key=lambda x: abs(x[3]))
            worst[i, j] = 100 * abs(w[3])
            rel_err = max(x[1] / abs(e[q]) for q, x in cmp.items())
            resolved = rel_err <= ONE_PERCENT
            within[i, j] = resolved and all(abs(x[3]) <= ONE_PERCENT for x in cmp.values())
            qn = "γT" if w is cmp["gamma_T"] else "γR"
            notes[i][j] = f"{qn} {100 * w[3]:+.2g}%\n{abs(w[2]):.1f}σ" + ("" if resolved else "\n(err > 1 %)")
            cell = {"restitution": a, axis: v, "within_one_percent": bool(within[i, j]), "resolved": resolved,
                    "recollision_fraction": _diag(e, "recollision_fraction")}
            for q, _ in _Q:
                cell[q] = {"contact": c[q], "encounter": e[q], "rel": cmp[q][3],
                           "rel_err": cmp[q][1] / abs(e[q]) if e[q] else math.nan, "sigma": cmp[q][2]}
            cells.append(cell)
            rows.append([f"{a:g}", f"{v:.4g}"] + [f"{100 * cmp[q][3]:+.2f} ± {100 * cmp[q][1] / abs(e[q]):.2f}% "
                                                    f"({cmp[q][2]:+.1f}σ)" for q, _ in _Q]
                        + [_num(_diag(e, "recollision_fraction")),
                           "yes" if within[i, j] else ("no" if resolved else "unresolved (error > 1 %)")])
    name = "m/M" if axis == "mass_ratio" else "I/(M L^2)"
    ax = charts.value_map(worst, values, alphas, xlabel=f"{'mass ratio m/M' if axis == 'mass_ratio' else 'inertia I/(M L^2)'}",
                          cbar_label="|contact − encounter| / encounter, worst of γT, γR (%)", notes=notes,
                          mark=within, mark_label="within 1 % (γT and γR)", vmin=0.05)
    ax.set_title(f"Where the paper's equation holds in the dilute limit, over (alpha, {name})", fontsize=9)
    headline = _validity_headline(alphas, values, within, worst, name)
    fig = Figure(f"{st.name}.png", charts.png_bytes(ax),
                 f"Contact DSMC (the paper's equation) against encounter DSMC (its exact dilute limit) over (alpha, "
                 f"{name}); each cell: the worse of γT and γR in % and in combined error bars; outlined: both within "
                 f"1 % with an error bar of at most 1 %. The difference is the single-contact collision's error (recollisions, chatter, sliding "
                 f"with the same point); the encounter solver's recollision fraction is in the table.")
    table = Table(["alpha", name, "contact − encounter γT", "contact − encounter γR", "recollision fraction (encounter)",
                   "within 1 %"], rows, "Contact DSMC against encounter DSMC, relative to the encounter value")
    return fig, table, headline, cells


def _validity_headline(alphas, values, within, worst, name):
    parts = []
    for i, a in enumerate(alphas):
        ok = [v for j, v in enumerate(values) if within[i, j]]
        if ok:
            parts.append(f"alpha = {a:g}: {name} = {', '.join(f'{v:.3g}' for v in ok)}")
    finite = worst[np.isfinite(worst)]
    tail = f"; elsewhere it departs by up to {finite.max():.1f} %" if finite.size else ""
    if not parts:
        return f"Over (alpha, {name}) the paper's equation is nowhere within 1 % of its dilute limit{tail}."
    return f"Over (alpha, {name}) the paper's equation is within 1 % of its dilute limit (γT and γR) at " \
           + "; ".join(parts) + tail + "."


def _encounter_map_study(st, by_key):
    """The encounter solver's own map: CPU per encounter, contacts, capped encounters, v_c."""
    alphas, values, small = st.meta["alphas"], st.meta["values"], st.meta["small_vc"]
    pts = list(st.points)
    cost = np.full((len(alphas), len(values)), np.nan)
    matters = np.zeros((len(alphas), len(values)), dtype=bool)
    notes = [[""] * len(values) for _ in alphas]
    rows = []
    for i, a in enumerate(alphas):
        for j, m in enumerate(values):
            idx = 2 * (i * len(values) + j)  # (default v_c, small v_c) pairs, alpha-major
            r, rs = _get(by_key, pts[idx]), _get(by_key, pts[idx + 1])
            if not _ok(r):
                notes[i][j] = "missing" if r is None else f"failed ({r.get('failure')})"
                continue
            n = r.get("collisions") or 0
            us = 1e6 * (r.get("cpu_seconds") or 0.0) / n if n else math.nan
            cost[i, j] = us
            cap = (_diag(r, "capped_encounters") or 0) + ((_diag(rs, "capped_encounters") or 0) if _ok(rs) else 0)
            cpe = _diag(r, "contacts_per_encounter")
            vc_text, vc_cell = "v_c/4: -", "-"
            if _ok(rs):
                cmp = [compare(rs, r, q) for q, _ in _Q]
                w = max(cmp, key=lambda c: abs(c[2]))
                matters[i, j] = abs(w[2]) > K_AGREE
                vc_text = f"v_c/4: {100 * w[3]:+.2g}% ({abs(w[2]):.1f}σ)"
                vc_cell = ", ".join(f"{name} {100 * c[3]:+.2f}% ({c[2]:+.1f}σ)" for c, (_, name) in zip(cmp, _Q))
            notes[i][j] = f"{us:.3g} µs, {_num(cpe)} contacts\ncapped {cap:g}\n{vc_text}"
            rows.append([f"{a:g}", f"{m:g}", f"{us:.3g}", _num(cpe), _num(_diag(r, "recollision_fraction")),
                         _num(_diag(r, "hops_per_collision")), _num(_diag(r, "miss_fraction")),
                         _num(_diag(r, "encounter_time")), f"{cap:g}", vc_cell])
    ax = charts.value_map(cost, values, alphas, xlabel="mass ratio m/M", cbar_label="CPU microseconds per encounter (burn-in included)",
                          notes=notes, mark=matters,
                          mark_label=f"v_c matters: v_c/4 moves γT or γR beyond k = {K_AGREE:g} error bars")
    ax.set_title("The encounter solver over (alpha, m/M): cost, contacts, capped encounters, v_c", fontsize=9)
    vc0 = _diag(_get(by_key, pts[0]), "collapse_speed") if pts else None
    fig = Figure(f"{st.name}.png", charts.png_bytes(ax),
                 f"Encounter DSMC: CPU time per encounter with contact (colour), mean contacts per encounter, "
                 f"encounters that hit the contact budget (both runs), and the change when the collapse speed v_c "
                 f"goes from {_num(vc0)} to {small:g} sqrt(T/M) (independent runs, % and combined error bars); "
                 f"outlined where that change exceeds k = {K_AGREE:g} error bars.")
    table = Table(["alpha", "m/M", "CPU µs per encounter", "contacts per encounter", "recollision fraction",
                   "hops per collision", "miss fraction", "encounter time", "capped encounters",
                   f"v_c = {small:g} − default"], rows, "Encounter solver diagnostics")
    return fig, table


def _pair_counts(rows):
    """Per pair: (scenes within k, scenes judged), each distinct pair of records counted once."""
    out = {}
    for hi, lo, name in PAIRS:
        seen, agree, judged = set(), 0, 0
        for row in rows:
            a, b = row["recs"].get(hi), row["recs"].get(lo)
            if not (_ok(a) and _ok(b)):
                continue
            ident = (id(a), id(b))
            if ident in seen:
                continue
            seen.add(ident)
            judged += 1
            agree += all(abs(compare(a, b, q)[2]) <= K_AGREE for q, _ in _Q)
        out[name] = (agree, judged)
    return out


def _study_summary(rows):
    """Per study: agreement of each pair, and how the theory-to-MD gap splits."""
    table, numbers = [], {}
    for study in dict.fromkeys(r["study"] for r in rows):
        sr = [r for r in rows if r["study"] == study]
        counts = _pair_counts(sr)
        cells = [study, str(len(sr))]
        for _, _, name in PAIRS:
            a, n = counts[name]
            cells.append(f"{a} of {n}" if n else "-")
        numbers[study] = {"pairs_within_k": {n: list(c) for n, c in counts.items()}}
        for q, _ in _Q:
            complete = [r["recs"] for r in sr if all(_ok(r["recs"].get(x)) for x in RUNGS)]
            att = attribute(complete, q, align=True)
            numbers[study][q] = att
            cells.append(_attribution_text(att, of=len(complete)) if complete else "-")
        table.append(cells)
    return table, numbers


def _record_operator(p, rec):
    """Every DSMC record names its collision operator (the contact default included)."""
    if rec is not None and p.method == "dsmc":
        rec.setdefault("operator", p.opts.get("operator", "contact"))


def analyse(all_studies, by_key, *, budget, seed, missing, out_dir, cost=None) -> dict:
    """Charts, tables and verdicts from the records; writes the report files."""
    rows, studies_json, notes, fig_sections = [], {}, [], []
    wp_numbers, wp_dilute, slopes, validity, headlines = [], {}, [], {}, []
    for st in all_studies:
        for p in st.points:
            _record_operator(p, _get(by_key, p))
        recs = [r for r in (_get(by_key, p) for p in st.points) if r is not None]
        studies_json[st.name] = {"title": st.title, "kind": st.kind, "points": recs}
        sec = Section(st.title, anchor=st.name)
        miss = [m for m in missing if m["study"] == st.name]
        if miss:
            reasons = sorted({f"{m['method']} ({m['task']}): {m['reason']}" for m in miss})
            sec.text.append(f"Not run: {len(miss)} point(s) of this study, because " + "; ".join(reasons) + ".")
        try:
            if st.kind in ("alpha", "mass"):
                fig, srows = _steady_study(st, by_key, st.kind)
                sec.figures.append(fig)
                vr = _verdict_rows(srows)
                sec.tables.append(Table(VERDICT_TITLES, vr, "Each rung against the rung before it"))
                rows += [{"study": st.name, "scene": sc, "recs": r, "cells": c} for (sc, r), c in zip(srows, vr)]
                sec.tables.append(Table(["scene", "γT: MD − theory and its split", "γR: MD − theory and its split"],
                                        [[_scene_label(sc)] + [_attribution_text(attribute([r], q)) for q, _ in _Q]
                                         for sc, r in srows],
                                        "How much of each scene's theory-to-MD gap each approximation accounts for "
                                        "(% of the gap, with error bars; the three add up to 100 %)"))
            elif st.kind == "histograms":
                figs, table = _hist_study(st, by_key)
                sec.figures += figs
                sec.tables.append(table)
            elif st.kind == "density":
                figs, srows, tables, slopes = _density_study(st, by_key)
                sec.figures += figs
                vr = _verdict_rows(srows, density=True)
                sec.text += _slope_text(slopes)
                sec.tables += tables[:1]
                sec.tables.append(Table(VERDICT_TITLES, vr, "The MD at each density against the rungs below it "
                                                            "(which do not depend on the density)"))
                sec.tables += tables[1:]
                rows += [{"study": st.name, "scene": sc, "recs": r, "cells": c} for (sc, r), c in zip(srows, vr)]
            elif st.kind == "relax":
                figs, n, tables = _relax_study(st, by_key)
                sec.figures += figs
                sec.text += n
                sec.tables += tables
            elif st.kind == "frozen":
                figs, table = _frozen_study(st, by_key)
                sec.figures += figs
                sec.tables.append(table)
            elif st.kind == "work_precision":
                figs, table, numbers, n = _work_precision_study(st, by_key)
                sec.figures += figs
                sec.text += n
                if table:
                    sec.tables.append(table)
                wp_numbers = numbers
            elif st.kind == "work_precision_dilute":
                figs, table, wp_dilute, n = _wp_dilute_study(st, by_key)
                sec.figures += figs
                sec.text += n
                if table:
                    sec.tables.append(table)
            elif st.kind == "validity":
                fig, table, headline, cells = _validity_study(st, by_key)
                sec.text.append(headline)
                headlines.append(headline)
                sec.figures.append(fig)
                sec.tables.append(table)
                validity[st.meta["axis"]] = {"headline": headline, "cells": cells}
            elif st.kind == "map":
                fig, cats = _map_study(st, by_key)
                sec.figures.append(fig)
                studies_json[st.name]["categories"] = cats
            elif st.kind == "encounter_map":
                fig, table = _encounter_map_study(st, by_key)
                sec.figures.append(fig)
                sec.tables.append(table)
        except Exception as exc:  # one broken chart must not lose the whole report
            sec.text.append(f"This section could not be drawn: {type(exc).__name__}: {exc}")
            notes.append(f"{st.name}: {type(exc).__name__}: {exc}")
        fig_sections.append(sec)
    counts = _pair_counts(rows)
    agree = sum(1 for r in rows if r["cells"][-1].startswith("agree"))
    differ = sum(1 for r in rows if r["cells"][-1].startswith("differ"))
    summary_rows, attribution = _study_summary(rows)
    top = Section("Verdict", anchor="verdict", text=[
        "The methods form a ladder; each rung drops one approximation of the rung before it: the theory (the "
        "paper's contact operator with a Gaussian ansatz), the contact DSMC (the paper's equation solved exactly: "
        "drops the Gaussian ansatz), the encounter DSMC (the exact dilute limit: drops the single-contact "
        "collision, i.e. recollisions, chatter and sliding with the same point), and the MD at bath density n (the "
        "physical system: drops the dilute limit, i.e. depletion, a cold neighbourhood, overlapping encounters). "
        "Each column below compares one neighbouring pair, so it measures one approximation; a gap is attributed "
        "to a cause only through the pair that isolates it.",
        f"Over the scenes: {agree} agree on every rung within k = {K_AGREE:g} combined error bars, {differ} differ, "
        f"{len(rows) - agree - differ} cannot be compared. "
        + " ".join(f"{PAIR_TITLE[name]}: agree on {a} of {n}." for name, (a, n) in counts.items())]
        + headlines,
        tables=[Table(["study", "scenes"] + [f"{PAIR_TITLE[n]}: within k={K_AGREE:g}" for _, _, n in PAIRS]
                      + ["γT: MD − theory, split by approximation", "γR: MD − theory, split by approximation"],
                      summary_rows,
                      "Summary by study. The split: over the scenes whose gap MD − theory exceeds k error bars, "
                      "each approximation's share of the summed gap, each scene counted with the sign of its own "
                      "gap (% of it, error bars from every record's error, shared records counted once); the three "
                      "shares add up to 100 %"),
                Table(["study"] + VERDICT_TITLES, [[r["study"]] + r["cells"] for r in rows], "Every scene")])
    if missing:
        by = {}
        for m in missing:
            by.setdefault((m["method"], m["task"], m["reason"]), set()).add(m["study"])
        top.text.append("Missing: " + "; ".join(f"{meth} ({task}) in {', '.join(sorted(s))} — {why}"
                                                 for (meth, task, why), s in sorted(by.items())) + ".")
    sections = [top] + fig_sections
    intro = [f"needlebath {VERSION}, budget '{budget.name}', root seed {seed}, "
             f"{datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}, {platform.node()} "
             f"({platform.machine()}, Python {platform.python_version()}). Every number below is in results.json "
             f"with its error bar, scene, method (and, for the DSMC, its collision operator), seed, version and "
             f"cost. Error bars are one standard error."]
    if cost:
        where = f"dask scheduler {cost['scheduler']}" if cost.get("scheduler") else f"{cost['workers']} local worker(s)"
        by_rung = ", ".join(f"{RUNG_LABEL[r]} {cost['cpu_seconds_by_rung'][r]:.0f} s"
                            for r in RUNGS if r in cost.get("cpu_seconds_by_rung", {}))
        intro.append(f"Cost: {cost['points']} points, {cost['cpu_seconds']:.0f} CPU s of simulation in total "
                     f"({by_rung}); this run spent {cost['points_seconds']:.0f} s wall on {where} (points already "
                     f"in points.jsonl are read back, not recomputed).")
    write_report(out_dir, "needlebath validation report: the ladder of methods", intro, sections)
    return {"format": "needlebath-validation/2", "version": VERSION, "budget": dataclasses.asdict(budget),
            "seed": seed, "k": K_AGREE, "missing": missing, "notes": notes,
            "ladder": {"rungs": [{"rung": r, "label": RUNG_LABEL[r]} for r in RUNGS],
                       "pairs": [{"upper": hi, "lower": lo, "approximation": n, "key": PAIR_KEY[n]}
                                 for hi, lo, n in PAIRS]},
            "verdict": [dict(zip(["study"] + VERDICT_HEADER, [r["study"]] + r["cells"])) for r in rows],
            "attribution": attribution, "density_slopes": slopes, "validity": validity,
            "work_precision": wp_numbers, "work_precision_dilute": wp_dilute, "studies": studies_json}


def _slope_text(slopes):
    out = []
    for s in slopes:
        f = s["fit"]
        if f is None:
            continue
        lab = f"alpha={s['restitution']:g}, m/M={s['mass_ratio']:g}"
        n1 = (f"the MD departs from the limit by 1 % at n L² ≈ {s['n_one_percent']:.2g} ± {s['n_one_percent_err']:.1g}"
              if s["n_one_percent"] is not None else "the slope is not resolved from zero")
        out.append(f"{lab}, {s['quantity']}: MD − encounter ≈ ({f['slope']:+.4f} ± {f['slope_err']:.4f}) n L² "
                   f"({100 * s['relative_slope']:+.2f} ± {100 * s['relative_slope_err']:.2f} % per unit n L², fit over "
                   f"n L² = {', '.join(f'{n:g}' for n in f['densities'])} and the limit, χ²/dof = "
                   f"{f['chi2']:.1f}/{f['dof']}); {n1}.")
    return out


def _num(x):
    return "-" if x is None else f"{x:.4g}"

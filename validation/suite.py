"""``needlebath validate``: run the studies of :mod:`validation.scenes`, judge, chart, report.

The points of every study go through :func:`validation.sweep.run_points` (same seeds, same
executors, resumable through ``OUT/points.jsonl``); then each study is turned into tables,
charts and verdicts from the records alone. A method whose package is not available yet
is skipped and the report says which scenes are missing and why.
"""

from __future__ import annotations

import dataclasses
import json
import math
import platform
import re
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from needlebath.result import VERSION, jsonable
from needlebath.scene import InputError, Scene
from needlebath.validation import charts, scenes
from needlebath.validation.report import Figure, Section, Table, write_report
from needlebath.validation.runner import available, point_key
from needlebath.validation.sweep import run_points

__all__ = ["run_validation", "analyse", "K_AGREE", "compare"]

#: Agreement threshold in combined error bars for verdicts and maps.
K_AGREE = 3.0
#: Relative error bar above which a map cell is "slow" (at the map's budget).
SLOW_TARGET = {"theory": math.inf, "dsmc": 0.01, "md": 0.05}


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
    for d in (12, 16):
        if abs(i - 1 / d) < 1e-12:
            return f"1/{d}"
    return f"{i:.4g}"


_LABEL = {"theory": "theory", "dsmc": "DSMC", "md": "MD"}


def verdict(recs: dict, k: float = K_AGREE):
    """Agreement of the methods on one scene: (text, worst deviation in error bars).

    ``recs`` maps method label to record (None when not run). Pairs with a zero combined
    error bar (theory with theory) are skipped.
    """
    pairs = []
    labels = [m for m in recs if _ok(recs[m])]
    for i, a in enumerate(labels):
        for b in labels[i + 1:]:
            for q in ("gamma_T", "gamma_R"):
                diff, err, dev, rel = compare(recs[b], recs[a], q)
                if err > 0:
                    name = {"gamma_T": "γT", "gamma_R": "γR"}[q]
                    pairs.append((abs(dev), f"{_LABEL.get(b, b)} − {_LABEL.get(a, a)} {name} {100 * rel:+.2f}% "
                                            f"({dev:+.1f}σ)"))
    missing = [m for m in recs if not _ok(recs[m])]
    if not pairs:
        return "no comparison possible" + (f" ({', '.join(missing)} missing)" if missing else ""), math.nan
    worst = max(pairs)
    tail = f"; {', '.join(missing)} missing" if missing else ""
    if worst[0] <= k:
        return f"agree (k={k:g}; worst {worst[0]:.1f}σ){tail}", worst[0]
    bad = [p for p in sorted(pairs, reverse=True) if p[0] > k]
    return "differ: " + "; ".join(p[1] for p in bad[:2]) + (f" (+{len(bad) - 2} more)" if len(bad) > 2 else "") + tail, worst[0]


# --- the run ------------------------------------------------------------------------------

def _warm_up(methods, log):
    """Compile the numba kernels in this process before forking workers (they inherit them)."""
    import warnings
    out = {}
    for method in methods:
        t0 = time.perf_counter()
        try:
            warnings.simplefilter("ignore", RuntimeWarning)  # tiny warm-up runs have tiny statistics
            if method == "dsmc":
                from needlebath import dsmc
                dsmc.run(Scene(0.5), 400, replicas=2, seed=0, workers=1)
                dsmc.run(Scene(0.5), 400, replicas=2, seed=0, workers=1, histograms=True)
                dsmc.run(Scene(0.5), 400, replicas=2, seed=0, workers=1, rate="frozen")
                dsmc.relax(Scene(0.5), 1.0, 1.0, [0.0, 0.1], replicas=2, seed=0)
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
    if p.method == "dsmc":
        return o.get("collisions", 0) / 5e6 if p.task == "steady" else o.get("replicas", 0) * 5e-4
    if p.method == "md":
        # MD events per collision grow with the density; alpha = 0 tends to stall (~5 s)
        return o.get("collisions", 0) / 2e5 * (1 + 0.3 * p.scene.density) + (5.0 if p.scene.restitution == 0 else 0)
    return 1e-3


def run_validation(budget: scenes.Budget, out_dir, *, seed: int = 0, workers: int = 2,
                   scheduler: str | None = None, progress=None, log=lambda msg: None,
                   methods=("theory", "dsmc", "md"), resume: bool = True) -> dict:
    """Run every study at ``budget``, write results.json, report.html, report.md and PNGs.

    Returns the summary written to ``results.json``.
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
    for m in ("theory", "dsmc", "md"):
        for task in ("steady", "relax"):
            ok, why = available(m, task) if m in methods else (False, "excluded by the caller")
            status[(m, task)] = (ok, why)
    points, seen, missing = [], set(), []
    for st in all_studies:
        for p in st.points:
            ok, why = status.get((p.method, p.task), (False, "unknown"))
            if not ok:
                missing.append({"study": st.name, "method": p.method, "task": p.task,
                                "scene": p.scene.to_dict(), "reason": why})
                continue
            key = point_key(p)
            if key not in seen:
                seen.add(key)
                points.append(p)
    # long points first, so the pool is not left waiting on one at the end
    points.sort(key=lambda p: -_cost_guess(p))
    used = sorted({p.method for p in points})
    t0 = time.perf_counter()
    compile_seconds = _warm_up(used, log) if not scheduler else {}
    t_warm = time.perf_counter() - t0
    results_file = out / "points.jsonl"
    if not resume and results_file.exists():
        results_file.unlink()
    t0 = time.perf_counter()
    # points of another needlebath version are recomputed, never mixed into this report
    records = run_points(points, seed, workers=workers, scheduler=scheduler, results=results_file,
                         progress=progress, accept=lambda rec: rec.get("version") == VERSION)
    t_points = time.perf_counter() - t0
    by_key = {point_key(p): r for p, r in zip(points, records)}
    t0 = time.perf_counter()
    cost = {"points": len(points), "points_seconds": t_points, "workers": workers, "scheduler": scheduler,
            "cpu_seconds": float(sum((r.get("cpu_seconds") or 0.0) for r in records))}
    summary = analyse(all_studies, by_key, budget=budget, seed=seed, missing=missing, out_dir=out, cost=cost)
    t_report = time.perf_counter() - t0
    summary["timing"] = {"warm_up_seconds": t_warm, "compile_seconds_by_method": compile_seconds,
                         "points_seconds": t_points, "report_seconds": t_report,
                         "total_seconds": time.perf_counter() - t_start, "workers": workers,
                         "scheduler": scheduler, "points": len(points),
                         "cpu_seconds_of_points": float(sum((r.get("cpu_seconds") or 0.0) for r in records))}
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


def _dev_series(pairs, xkey):
    s = {"x": [], "dev_T": [], "dev_R": []}
    for r, t in pairs:
        if _ok(r) and _ok(t):
            s["x"].append(r["scene"][xkey])
            s["dev_T"].append(compare(r, t, "gamma_T")[2])
            s["dev_R"].append(compare(r, t, "gamma_R")[2])
    return s


def _temperature_figure(name, title, caption, theory_curve, method_recs, theory_recs, xkey, xlabel, xlog):
    fig, axes = charts.new_figure(2, 1, height_ratios=(3, 1.3), size=(6.6, 6.4))
    series = {m: _series(recs, xkey) for m, recs in method_recs.items() if any(_ok(r) for r in recs)}
    if theory_curve is None and theory_recs:
        theory_curve = {"x": [r["scene"][xkey] for r in theory_recs if _ok(r)],
                        "gamma_T": [r["gamma_T"] for r in theory_recs if _ok(r)],
                        "gamma_R": [r["gamma_R"] for r in theory_recs if _ok(r)]}
    charts.temperatures(xkey, theory_curve, series, xlabel=xlabel, xlog=xlog, ax=axes[0, 0], title=title)
    devs = {m: _dev_series(list(zip(recs, theory_recs)), xkey) for m, recs in method_recs.items()}
    charts.residuals({m: d for m, d in devs.items() if d["x"]}, xlabel=xlabel, k=K_AGREE, xlog=xlog, ax=axes[1, 0])
    return Figure(f"{name}.png", charts.png_bytes(fig), caption)


def _pair(a, b):
    """'γT +0.12% (+1.3σ), γR ...' for a - b, or '-' when either is missing."""
    if not (_ok(a) and _ok(b)):
        return "-"
    parts = []
    for q, name in (("gamma_T", "γT"), ("gamma_R", "γR")):
        diff, err, dev, rel = compare(a, b, q)
        parts.append(f"{name} {100 * rel:+.2f}% ({dev:+.1f}σ)")
    return ", ".join(parts)


def _verdict_rows(rows_in, density=False):
    rows = []
    for scene, recs in rows_in:
        text, _ = verdict(recs)
        rows.append([_scene_label(scene, density)] + [_fmt(recs.get(m), q) for m in ("theory", "dsmc", "md")
                                                      for q in ("gamma_T", "gamma_R")]
                    + [_pair(recs.get("dsmc"), recs.get("theory")), _pair(recs.get("md"), recs.get("dsmc")), text])
    return rows


VERDICT_HEADER = ["scene", "theory γT", "theory γR", "DSMC γT", "DSMC γR", "MD γT", "MD γR",
                  "DSMC − theory", "MD − DSMC", "verdict"]


def _steady_study(st, by_key, kind):
    xkey = "restitution" if kind == "alpha" else "mass_ratio"
    groups = {}
    for p in st.points:
        sc = dataclasses.replace(p.scene, density=1.0)
        key = (sc.restitution, sc.mass_ratio, sc.inertia)
        groups.setdefault(key, {"scene": sc.to_dict()})[p.method] = _get(by_key, p)
    keys = sorted(groups, key=lambda k: k[0] if kind == "alpha" else k[1])
    method_recs = {m: [groups[k].get(m) for k in keys] for m in ("dsmc", "md")}
    theory_recs = [groups[k].get("theory") for k in keys]
    if kind == "alpha":
        xs = np.linspace(0.0, 1.0, 101)
        curve = _theory_curve(xs, xs, np.ones_like(xs), np.full_like(xs, st.meta["inertia"]))
        xlabel, xlog = "normal restitution alpha (dimensionless)", False
    else:
        xs = np.geomspace(min(k[1] for k in keys), max(k[1] for k in keys), 81)
        curve = _theory_curve(xs, np.full_like(xs, 0.9), xs, np.full_like(xs, 1 / 12))
        xlabel, xlog = "mass ratio m/M (dimensionless)", True
    caption = (f"{st.title}. Lines: theory; markers: DSMC (circles) and MD at n L^2 = "
               f"{_md_density(st, by_key)} (triangles), filled gamma_T, open gamma_R. Look at the lower "
               f"panel: DSMC points outside the grey band (|dev| > {K_AGREE:g} error bars) are departures of "
               f"the Gaussian theory from the Boltzmann equation; MD points add finite-density and recollision "
               f"effects.")
    fig = _temperature_figure(st.name, st.title, caption, curve, method_recs, theory_recs, xkey, xlabel, xlog)
    rows = [(groups[k]["scene"], {m: groups[k].get(m) for m in ("theory", "dsmc", "md")}) for k in keys]
    return fig, rows


def _md_density(st, by_key):
    ns = sorted({p.scene.density for p in st.points if p.method == "md"})
    return ", ".join(f"{n:g}" for n in ns) or "-"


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


def _density_study(st, by_key):
    lines, md, rows = [], [], []
    for a in st.meta["alphas"]:
        t = next((_get(by_key, p) for p in st.points if p.method == "theory" and p.scene.restitution == a), None)
        d = next((_get(by_key, p) for p in st.points if p.method == "dsmc" and p.scene.restitution == a), None)
        mds = sorted([(p.scene.density, _get(by_key, p)) for p in st.points
                      if p.method == "md" and p.scene.restitution == a], key=lambda x: x[0])
        lines.append({"label": f"alpha={a:g}", "t": t, "d": d})
        md.append({"label": f"alpha={a:g}", "mds": mds})
        for n, r in mds:
            scene = dict((r or {}).get("scene") or {}, restitution=a)
            scene.setdefault("mass_ratio", 1.0)
            scene.setdefault("inertia", 1 / 12)
            scene["density"] = n
            rows.append((scene, {"theory": t, "dsmc": d, "md": r}))
    figs = []
    fig, axes = charts.new_figure(3, 1, size=(6.6, 9.5))
    for i, q in enumerate(("gamma_T", "gamma_R")):
        ln = [{"label": l["label"], "theory": l["t"][q] if _ok(l["t"]) else None,
               "dsmc": l["d"][q] if _ok(l["d"]) else None,
               "dsmc_err": (l["d"].get(f"{q}_err") or 0.0) if _ok(l["d"]) else 0.0} for l in lines]
        mp = [{"label": m["label"], "density": [n for n, r in m["mds"] if _ok(r)],
               "value": [r[q] for n, r in m["mds"] if _ok(r)],
               "err": [r.get(f"{q}_err") or 0.0 for n, r in m["mds"] if _ok(r)]} for m in md]
        charts.density_breakdown(ln, mp, quantity=q, ax=axes[i, 0])
    diag = [{"label": m["label"], "density": [n for n, r in m["mds"] if _ok(r)],
             "recollision_fraction": [_diag(r, "recollision_fraction") for n, r in m["mds"] if _ok(r)],
             "contact_time_fraction": [_diag(r, "contact_time_fraction") for n, r in m["mds"] if _ok(r)]}
            for m in md]
    charts.contact_diagnostics(diag, ax=axes[2, 0])
    axes[0, 0].set_title("Breakdown of the dilute limit (M = m, I = 1/12)", fontsize=10)
    figs.append(Figure("density_breakdown.png", charts.png_bytes(fig),
                       "MD (triangles) against the density-independent DSMC band and theory (dashed) as n L^2 grows; "
                       "look where the MD leaves the band, and whether the recollision and contact fractions "
                       "(bottom) grow there."))
    return figs, rows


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
                notes.append(f"{p.method} relaxation failed: {r.get('message')}")
            continue
        label = p.method if p.method == "theory" else f"{p.method} (n L^2 = {p.scene.density:g})"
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
    if "theory" in curves:
        th = curves["theory"]
        for label, c in curves.items():
            if label == "theory" or c.get("gamma_T_err") is None:
                continue
            for q in ("gamma_T", "gamma_R"):
                dev = (np.asarray(c[q], float) - np.asarray(th[q], float)) / np.maximum(np.asarray(c[f"{q}_err"], float), 1e-300)
                finite = np.isfinite(dev) & (np.asarray(c[f"{q}_err"], float) > 0)
                worst = float(np.max(np.abs(dev[finite]))) if finite.any() else math.nan
                frac = float(np.mean(np.abs(dev[finite]) <= K_AGREE)) if finite.any() else math.nan
                rows.append([label, q, f"{worst:.1f}", f"{100 * frac:.0f}%",
                             f"{float(np.nanmax(np.abs(np.asarray(c[q], float) - np.asarray(th[q], float)))):.4f}"])
    fig = Figure("relaxation.png", charts.png_bytes(ax),
                 "Relaxation of gamma_T (solid/filled) and gamma_R (dashed/open) from a hot, non-rotating start; "
                 "look at whether the ensemble points follow the theory's curve at all times, not only at the end. "
                 "The theory's ODEs assume an isotropic needle velocity (orientation averaged out, eq 9), "
                 "true when the needle turns many times between collisions (low n L^2); at n L^2 = 1 the "
                 "axial velocity relaxes only through rotation, so the exact Boltzmann solution (DSMC) lags.")
    table = Table(["method", "quantity", "worst |dev| from theory (error bars)", f"times within k={K_AGREE:g}",
                   "worst |difference|"], rows, "Relaxation curves against theory.relax on the same time grid")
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


def _classify(rec, ref, method, k=K_AGREE):
    if rec is None:
        return "missing", ""
    if not _ok(rec):
        cat = rec.get("failure") or "error"
        return cat, ("killed" if "time limit" in (rec.get("message") or "") else cat)
    note = ""
    if _ok(ref):
        devs = [compare(rec, ref, q)[2] for q in ("gamma_T", "gamma_R")]
        worst = max(abs(d) for d in devs)
        note = f"{worst:.1f}σ"
        if worst > k:
            return "biased", note
    rel = max((rec.get(f"{q}_err") or 0.0) / abs(rec[q]) for q in ("gamma_T", "gamma_R") if rec[q])
    if rel > SLOW_TARGET[method]:
        return "slow", note
    return "converges", note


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
    ref_name = {"theory": "exact DSMC", "dsmc": "the Gaussian theory", "md": "exact DSMC"}[method]
    ax.set_title(f"{method}: stability over (alpha, {xlabel}); reference: {ref_name}", fontsize=9)
    slow = (f"; slow = relative error bar above {SLOW_TARGET[method]:.0%} at this budget"
            if math.isfinite(SLOW_TARGET[method]) else "; the theory is never slow")
    caption = (f"Stability map of {method}; cells show the worst deviation from {ref_name} in error bars "
               f"(k = {K_AGREE:g}){slow}"
               + (f" or not finished within {st.meta['time_limit']:g} s. " if st.meta.get("time_limit") else ". ")
               + {"dsmc": "For the DSMC a yellow cell is the theory's departure, the DSMC being exact for the "
                          "Boltzmann equation.",
                  "md": "For the MD a yellow cell is where the Boltzmann equation itself fails for this needle "
                        "(recollisions, sustained contacts, depletion around the needle), measured beyond the "
                        "error bars; it is the MD's result, not its error.",
                  }.get(method, "Look for the region where it stops being green."))
    return Figure(f"{st.name}.png", charts.png_bytes(ax), caption), cats


def _study_summary(verdict_rows):
    """Per study: how many scenes each pair agrees on, and the worst relative departure."""
    out = []
    for study in dict.fromkeys(r[0] for r in verdict_rows):
        rows = [r for r in verdict_rows if r[0] == study]
        cells = [study, str(len(rows))]
        for col in (-3, -2):
            sig, rel = [], []
            # the Boltzmann methods do not depend on n L^2: count each of their scenes once
            seen = set()
            for r in rows:
                ident = (r[1].split(", nL²=")[0], r[col]) if col == -3 else (r[1], r[col])
                if ident in seen:
                    continue
                seen.add(ident)
                sig.append([abs(float(x)) for x in re.findall(r"\(([+-]?[0-9.]+|[+-]?inf)σ\)", r[col])])
                rel += [float(x) for x in re.findall(r"([+-][0-9.]+)%", r[col])]
            judged = [max(v) <= K_AGREE for v in sig if v]
            cells.append(f"{sum(judged)} of {len(judged)}" if judged else "-")
            cells.append(f"{max(rel, key=abs):+.2f}%" if rel else "-")
        out.append(cells)
    return out


def analyse(all_studies, by_key, *, budget, seed, missing, out_dir, cost=None) -> dict:
    """Charts, tables and verdicts from the records; writes the report files."""
    sections, verdict_rows, studies_json, notes = [], [], {}, []
    fig_sections = []
    wp_numbers = []
    for st in all_studies:
        recs = [r for r in (_get(by_key, p) for p in st.points) if r is not None]
        studies_json[st.name] = {"title": st.title, "kind": st.kind, "points": recs}
        sec = Section(st.title, anchor=st.name)
        miss = [m for m in missing if m["study"] == st.name]
        if miss:
            reasons = sorted({f"{m['method']} ({m['task']}): {m['reason']}" for m in miss})
            sec.text.append(f"Not run: {len(miss)} point(s) of this study, because " + "; ".join(reasons) + ".")
        try:
            if st.kind in ("alpha", "mass"):
                fig, rows = _steady_study(st, by_key, st.kind)
                sec.figures.append(fig)
                vr = _verdict_rows(rows)
                sec.tables.append(Table(VERDICT_HEADER, vr))
                verdict_rows += [[st.name] + r for r in vr]
            elif st.kind == "histograms":
                figs, table = _hist_study(st, by_key)
                sec.figures += figs
                sec.tables.append(table)
            elif st.kind == "density":
                figs, rows = _density_study(st, by_key)
                sec.figures += figs
                vr = _verdict_rows(rows, density=True)
                sec.tables.append(Table(VERDICT_HEADER, vr,
                                        "MD at each density against the density-independent DSMC and theory"))
                diag_rows = []
                for scene, recs in rows:
                    r = recs.get("md")
                    if _ok(r):
                        diag_rows.append([_scene_label(scene, True), _num(_diag(r, "recollision_fraction")),
                                          _num(_diag(r, "contact_time_fraction"))])
                sec.tables.append(Table(["scene", "recollision fraction", "contact time fraction"], diag_rows,
                                        "MD diagnostics"))
                verdict_rows += [[st.name] + r for r in vr]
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
            elif st.kind == "map":
                fig, cats = _map_study(st, by_key)
                sec.figures.append(fig)
                studies_json[st.name]["categories"] = cats
        except Exception as exc:  # one broken chart must not lose the whole report
            sec.text.append(f"This section could not be drawn: {type(exc).__name__}: {exc}")
            notes.append(f"{st.name}: {type(exc).__name__}: {exc}")
        fig_sections.append(sec)
    def _within(cell):
        sig = [abs(float(x)) for x in re.findall(r"\(([+-]?[0-9.]+|[+-]?inf)σ\)", cell)]
        return None if not sig else max(sig) <= K_AGREE
    pair_counts = {}
    for col, name in ((-3, "DSMC and theory"), (-2, "MD and DSMC")):
        judged = [_within(r[col]) for r in verdict_rows]
        judged = [j for j in judged if j is not None]
        pair_counts[name] = (sum(judged), len(judged))
    agree = sum(1 for r in verdict_rows if r[-1].startswith("agree"))
    differ = sum(1 for r in verdict_rows if r[-1].startswith("differ"))
    top = Section("Verdict", anchor="verdict", text=[
        f"For each scene: do theory, DSMC and MD agree within k = {K_AGREE:g} combined error bars (the theory "
        f"has none)? {agree} scene(s) agree, {differ} differ, {len(verdict_rows) - agree - differ} cannot be "
        f"compared. Where they differ, the two largest departures are given as a relative difference and in "
        f"error bars. The MD runs at the finite bath density given in its study, so it may legitimately depart "
        f"from the Boltzmann methods (recollisions, depletion). "
        + " ".join(f"{name} agree within k = {K_AGREE:g} on {a} of {n} scenes." for name, (a, n) in pair_counts.items())],
        tables=[Table(["study", "scenes", f"DSMC vs theory within k={K_AGREE:g}", "largest DSMC − theory",
                       f"MD vs DSMC within k={K_AGREE:g}", "largest MD − DSMC"], _study_summary(verdict_rows),
                      "Summary by study (largest relative departure over γT and γR)"),
                Table(["study"] + VERDICT_HEADER, verdict_rows, "Every scene")])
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
             f"with its error bar, scene, method, seed, version and cost. Error bars are one standard error."]
    if cost:
        where = f"dask scheduler {cost['scheduler']}" if cost.get("scheduler") else f"{cost['workers']} local worker(s)"
        intro.append(f"Cost: {cost['points']} points, {cost['cpu_seconds']:.0f} CPU s of simulation in total; this run "
                     f"spent {cost['points_seconds']:.0f} s wall on {where} (points already in points.jsonl are "
                     f"read back, not recomputed).")
    write_report(out_dir, "needlebath validation report", intro, sections)
    return {"format": "needlebath-validation/1", "version": VERSION, "budget": dataclasses.asdict(budget),
            "seed": seed, "k": K_AGREE, "missing": missing, "notes": notes,
            "verdict": [dict(zip(["study"] + VERDICT_HEADER, r)) for r in verdict_rows],
            "work_precision": wp_numbers, "studies": studies_json}


def _num(x):
    return "-" if x is None else f"{x:.4g}"

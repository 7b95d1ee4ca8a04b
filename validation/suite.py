"""``needlebath validate``: run every study of :mod:`validation.studies`, then judge, chart, report.

The points of every study go through :func:`validation.executors.run_points` (same seeds,
same executors, resumable through ``OUT/points.jsonl``); then each study is turned into
numbers (its ``analyse``) and into a report section (its ``render``) from the records alone.
The report opens with the verdict of the ladder (:mod:`validation.ladder`) over every scene
the studies judged: a summary by study, then for each study a figure of its scenes against the
three pairs of rungs (:func:`verdict_sections`) and the same verdict in words. A method the caller leaves out is not run, and the report says which
scenes are missing and why.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import json
import os
import platform
import signal
import time
from datetime import datetime, timezone
from pathlib import Path

from needlebath.result import VERSION, jsonable
from needlebath.scene import InputError, Scene
from needlebath.validation.budget import Budget
from needlebath.validation.executors import die_with_parent, output_lock, run_points
from needlebath.validation import charts
from needlebath.validation.ladder import (DENSITY_PARTS, K_AGREE, PAIR_KEY, PAIR_TITLE, PAIRS, RUNG_LABEL, RUNGS,
                                          VERDICT_HEADER, VERDICT_TITLES, pair_counts, study_summary, verdict_matrix)
from needlebath.validation.points import point_key, rung
from needlebath.validation.report import Figure, Section, Table, write_report
from needlebath.validation.studies import all_studies

__all__ = ["run_validation", "analyse"]

#: The compiled kernels each rung runs: a tiny run of each, in the parent, before the pool forks.
_WARM_UP = {
    "dsmc": lambda dsmc, md: [dsmc.run(Scene(0.5), 400, replicas=2, seed=0, workers=1),
                              dsmc.run(Scene(0.5), 400, replicas=2, seed=0, workers=1, histograms=True),
                              dsmc.run(Scene(0.5), 400, replicas=2, seed=0, workers=1, rate="frozen"),
                              dsmc.relax(Scene(0.5), 1.0, 1.0, [0.0, 0.1], replicas=2, seed=0)],
    "encounter": lambda dsmc, md: [dsmc.run(Scene(0.5), 400, replicas=2, seed=0, workers=1, operator="encounter"),
                                   dsmc.relax(Scene(0.5), 1.0, 1.0, [0.0, 0.1], replicas=2, seed=0,
                                              operator="encounter")],
    "md": lambda dsmc, md: [md.run(Scene(0.5, density=0.1), 100, replicas=2, seed=0, workers=1),
                            md.relax(Scene(0.5, density=0.1), 1.0, 1.0, [0.0, 0.1], replicas=2, seed=0)],
    "overlap": lambda dsmc, md: [md.run(Scene(0.5, density=0.1), 100, replicas=2, seed=0, workers=1, returns=False)],
    "fed": lambda dsmc, md: [dsmc.run(Scene(0.5), 400, replicas=2, seed=0, workers=1, operator="encounter")],
    "theory": lambda dsmc, md: [],
}


def _warm_one(method, log) -> float:
    """Run one rung's warm-up in this process; the seconds it took."""
    import warnings
    t0 = time.perf_counter()
    with warnings.catch_warnings():  # tiny warm-up runs have tiny statistics: quiet here only
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            from needlebath import dsmc, explicit_md
            _WARM_UP[method](dsmc, explicit_md)
        except Exception as exc:  # the real points will record the failure
            log(f"warm-up of {method} failed: {type(exc).__name__}: {exc}")
    return time.perf_counter() - t0


def _warm_up(rungs, log, workers: int = 1):
    """Compile the numba kernels in this process before forking workers (they inherit them).

    With ``workers > 1`` the DSMC's kernels (both operators) are compiled in a forked child
    while this process compiles the MD's; the child writes numba's cache, from which this
    process then loads them (a second or so), so a first run compiles on two cores.
    """
    out = {}
    rungs = list(rungs)
    dsmc_rungs = [r for r in rungs if r in ("dsmc", "encounter")]
    child = None
    if workers > 1 and dsmc_rungs and "md" in rungs and hasattr(os, "fork"):
        parent = os.getpid()
        child = os.fork()
        if child == 0:  # compile, fill the cache, leave
            try:
                die_with_parent(parent)
                for r in dsmc_rungs:
                    _warm_one(r, lambda msg: None)
            finally:
                os._exit(0)
        out["md"] = _warm_one("md", log)
        try:
            os.waitpid(child, 0)
        except BaseException:
            with contextlib.suppress(OSError):
                os.kill(child, signal.SIGKILL)
                os.waitpid(child, 0)
            raise
    for r in rungs:
        if r not in out:
            out[r] = _warm_one(r, log)
    return out


def _cost_guess(p) -> float:
    """Rough CPU seconds of a point (measured rates on a laptop), to start long points first."""
    o = p.opts
    if p.method == "dsmc":
        if p.task != "steady":
            return o.get("replicas", 0) * 5e-4
        if rung(p) in ("encounter", "fed"):  # 1e5 (alpha = 0) to 1e6 (alpha = 0.9) encounters per second
            return o.get("collisions", 0) / 1e5 * (1.0 - 0.85 * p.scene.restitution)
        return o.get("collisions", 0) / 5e6
    if p.method == "md":
        # MD events per collision grow with the density; alpha = 0 tends to stall (~5 s)
        return o.get("collisions", 0) / 2e5 * (1 + 0.3 * p.scene.density) + (5.0 if p.scene.restitution == 0 else 0)
    return 1e-3


def _left_out(p, leave_out) -> bool:
    # the fed rung stands on the encounter limit: leaving that out leaves it out too
    r = "encounter" if rung(p) == "fed" else rung(p)
    return rung(p) in leave_out or r in leave_out or p.method in leave_out or (r, p.task) in leave_out


def _followups(studies, records_of, leave_out, missing):
    """The second phase: each study module's ``followups`` from the records of the first;
    returns (the studies with their points extended, the new points to run, deduplicated)."""
    out, extra, seen = [], [], set()
    for module, st in studies:
        more = []
        if hasattr(module, "followups"):
            for p in module.followups(st, records_of):
                if _left_out(p, leave_out):
                    missing.append({"study": st.name, "method": rung(p), "task": p.task,
                                    "scene": p.scene.to_dict(), "reason": "left out by the caller"})
                    continue
                more.append(p)
                if point_key(p) not in seen:
                    seen.add(point_key(p))
                    extra.append(p)
        out.append((module, dataclasses.replace(st, points=st.points + tuple(more)) if more else st))
    return out, extra


def run_validation(budget: Budget, out_dir, *, seed: int = 0, workers: int = 2,
                   scheduler: str | None = None, progress=None, log=lambda msg: None,
                   leave_out=(), resume: bool = True) -> dict:
    """Run every study at ``budget``, write results.json, report.html, report.md and PNGs.

    ``leave_out`` names what not to run: a method (``theory``, ``dsmc``: both DSMC rungs,
    ``md``), a rung (``encounter``), or a ``(rung, task)`` pair such as ``("md", "relax")``;
    the report lists the scenes left out. Returns the summary written to ``results.json``.

    Parameters
    ----------
    budget : Budget
        :data:`~needlebath.validation.budget.QUICK` or ``FULL``.
    out_dir : str or pathlib.Path
        The report's folder.
    seed : int
        The root seed every point's seed derives from.
    workers : int
        Local worker processes.
    scheduler : str, optional
        A Dask scheduler address to run the points on instead.
    progress : callable, optional
        Called with the fraction of points done (or a Progress bar, told the points done).
    log : callable
        Called with each line of news.
    leave_out : iterable
        What not to run, as above.
    resume : bool
        Reuse the finished points of ``out_dir/points.jsonl``.

    Returns
    -------
    dict
        The summary written to ``results.json``.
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
    studies = all_studies(budget)
    points, seen, missing = [], set(), []
    for _, st in studies:
        for p in st.points:
            if _left_out(p, leave_out):
                missing.append({"study": st.name, "method": rung(p), "task": p.task,
                                "scene": p.scene.to_dict(), "reason": "left out by the caller"})
                continue
            key = point_key(p)
            if key not in seen:
                seen.add(key)
                points.append(p)
    # long points first, so the pool is not left waiting on one at the end
    points.sort(key=lambda p: -_cost_guess(p))
    used = sorted({rung(p) for p in points})
    t0 = time.perf_counter()
    compile_seconds = _warm_up(used, log, workers) if not scheduler else {}
    t_warm = time.perf_counter() - t0
    results_file = out / "points.jsonl"
    with output_lock(results_file, "validate --out"):  # re-entrant: the CLI may hold it already
        if not resume and results_file.exists():
            results_file.unlink()  # only once no other writer can be appending to it
        t0 = time.perf_counter()
        # points of another needlebath version are recomputed, never mixed into this report
        same_version = lambda rec: rec.get("version") == VERSION  # noqa: E731
        records = run_points(points, seed, workers=workers, scheduler=scheduler, results=results_file,
                             progress=progress, accept=same_version)
        by_key = {point_key(p): r for p, r in zip(points, records)}
        # points that stand on other points' records (the fed encounter rung on the MD's arrivals)
        studies, extra = _followups(studies, lambda p: by_key.get(point_key(p)), leave_out, missing)
        extra = [p for p in extra if point_key(p) not in by_key]
        if extra:
            extra.sort(key=lambda p: -_cost_guess(p))
            more = run_points(extra, seed, workers=workers, scheduler=scheduler, results=results_file,
                              progress=progress, accept=same_version)
            by_key.update({point_key(p): r for p, r in zip(extra, more)})
            points, records = points + extra, records + more
        t_points = time.perf_counter() - t0
    t0 = time.perf_counter()
    cpu_by_rung = {}
    for p, r in zip(points, records):
        cpu_by_rung[rung(p)] = cpu_by_rung.get(rung(p), 0.0) + float(r.get("cpu_seconds") or 0.0)
    cost = {"points": len(points), "points_seconds": t_points, "workers": workers, "scheduler": scheduler,
            "cpu_seconds": float(sum((r.get("cpu_seconds") or 0.0) for r in records)),
            "cpu_seconds_by_rung": cpu_by_rung}
    summary = analyse(studies, by_key, budget=budget, seed=seed, missing=missing, out_dir=out, cost=cost)
    t_report = time.perf_counter() - t0
    summary["timing"] = {"warm_up_seconds": t_warm, "compile_seconds_by_method": compile_seconds,
                         "points_seconds": t_points, "report_seconds": t_report,
                         "total_seconds": time.perf_counter() - t_start, "workers": workers,
                         "scheduler": scheduler, "points": len(points),
                         "cpu_seconds_of_points": cost["cpu_seconds"], "cpu_seconds_by_rung": cpu_by_rung}
    try:
        summary["timing"]["load_average"] = list(os.getloadavg())
    except OSError:  # pragma: no cover - not available on this platform
        pass
    (out / "results.json").write_text(json.dumps(jsonable(summary), indent=1, allow_nan=False) + "\n")
    return summary


def _record_operator(p, rec):
    """Every DSMC record names its collision operator (the contact default included)."""
    if rec is not None and p.method == "dsmc":
        rec.setdefault("operator", p.opts.get("operator", "contact"))


def _merge(summary: dict, contribution: dict) -> None:
    for key, value in contribution.items():
        if isinstance(summary.get(key), dict) and isinstance(value, dict):
            summary[key].update(value)
        else:
            summary[key] = value


def verdict_figures(rows, titles, notes) -> dict:
    """Study name -> its verdict figure (:func:`charts.verdict_grid`), every figure on one colour scale.

    ``rows``: the ladder rows of every study (each with its ``study``); ``titles``: study
    name -> title. A figure that cannot be drawn is left out and named in ``notes``.

    Parameters
    ----------
    rows : list of dict
        The ladder rows of every study.
    titles : dict
        Study name -> title.
    notes : list of str
        Appended to with the figures left out.

    Returns
    -------
    dict
        Study name -> Figure.
    """
    matrices = {study: verdict_matrix([r for r in rows if r["study"] == study])
                for study in dict.fromkeys(r["study"] for r in rows)}
    vmax = charts.verdict_limit([c.value for m in matrices.values() for line in m.cells for cell in line
                                 for c in cell])
    figures = {}
    for study, m in matrices.items():
        caption = (f"{titles.get(study, study)}: the ladder's verdict on each scene (rows). Each column is one pair of "
                   f"neighbouring rungs, so one approximation, for gamma_T (left) and gamma_R (right): upper − lower in "
                   f"% of the lower rung, red above, blue below, on a symmetric log scale linear within "
                   f"±{charts.VERDICT_LINEAR:g} % and clipped at ±{vmax:g} % (the same scale in every verdict figure); "
                   f"each cell gives the difference and its size in combined error bars σ. Marked ≈ and framed: within "
                   f"k = {m.k:g} combined error bars (no difference resolved); grey crossed: missing (the cell names "
                   f"the rung without a result).")
        if any(c.parts for c in m.columns):
            caption += (f" The density column is split into {', '.join(DENSITY_PARTS)}: the effect of the changed "
                        f"bath the needle meets (the fed rung), of the overlapping encounters (the overlap-only MD), "
                        f"and what neither carries, each in % of the encounter value; a scene without the split fills "
                        f"the column with its whole MD − encounter.")
        try:
            ax = charts.verdict_grid(m, vmax=vmax, title=titles.get(study, study))
            figures[study] = Figure(f"verdict_{study}.png", charts.png_bytes(ax), caption)
        except Exception as exc:  # one broken chart must not lose the whole report
            notes.append(f"verdict figure of {study}: {type(exc).__name__}: {exc}")
    return figures


def verdict_sections(rows, titles, notes) -> list:
    """One subsection of the verdict per study with judged scenes: its figure, then its table in words (folded).

    Parameters
    ----------
    rows, titles, notes
        As for :func:`verdict_figures`.

    Returns
    -------
    list of Section
        Level-3 sections, one a study.
    """
    figures = verdict_figures(rows, titles, notes)
    out = []
    for study in dict.fromkeys(r["study"] for r in rows):
        cells = [r["cells"] for r in rows if r["study"] == study]
        out.append(Section(f"Verdict: {titles.get(study, study)}", anchor=f"verdict-{study}", level=3,
                           figures=[figures[study]] if study in figures else [],
                           tables=[Table(VERDICT_TITLES, cells, f"{titles.get(study, study)}: every scene in words "
                                         f"({len(cells)} scenes, {len(VERDICT_TITLES)} columns)", folded=True)]))
    return out


def analyse(studies, by_key, *, budget, seed, missing, out_dir, cost=None) -> dict:
    """Numbers, charts, tables and verdicts of every (module, study) from the records; writes the report.

    Parameters
    ----------
    studies : list
        (module, study) pairs, as the registry gives them.
    by_key : dict
        Point key -> record.
    budget : Budget
        The budget the points were run at.
    seed : int
        Their root seed.
    missing : list
        What was left out, for the notes.
    out_dir : str or pathlib.Path
        The report's folder.
    cost : dict, optional
        CPU and wall seconds of the run, for the report.

    Returns
    -------
    dict
        The summary written to ``results.json``.
    """
    get = lambda p: by_key.get(point_key(p))  # noqa: E731 - the record of a point, or None
    rows, studies_json, notes, fig_sections, headlines = [], {}, [], [], []
    contributions = {}
    for module, _ in studies:
        for key, empty in module.SUMMARY.items():
            contributions.setdefault(key, copy.deepcopy(empty))
    for module, st in studies:
        for p in st.points:
            _record_operator(p, get(p))
        recs = [r for r in (get(p) for p in st.points) if r is not None]
        studies_json[st.name] = {"title": st.title, "kind": st.kind, "points": recs}
        sec = Section(st.title, anchor=st.name)
        miss = [m for m in missing if m["study"] == st.name]
        if miss:
            reasons = sorted({f"{m['method']} ({m['task']}): {m['reason']}" for m in miss})
            sec.text.append(f"Not run: {len(miss)} point(s) of this study, because " + "; ".join(reasons) + ".")
        try:
            analysis = module.analyse(st, get)
            drawn = module.render(st, analysis)
        except Exception as exc:  # one broken chart must not lose the whole report
            sec.text.append(f"This section could not be drawn: {type(exc).__name__}: {exc}")
            notes.append(f"{st.name}: {type(exc).__name__}: {exc}")
        else:
            sec.text += drawn.text
            sec.tables += drawn.tables
            sec.figures += drawn.figures
            rows += [dict(row, study=st.name) for row in analysis.ladder]
            _merge(contributions, analysis.summary)
            notes.extend(analysis.notes)
            studies_json[st.name].update(analysis.record)
            if analysis.headline:
                headlines.append(analysis.headline)
        fig_sections.append(sec)
    counts = pair_counts(rows)
    agree = sum(1 for r in rows if r["cells"][-1].startswith("agree"))
    differ = sum(1 for r in rows if r["cells"][-1].startswith("differ"))
    summary_rows, attribution = study_summary(rows)
    titles = {st.name: st.title for _, st in studies}
    top = Section("Verdict", anchor="verdict", text=[
        "The methods form a ladder; each rung drops one approximation of the rung before it: the theory (the "
        "paper's contact operator with a Gaussian ansatz), the contact DSMC (the paper's equation solved exactly: "
        "drops the Gaussian ansatz), the encounter DSMC (the exact dilute limit: drops the single-contact "
        "collision, i.e. recollisions, chatter and sliding with the same point), and the MD at bath density n (the "
        "physical system: drops the dilute limit, i.e. depletion, a cold neighbourhood, overlapping encounters). "
        "Each column of the figures and of the tables below compares one neighbouring pair, so it measures "
        "one approximation; a gap is attributed to a cause only through the pair that isolates it.",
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
                      "shares add up to 100 %")])
    if missing:
        by = {}
        for m in missing:
            by.setdefault((m["method"], m["task"], m["reason"]), set()).add(m["study"])
        top.text.append("Missing: " + "; ".join(f"{meth} ({task}) in {', '.join(sorted(s))} — {why}"
                                                 for (meth, task, why), s in sorted(by.items())) + ".")
    sections = [top] + verdict_sections(rows, titles, notes) + fig_sections
    intro = [f"needlebath {VERSION}, budget '{budget.name}', root seed {seed}, "
             f"{datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}, {platform.node()} "
             f"({platform.machine()}, Python {platform.python_version()}). Every number below is in results.json "
             f"with its error bar, scene, method (and, for the DSMC, its collision operator), seed, version and "
             f"cost. Error bars are one standard error."]
    if cost:
        where = f"dask scheduler {cost['scheduler']}" if cost.get("scheduler") else f"{cost['workers']} local worker(s)"
        by_rung = ", ".join(f"{RUNG_LABEL[r]} {cost['cpu_seconds_by_rung'][r]:.0f} s"
                            for r in RUNG_LABEL if r in cost.get("cpu_seconds_by_rung", {}))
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
            "attribution": attribution, **contributions, "studies": studies_json}

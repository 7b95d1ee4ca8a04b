"""predict's atlas answers against the report's own runs: do the atlas' stated error bars cover them?

The study runs nothing. Its points are other studies' points, with the same keys, so the suite
runs each once: the steady encounter DSMC points (the exact dilute limit, the atlas' own collapse
model, no fed arrivals) and the steady MD points at 0 < n L^2 <= :data:`MAX_DENSITY` (thermal
walls, returns on). At every needle where the report has its own encounter run (the one with the
most collisions) and the needle is in the atlas range, the answer of predict's atlas source in the
dilute limit (:func:`~needlebath.validation.predict.atlas_answer` with ``dilute``: the limit, its
interpolation and statistical errors) is compared with that run, per gamma:

    z = (atlas - run) / sqrt(sigma_atlas^2 + sigma_run^2),

sigma_atlas the answer's stated total error bar. At every MD scene where the atlas source answers
with the density law, its answer (limit (1 + r n), the density error added) is compared with the
MD run in the same way, in a second table. The coverage of each table is the share of abs(z)
within 1, 2 and 3 (Gaussian error bars: :data:`GAUSSIAN`).

The atlas is the package's own (``validation/atlas.json``,
:func:`~needlebath.validation.predict.default_atlas`); a study's ``meta["atlas"]`` may name another
(a path or an :class:`~needlebath.validation.atlas.Atlas`; False: none). Without an atlas, or with
one predict cannot answer from (no measured interpolation error), the study says so in one line.
"""

from __future__ import annotations

import hashlib
import math
import sys
from pathlib import Path

from needlebath.scene import InputError
from needlebath.validation.ladder import QUANTITIES, compare, is_ok, scene_label
from needlebath.validation.points import point_key, rung
from needlebath.validation.predict import ATLAS_FILE, MAX_DENSITY, atlas_answer, default_atlas
from needlebath.validation.report import Table
from needlebath.validation.studies import Analysis, Rendering, Study, registry
from needlebath.validation.studies._common import pm

ORDER = 110
SUMMARY = {"atlas_check": {}}
#: The study's title in the report.
TITLE = "The atlas predict ships, checked against the report's own runs"
#: The share of abs(z) within 1, 2 and 3 for Gaussian error bars.
GAUSSIAN = {1: 0.6827, 2: 0.9545, 3: 0.9973}
#: The options an encounter point may carry to be the atlas' dilute limit (a collapse speed
#: would be another collapse model than the atlas' exact slide).
_ENCOUNTER_OPTIONS = frozenset({"collisions", "replicas", "operator", "repeat"})
#: The options an MD point may carry (the MD of predict: thermal walls, default box and v_c).
_MD_OPTIONS = frozenset({"collisions", "replicas", "walls", "time_limit", "repeat"})
#: The atlas' provenance entries the results name.
_PROVENANCE = ("version", "seed", "command", "cpu_seconds", "collapse_model")
_TABLES = (("dilute", "the dilute limit against the report's encounter DSMC"),
           ("density", "the density law against the report's MD at n L² <= 0.3"))


def _kind(p) -> str | None:
    """``dilute`` for an encounter point the atlas answers for, ``density`` for such an MD point."""
    if p.task != "steady":
        return None
    if rung(p) == "encounter" and set(p.opts) <= _ENCOUNTER_OPTIONS:
        return "dilute"
    if rung(p) == "md" and set(p.opts) <= _MD_OPTIONS and p.opts.get("walls", "thermal") == "thermal" \
            and 0.0 < p.scene.density <= MAX_DENSITY:
        return "density"
    return None


def studies(b) -> list[Study]:
    """The atlas check's points: every other study's encounter DSMC points and MD points at
    0 < n L^2 <= :data:`MAX_DENSITY` that the atlas answers for (no new point).

    Parameters
    ----------
    b : Budget
        The report's budget (:class:`needlebath.validation.budget.Budget`).

    Returns
    -------
    list of Study
        One study, ``atlas_check``, its points in the other studies' order, each key once;
        ``meta["atlas"]`` None (the shipped atlas).
    """
    me, pts, seen = sys.modules[__name__], [], set()
    for module in registry():
        if module is me:
            continue
        for st in module.studies(b):
            for p in st.points:
                if _kind(p) and point_key(p) not in seen:
                    seen.add(point_key(p))
                    pts.append(p)
    return [Study("atlas_check", TITLE, "atlas_check", tuple(pts), {"atlas": None})]


def _load(spec):
    """(atlas or None, its description for the results, the line saying why there is none)."""
    from needlebath.validation.atlas import Atlas
    if spec is False:
        return None, None, "no atlas was given to check"
    path = ATLAS_FILE if spec is None else (Path(spec) if isinstance(spec, (str, Path)) else None)
    try:
        atlas = default_atlas() if spec is None else (Atlas.load(path) if path is not None else spec)
    except InputError as exc:
        return None, {"file": str(path)}, f"the atlas could not be read: {exc}"
    except (KeyError, TypeError, ValueError, IndexError) as exc:  # a malformed atlas record
        return None, {"file": str(path)}, f"the atlas could not be read: {type(exc).__name__}: {exc}"
    if atlas is None:
        return None, None, "no atlas ships with this package (validation/atlas.json is absent)"
    prov = atlas.provenance or {}
    info = {k: prov.get(k) for k in _PROVENANCE}
    if path is not None and not path.is_file():
        path = None  # an atlas in memory (a stand-in for the shipped one)
    info.update(source="shipped" if spec is None else ("file" if path is not None else "given"),
                file=str(path) if path is not None else None,
                sha256=hashlib.sha256(path.read_bytes()).hexdigest() if path is not None else None,
                held_out=((atlas.held_out or {}).get("summary") or {}).get("count"),
                interpolation={q: (((atlas.held_out or {}).get("summary") or {}).get(q) or {}).get("excess_relative")
                               for q, _ in QUANTITIES})
    return atlas, info, None


def _best_runs(st, get, kind):
    """Scene -> (point, record) of the run with the most collisions, for the points of ``kind``
    with a result, in the study's order; needles for the dilute limit, scenes for the MD."""
    best = {}
    for p in st.points:
        rec = get(p)
        if _kind(p) != kind or not is_ok(rec):
            continue
        s = p.scene
        where = (s.restitution, s.mass_ratio, s.inertia) + ((s.density,) if kind == "density" else ())
        n = rec.get("collisions") or p.opts.get("collisions") or 0
        if where not in best or n > best[where][2]:
            best[where] = (p, rec, n)
    return [(p, rec) for p, rec, _ in best.values()]


def coverage(zs) -> dict:
    """The share of abs(z) within 1, 2 and 3 of the finite z.

    Parameters
    ----------
    zs : iterable of float
        The z values (non-finite ones are left out).

    Returns
    -------
    dict
        ``count``, ``within_1``, ``within_2``, ``within_3`` (fractions; None when ``count`` is 0)
        and ``max_abs_z``.
    """
    z = [abs(x) for x in zs if x is not None and math.isfinite(x)]
    out = {"count": len(z), "max_abs_z": max(z) if z else None}
    for k in (1, 2, 3):
        out[f"within_{k}"] = sum(x <= k for x in z) / len(z) if z else None
    return out


def _compare(kind, pairs, atlas):
    """The rows of one table and the scenes the atlas source could not answer at, with why."""
    rows, skipped = [], []
    for p, rec in pairs:
        scene = p.scene.to_dict()
        if kind == "dilute":
            scene.pop("density")
        scene.pop("temperature", None)
        try:
            ans = atlas_answer(p.scene, atlas=atlas, dilute=kind == "dilute")
        except InputError as exc:
            skipped.append({"scene": scene, "reason": str(exc)})
            continue
        row = {"scene": scene, "point": point_key(p), "collisions": rec.get("collisions"),
               "min_tolerance": ans.min_tolerance}
        for q, _ in QUANTITIES:
            est = getattr(ans, q)
            _, err, z, _ = compare({q: est.value, f"{q}_err": est.error}, rec, q)
            row[q] = {"atlas": est.value, "atlas_err": est.error, "run": rec[q], "run_err": rec.get(f"{q}_err"),
                      "z": z, "combined_err": err, "budget": {part: ans.error_budget[part][q] for part in
                                                              ("interpolation", "statistical", "density")},
                      "density_correction": ans.density_correction[q]}
        rows.append(row)
    cov = coverage(row[q]["z"] for row in rows for q, _ in QUANTITIES)
    cov["scenes"] = len(rows)
    cov["by_gamma"] = {q: coverage(row[q]["z"] for row in rows) for q, _ in QUANTITIES}
    return {"rows": rows, "skipped": skipped, "coverage": cov}


def _some(labels, most=6) -> str:
    """The first ``most`` labels, then how many more (every one is in the results)."""
    head = "; ".join(labels[:most])
    return head + (f"; and {len(labels) - most} more" if len(labels) > most else "")


def _percent(x) -> str:
    return "-" if x is None else f"{100 * x:.0f} %"


def coverage_text(cov) -> str:
    """``76 % within 1, 94 % within 2, 100 % within 3 (82 z, the largest 2.62)``.

    Parameters
    ----------
    cov : dict
        A :func:`coverage`.

    Returns
    -------
    str
        The shares of abs(z) within 1, 2 and 3, the count and the largest abs(z).
    """
    largest = "-" if cov["max_abs_z"] is None else f"{cov['max_abs_z']:.2f}"
    return (f"{_percent(cov['within_1'])} within 1, {_percent(cov['within_2'])} within 2, "
            f"{_percent(cov['within_3'])} within 3 ({cov['count']} z, the largest {largest})")


def _atlas_name(info) -> str:
    """The atlas checked, with its needlebath version, seed and file hash, in words."""
    where = {"shipped": "the shipped atlas", "given": "the given atlas"}.get(
        info["source"], f"the atlas {Path(info['file']).name if info.get('file') else ''}")
    digest = f", sha256 {info['sha256'][:12]}" if info.get("sha256") else ""
    return f"{where} (needlebath {info.get('version')}, seed {info.get('seed')}{digest})"


def headline(tables, info) -> str:
    """The one-line verdict: the coverage of the atlas' error bars in each table.

    Parameters
    ----------
    tables : dict
        ``dilute`` and ``density``: each with its ``coverage`` (:func:`coverage`, plus ``scenes``).
    info : dict
        The atlas' description (source, file, version, seed, sha256).

    Returns
    -------
    str
        The sentence.
    """
    parts = []
    for kind, words in (("dilute", "the report's encounter runs"),
                        ("density", f"its MD at n L² <= {MAX_DENSITY:g} with the density law")):
        cov = tables[kind]["coverage"]
        parts.append(f"{words} ({cov['scenes']} scenes): {coverage_text(cov)}" if cov["count"]
                     else f"{words}: none to compare")
    gauss = ", ".join(f"{100 * v:.3g} %" for v in GAUSSIAN.values())
    return (f"Atlas check, {_atlas_name(info)}: predict's atlas answers, |z| in combined error bars, against "
            + "; against ".join(parts) + f" (Gaussian error bars: {gauss}).")


def analyse(st, get) -> Analysis:
    """predict's atlas answers against the report's runs: z per scene and gamma, and the coverage.

    Parameters
    ----------
    st : Study
        The study (:func:`studies`); ``meta["atlas"]`` None (the shipped atlas), a path, an Atlas
        or False.
    get : callable
        ``get(point)``: the point's record, or None when it was not run.

    Returns
    -------
    Analysis
        ``summary["atlas_check"]``: ``status`` (``checked``, ``no atlas``, ``unreadable`` or
        ``not usable``), ``atlas`` (source, file, sha256, version, seed, command, CPU seconds,
        collapse model, held-out count, interpolation error; None without an atlas), ``line``
        (what the report says), and when checked ``dilute`` and ``density``, each with its
        ``rows``, ``skipped`` and ``coverage``. ``headline``: the one-line verdict when checked.
    """
    atlas, info, why = _load(st.meta.get("atlas"))
    if atlas is None:
        status = "no atlas" if info is None else "unreadable"
        line = f"Atlas check: {why}; nothing was checked."
        out = {"status": status, "atlas": info, "line": line}
        return Analysis(numbers=out, summary={"atlas_check": out}, notes=[f"atlas check: {why}"])
    if info["interpolation"]["gamma_T"] is None or info["interpolation"]["gamma_R"] is None:
        line = (f"Atlas check: {_atlas_name(info)} has no measured interpolation error (no held-out scenes), "
                f"so predict does not answer from it; nothing was checked.")
        out = {"status": "not usable", "atlas": info, "line": line}
        return Analysis(numbers=out, summary={"atlas_check": out}, notes=["atlas check: the atlas is not usable"])
    tables = {kind: _compare(kind, _best_runs(st, get, kind), atlas) for kind, _ in _TABLES}
    line = headline(tables, info)
    out = {"status": "checked", "atlas": info, "line": line, **tables}
    return Analysis(numbers=out, summary={"atlas_check": out}, headline=line)


def _table(kind, words, t) -> Table:
    rows = []
    for row in t["rows"]:
        label = scene_label(row["scene"], density=kind == "density")
        for q, name in QUANTITIES:
            c = row[q]
            rows.append([label, name, pm(c["atlas"], c["atlas_err"]), pm(c["run"], c["run_err"]), f"{c['z']:+.2f}"])
    return Table(["scene", "γ", "atlas ± stated error", "run ± error", "z"], rows,
                 f"predict's atlas answers: {words} ({t['coverage']['scenes']} scenes); z = (atlas − run) / "
                 f"sqrt(σ_atlas² + σ_run²), σ_atlas the answer's total error bar (interpolation, statistical"
                 f"{', density' if kind == 'density' else ''}); |z|: {coverage_text(t['coverage'])}", folded=True)


def render(st, a) -> Rendering:
    """The verdict line, what was not compared and why, and the two tables.

    Parameters
    ----------
    st : Study
        The study.
    a : Analysis
        Its analysis (:func:`analyse`).

    Returns
    -------
    Rendering
        One line without an atlas to check; else the verdict, the atlas' provenance, the scenes
        left out, and a table for the dilute limit and one for the density law.
    """
    n = a.numbers
    if n["status"] != "checked":
        return Rendering(text=[n["line"]])
    info = n["atlas"]
    text = [n["line"],
            f"The atlas: {info['file'] or 'given in memory'}; made by `{info.get('command')}`, "
            f"{info.get('cpu_seconds') or 0:.0f} CPU s, collapse model {info.get('collapse_model')}; its interpolation "
            f"error (from {info.get('held_out')} held-out scenes) "
            + ", ".join(f"{name} {100 * info['interpolation'][q]:.3g} %" for q, name in QUANTITIES)
            + ". The runs: for each scene, the report's run with the most collisions."]
    for kind, words in _TABLES:
        reasons = {}
        for s in n[kind]["skipped"]:
            reasons.setdefault(s["reason"], []).append(scene_label(s["scene"], density=kind == "density"))
        if reasons:
            text.append(f"Not compared ({words}): " + "; ".join(f"{len(v)} scene(s), {why} ({_some(v)})"
                                                              for why, v in reasons.items()) + ".")
    tables = [_table(kind, words, n[kind]) for kind, words in _TABLES if n[kind]["rows"]]
    return Rendering(text=text, tables=tables)

"""The choice of source and the answer: :func:`plan` picks the cheapest source whose error
budget is within the tolerance (atlas, encounter DSMC, MD), :func:`predict` and
:func:`predict_many` run it and return a :class:`Prediction`; :func:`atlas_answer` is the atlas
source's answer whatever the tolerance (what the validation report's atlas check compares).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np

from needlebath.limits import MAX_COLLISIONS, check_seed
from needlebath.result import VERSION, Estimate, jsonable
from needlebath.scene import InputError, Scene
from needlebath.validation.predict.tables import (_HERE, _Q, ENCOUNTER_REPLICAS, MAX_DENSITY, DensityLaw,
                                                  WorkPrecision, parse_tolerance)

__all__ = ["SOURCES", "MD_REPLICAS", "MIN_COLLISIONS", "PART_MAX", "RUN_MARGIN", "MD_ERROR_FACTOR", "MD_CPU_FACTOR",
           "MD_SLOW_ALPHA", "MD_SLOW_FACTOR", "MD_LOW_DENSITY", "MD_LOW_DENSITY_FACTOR", "ATLAS_CPU_ESTIMATE",
           "ATLAS_FILE", "Plan", "Prediction", "AtlasAnswer", "plan", "predict", "predict_many", "atlas_answer",
           "default_atlas"]

#: The sources, cheapest first.
SOURCES = ("atlas", "encounter", "md")
#: Replicas of an MD run.
MD_REPLICAS = 8
#: Fewest collisions of a run (a smaller run's own error bar is poorly measured).
MIN_COLLISIONS = 10**5
#: Most collisions of one part of a run (about 16 CPU s of the encounter DSMC at M = m).
PART_MAX = 2 * 10**7
#: A run is sized for this fraction of the statistical budget it may spend, so that the noise of
#: its measured error bar (about 18 % with 16 replicas) rarely takes it over.
RUN_MARGIN = 0.8
#: c of the MD over c of the encounter DSMC at the same needle: 2.15 / 1.80 (gamma_T) and
#: 2.56 / 2.93 (gamma_R) at 1e6 collisions, alpha = 0.9, M = m, n L^2 = 0.03 (full report of
#: 2026-12-18, "Speed against accuracy in a dilute bath"); the larger, rounded up.
MD_ERROR_FACTOR = 1.2
#: CPU per collision of the MD over that of the encounter DSMC: 4.33 / 0.794 CPU s per 1e6
#: collisions in the same study, rounded up.
MD_CPU_FACTOR = 5.5
#: Below this alpha the MD's hops cost more (README: 4.2x per collision below alpha = 0.02).
MD_SLOW_ALPHA = 0.02
#: The MD's CPU per collision is multiplied by this below :data:`MD_SLOW_ALPHA`.
MD_SLOW_FACTOR = 4.2
#: Below this n L^2 the MD's window is re-centred several times per collision.
MD_LOW_DENSITY = 0.03
#: The MD's CPU per collision is multiplied by this below :data:`MD_LOW_DENSITY` (collisions per
#: CPU second 0.039 at n L^2 = 0.01 against 0.070 at 0.1, README's MD speed table).
MD_LOW_DENSITY_FACTOR = 2.0
#: CPU seconds an atlas answer is counted as costing in a plan (measured: README, "predict").
ATLAS_CPU_ESTIMATE = 0.003
#: The package's own atlas (package data of ``needlebath.validation``), when it ships one.
ATLAS_FILE = _HERE / "atlas.json"


# --- plans ---------------------------------------------------------------------------------------

class Plan(NamedTuple):
    """The choice for one scene at one tolerance, before anything runs."""

    source: str | None
    """``atlas``, ``encounter``, ``md``, or None when no source can answer."""
    collisions: int
    """Collisions of the run (0 for the atlas)."""
    cpu_estimate: float
    """CPU seconds the answer is expected to cost."""
    reasons: tuple
    """Why each cheaper source was passed over, one line each."""
    tolerance: float
    """The relative tolerance tau the plan is for."""


def _round_up(n: float) -> int:
    from needlebath.validation.atlas import _round_up as two_figures
    return two_figures(n)


def _resolve(atlas, density_law, work):
    """The atlas (None for none), the density law and the work-precision table to use."""
    from needlebath.validation.atlas import Atlas
    if atlas is None:
        atlas = default_atlas()
    elif atlas is False:
        atlas = None
    elif isinstance(atlas, (str, Path)):
        atlas = Atlas.load(atlas)
    if density_law is None:
        density_law = _shipped_density_law()
    elif isinstance(density_law, (str, Path)):
        density_law = DensityLaw.load(density_law)
    if work is None:
        work = _shipped_work_precision() if atlas is None else _work_of_atlas(atlas)
    return atlas, density_law, work


# The shipped tables, and the work-precision table of the last atlases used, read once: a
# call of predict must not re-read them (an atlas answer is to cost well under 1 ms).
@functools.lru_cache(maxsize=1)
def _shipped_density_law():
    return DensityLaw.load()


@functools.lru_cache(maxsize=1)
def _shipped_work_precision():
    return WorkPrecision.load()


_ATLAS_WORK: dict = {}


def _work_of_atlas(atlas):
    """The shipped work-precision table with c from ``atlas``' nodes, built once per atlas."""
    hit = _ATLAS_WORK.get(id(atlas))
    if hit is None or hit[0] is not atlas:
        if len(_ATLAS_WORK) >= 4:
            _ATLAS_WORK.clear()
        hit = _ATLAS_WORK[id(atlas)] = (atlas, _shipped_work_precision().with_atlas(atlas))
    return hit[1]


def _interpolation_rel(atlas) -> tuple[float, float] | None:
    """The atlas' measured interpolation error (relative, per gamma), None when not measured."""
    s = ((atlas.held_out or {}).get("summary") or {})
    try:
        return tuple(float(s[q]["excess_relative"]) for q in _Q)
    except (KeyError, TypeError, ValueError):
        return None


def default_atlas():
    """The package's shipped atlas (``validation/atlas.json``), or None when it ships none.

    Returns
    -------
    Atlas or None
        The atlas.
    """
    return _load_shipped_atlas()


@functools.lru_cache(maxsize=1)
def _load_shipped_atlas():
    from needlebath.validation.atlas import Atlas
    return Atlas.load(ATLAS_FILE) if ATLAS_FILE.is_file() else None


def _check_scene(scene):
    if not isinstance(scene, Scene):
        raise InputError(f"scene must be a needlebath.Scene, got {type(scene).__name__}")
    if scene.temperature != 1.0:
        raise InputError("predict works in reduced units: the bath temperature must be T = 1")


def _density_terms(scene, slopes, index, gamma):
    """The density correction r n gamma and its error, per gamma, at one scene (r relative)."""
    n = scene.density
    return {q: (float(np.asarray(getattr(slopes, q))[index]) * n * gamma[q],
                float(np.asarray(getattr(slopes, q + "_err"))[index]) * n * abs(gamma[q])) for q in _Q}


def _density_check(scene, slopes, index, gamma, tau, dilute=False):
    """(density budget per gamma, reason or None) for the density law at one scene (none in the
    dilute limit, n -> 0)."""
    if dilute:
        return {q: (0.0, 0.0) for q in _Q}, None
    n = scene.density
    if n > MAX_DENSITY:
        return None, f"n L^2 = {n:g} is beyond {MAX_DENSITY:g}, where the linear density law was measured"
    if not bool(np.asarray(slopes.known)[index]):
        return None, "the density law is not known at this needle"
    for q in _Q:
        r, e = float(np.asarray(getattr(slopes, q))[index]), float(np.asarray(getattr(slopes, q + "_err"))[index])
        bound = (abs(r) + 2 * e) * n
        if bound > tau:
            return None, (f"the density correction of {q} might reach {bound:.2%} ((abs(r) + 2 err) n), "
                          f"more than the tolerance")
    return _density_terms(scene, slopes, index, gamma), None


def _atlas_budget(interp, vals, dens):
    """The atlas source's answer per gamma, its error budget (interpolation, statistical, density)
    and its total error bar, from the interpolated values ``vals`` and the density terms ``dens``
    (None: no correction)."""
    limit = {q: vals[q][0] for q in _Q}
    budget = {"interpolation": {q: interp[k] * abs(limit[q]) for k, q in enumerate(_Q)},
              "statistical": {q: vals[q][1] for q in _Q},
              "density": {q: (dens[q][1] if dens else 0.0) for q in _Q}}
    value = {q: limit[q] + (dens[q][0] if dens else 0.0) for q in _Q}
    total = {q: math.sqrt(sum(budget[p][q] ** 2 for p in budget)) for q in _Q}
    return value, budget, total


def _atlas_values(atlas, scene):
    """The atlas' values and node errors at one scene, or the line saying why there are none."""
    try:
        v = atlas.interpolate(scene.restitution, scene.mass_ratio, scene.inertia)
    except InputError as exc:
        return str(exc)
    return {q: (float(getattr(v, q)), float(getattr(v, q + "_err"))) for q in _Q}


def _plan_one(scene, tau, atlas, law, work, slopes=None, index=(), atlas_values=None, theory_values=None,
              dilute=False):
    """The plan for one scene, and what the atlas would answer (or None)."""
    reasons = []
    if slopes is None:
        slopes = law.slopes(scene.restitution, scene.mass_ratio, scene.inertia)
    if theory_values is None:
        from needlebath import theory
        th = theory.solve(scene)
        theory_values = {"gamma_T": th.gamma_T, "gamma_R": th.gamma_R}
    answer = None
    if atlas is None:
        reasons.append("atlas: there is no atlas")
    else:
        interp = _interpolation_rel(atlas)
        if interp is None:
            reasons.append("atlas: its interpolation error is not measured (no held-out scenes)")
        else:
            vals = atlas_values if atlas_values is not None else _atlas_values(atlas, scene)
            if isinstance(vals, str):
                reasons.append(f"atlas: {vals}")
                vals = None
            if vals is not None:
                limit = {q: vals[q][0] for q in _Q}
                dens, why = _density_check(scene, slopes, index, limit, tau, dilute)
                if why:
                    reasons.append(f"atlas: {why}")
                else:
                    value, budget, total = _atlas_budget(interp, vals, dens)
                    worst = max(total[q] / abs(value[q]) for q in _Q)
                    if worst <= tau:
                        answer = (value, budget, limit, dens)
                        return Plan("atlas", 0, ATLAS_CPU_ESTIMATE, tuple(reasons), tau), answer
                    reasons.append(f"atlas: its total error bar is {worst:.3%}, more than the tolerance")
    c, cpu_pc = work.at(scene)
    dens, why = _density_check(scene, slopes, index, theory_values, tau, dilute)
    if why:
        reasons.append(f"encounter: {why}")
    else:
        left = tau ** 2 - max((dens[q][1] / abs(theory_values[q])) ** 2 for q in _Q)
        if left <= 0:
            reasons.append("encounter: the density law's error alone exceeds the tolerance")
        else:
            n = max(MIN_COLLISIONS, _round_up((c / (RUN_MARGIN * math.sqrt(left))) ** 2))
            if n <= MAX_COLLISIONS:
                return Plan("encounter", n, n * cpu_pc, tuple(reasons), tau), None
            reasons.append(f"encounter: {n:.2g} collisions are beyond the limit {MAX_COLLISIONS:.0e}")
    if dilute:
        reasons.append("md: the dilute limit (n -> 0) is not a run at finite density")
        return Plan(None, 0, math.inf, tuple(reasons), tau), None
    cpu_md = cpu_pc * MD_CPU_FACTOR * (MD_SLOW_FACTOR if scene.restitution < MD_SLOW_ALPHA else 1.0) \
        * (MD_LOW_DENSITY_FACTOR if scene.density < MD_LOW_DENSITY else 1.0)
    n = max(MIN_COLLISIONS, _round_up((c * MD_ERROR_FACTOR / (RUN_MARGIN * tau)) ** 2))
    if n > MAX_COLLISIONS:
        reasons.append(f"md: {n:.2g} collisions are beyond the limit {MAX_COLLISIONS:.0e}")
        return Plan(None, 0, math.inf, tuple(reasons), tau), None
    return Plan("md", n, n * cpu_md, tuple(reasons), tau), None


def plan(scene: Scene, tolerance=0.01, *, atlas=None, density_law=None, work_precision=None,
         dilute: bool = False) -> Plan:
    """The source predict would choose for a scene, and its CPU estimate, without running it.

    Parameters
    ----------
    scene : Scene
        The scene (reduced units, T = 1).
    tolerance : float or str
        Relative tolerance tau on both gammas (``0.01`` or ``"1%"``).
    atlas : Atlas, path or False, optional
        The atlas (default: the package's, :func:`default_atlas`; False: no atlas).
    density_law : DensityLaw or path, optional
        The density law (default: the package's).
    work_precision : WorkPrecision, optional
        The encounter DSMC's work-precision table (default: the package's, with c from the
        atlas' nodes when there is an atlas).
    dilute : bool
        Plan for the dilute limit n -> 0 (as :func:`predict`).

    Returns
    -------
    Plan
        The choice.

    Raises
    ------
    InputError
        For a bad scene or tolerance.
    """
    _check_scene(scene)
    tau = parse_tolerance(tolerance)
    atlas, law, work = _resolve(atlas, density_law, work_precision)
    return _plan_one(scene, tau, atlas, law, work, dilute=bool(dilute))[0]


class AtlasAnswer(NamedTuple):
    """What the atlas source answers at one scene, whatever the tolerance (:func:`atlas_answer`)."""

    gamma_T: Estimate
    """gamma_T with its total 1-sigma error bar (the parts of ``error_budget`` in quadrature)."""
    gamma_R: Estimate
    """gamma_R likewise."""
    error_budget: dict
    """``{"interpolation", "statistical", "density"}``, each ``{"gamma_T", "gamma_R"}``, absolute."""
    density_correction: dict
    """``{"gamma_T", "gamma_R"}``: the correction added to the dilute limit (0 in the dilute limit)."""
    min_tolerance: float
    """The smallest tolerance at which :func:`predict` gives this answer (its total error bar and,
    with the density law, (abs(r) + 2 err r) n, relative, the larger over both gammas)."""


def atlas_answer(scene: Scene, *, atlas=None, density_law=None, dilute: bool = False) -> AtlasAnswer:
    """The atlas source's answer at a scene, as :func:`predict` gives it at any tolerance it answers at.

    :func:`predict` answers from the atlas when this answer's total error bar and, with the density
    law, its bound (abs(r) + 2 err r) n are within the tolerance (``min_tolerance``); the value and the
    error bar do not depend on the tolerance. With ``dilute`` the answer is the atlas' own n -> 0
    limit (the encounter limit, no density correction), at any needle in the atlas range.

    Parameters
    ----------
    scene : Scene
        The scene (reduced units, T = 1); its density is not read with ``dilute``.
    atlas : Atlas, path or False, optional
        The atlas (default: the package's, :func:`default_atlas`; False: no atlas).
    density_law : DensityLaw or path, optional
        The density law (default: the package's); not read with ``dilute``.
    dilute : bool
        The dilute limit n -> 0 instead of the scene's density.

    Returns
    -------
    AtlasAnswer
        The values with their total error bars, the budget and the least tolerance.

    Raises
    ------
    InputError
        When the atlas cannot answer, with the reason: there is no atlas, its interpolation error is
        not measured, the needle is outside its range, or (without ``dilute``) the density law does
        not apply at the scene.
    """
    _check_scene(scene)
    atlas, law, _ = _resolve(atlas, density_law, False)  # False: no work-precision table, nothing runs
    if atlas is None:
        raise InputError("there is no atlas")
    interp = _interpolation_rel(atlas)
    if interp is None:
        raise InputError("the atlas' interpolation error is not measured (no held-out scenes)")
    vals = _atlas_values(atlas, scene)
    if isinstance(vals, str):
        raise InputError(vals)
    limit = {q: vals[q][0] for q in _Q}
    dens = None
    if not dilute:  # the law's applicability, whatever the tolerance (its bound is min_tolerance's)
        slopes = law.slopes(scene.restitution, scene.mass_ratio, scene.inertia)
        dens, why = _density_check(scene, slopes, (), limit, math.inf)
        if why:
            raise InputError(why)
    value, budget, total = _atlas_budget(interp, vals, dens)
    least = max(total[q] / abs(value[q]) for q in _Q)
    if dens:  # (abs(r) + 2 err r) n, as the density check bounds it
        least = max(least, *((abs(dens[q][0]) + 2 * dens[q][1]) / abs(limit[q]) for q in _Q))
    return AtlasAnswer(Estimate(value["gamma_T"], total["gamma_T"]), Estimate(value["gamma_R"], total["gamma_R"]),
                       budget, {q: (dens[q][0] if dens else 0.0) for q in _Q}, float(least))


# --- the answer -----------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Prediction:
    """gamma_T, gamma_R of a scene at a tolerance, with the error budget and the theory's distance.

    Parameters
    ----------
    scene : Scene
        The scene.
    gamma_T, gamma_R : Estimate
        The answer with its total 1-sigma error bar (the parts of ``error_budget`` in quadrature).
    source : str
        ``atlas``, ``encounter`` or ``md`` (or ``plan`` for a plan, which has no values).
    tolerance : float
        The relative tolerance tau asked for.
    error_budget : dict
        ``{"interpolation", "statistical", "density"}``, each ``{"gamma_T", "gamma_R"}``: the
        1-sigma parts, absolute (differences of gamma).
    density_correction : dict
        ``{"gamma_T", "gamma_R"}``: the a n added to the dilute limit (0 for the MD).
    theory_gamma_T, theory_gamma_R : float
        The paper's equation (:func:`needlebath.theory.solve`) at the scene.
    cpu_seconds : float
        CPU seconds spent on runs (0 for the atlas: its own cost is in ``wall_seconds``).
    wall_seconds : float
        Wall seconds of the whole call.
    collisions : int
        Collisions run.
    cpu_estimate : float
        What the plan expected to spend (CPU seconds).
    next_tolerance : float
        tau / 10.
    next_source : str or None
        The source the next tighter tolerance would use.
    next_cpu_estimate : float
        What it would cost (CPU seconds; inf when no source can answer it).
    reasons : tuple of str
        Why each cheaper source was passed over.
    warnings : tuple of str
        E.g. a run whose error bar stayed above the tolerance after its top-up.
    seed : int
        The root seed of the runs.
    version : str
        The needlebath version.
    runs : tuple of dict
        The records of the runs' parts (empty for the atlas).
    dilute : bool
        Whether this is the dilute limit n -> 0 (no density correction; ``scene.density`` unused).
    """

    scene: Scene
    gamma_T: Estimate
    gamma_R: Estimate
    source: str
    tolerance: float
    error_budget: dict
    density_correction: dict
    theory_gamma_T: float
    theory_gamma_R: float
    cpu_seconds: float
    wall_seconds: float
    collisions: int
    cpu_estimate: float
    next_tolerance: float
    next_source: str | None
    next_cpu_estimate: float
    reasons: tuple = ()
    warnings: tuple = ()
    seed: int = 0
    version: str = VERSION
    runs: tuple = ()
    dilute: bool = False

    @property
    def within_tolerance(self) -> bool:
        """Whether both total error bars are within tau, relative (False for a plan)."""
        return all(math.isfinite(e.value) and e.error <= self.tolerance * abs(e.value)
                   for e in (self.gamma_T, self.gamma_R))

    def theory_distance(self) -> dict:
        """How far the paper's equation is from the answer, per gamma.

        Returns
        -------
        dict
            ``{"gamma_T": {"percent", "error_bars"}, "gamma_R": {...}}``: (theory / answer - 1)
            in %, and (theory - answer) / total error bar.
        """
        out = {}
        for q in _Q:
            e, th = getattr(self, q), getattr(self, "theory_" + q)
            pct = (th / e.value - 1.0) * 100.0 if math.isfinite(e.value) and e.value else math.nan
            out[q] = {"percent": pct, "error_bars": (th - e.value) / e.error if e.error > 0 else math.nan}
        return out

    def to_dict(self) -> dict:
        """The flat record of the answer, in the project's result protocol.

        Returns
        -------
        dict
            ``method`` (``predict``), ``scene``, ``gamma_T``, ``gamma_T_err``, ``gamma_R``,
            ``gamma_R_err`` (total error bars), ``source``, ``tolerance``, ``error_budget``,
            ``density_correction``, ``theory_gamma_T``, ``theory_gamma_R``, the theory's distance
            (``theory_gamma_T_percent``, ``theory_gamma_T_error_bars``, likewise gamma_R), the cost
            (``collisions``, ``cpu_seconds``, ``wall_seconds``, ``cpu_estimate``), the next tighter
            tolerance and its cost, ``reasons``, ``warnings``, ``seed``, ``version``, ``runs``.
        """
        d = self.theory_distance()
        scene = self.scene.to_dict()
        if self.dilute:
            scene["density"] = 0.0  # the limit n -> 0
        rec = {"method": "predict", "scene": scene, "dilute": self.dilute,
               "gamma_T": self.gamma_T.value, "gamma_T_err": self.gamma_T.error,
               "gamma_R": self.gamma_R.value, "gamma_R_err": self.gamma_R.error,
               "source": self.source, "tolerance": self.tolerance, "within_tolerance": self.within_tolerance,
               "error_budget": self.error_budget, "density_correction": self.density_correction,
               "theory_gamma_T": self.theory_gamma_T, "theory_gamma_R": self.theory_gamma_R,
               "theory_gamma_T_percent": d["gamma_T"]["percent"], "theory_gamma_T_error_bars": d["gamma_T"]["error_bars"],
               "theory_gamma_R_percent": d["gamma_R"]["percent"], "theory_gamma_R_error_bars": d["gamma_R"]["error_bars"],
               "collisions": self.collisions, "cpu_seconds": self.cpu_seconds, "wall_seconds": self.wall_seconds,
               "cpu_estimate": self.cpu_estimate, "next_tolerance": self.next_tolerance,
               "next_source": self.next_source, "next_cpu_estimate": self.next_cpu_estimate,
               "reasons": list(self.reasons), "warnings": list(self.warnings), "seed": self.seed,
               "version": self.version, "parameters": {"tolerance": self.tolerance, "source": self.source},
               "runs": list(self.runs)}
        return jsonable(rec)


def _run_point(source, scene, collisions, repeat):
    from needlebath.validation.atlas import DENSITY
    from needlebath.validation.points import Point
    if source == "encounter":
        return Point.make("dsmc", Scene(restitution=scene.restitution, mass_ratio=scene.mass_ratio,
                                        inertia=scene.inertia, density=DENSITY),
                          operator="encounter", collisions=int(collisions), replicas=ENCOUNTER_REPLICAS,
                          repeat=int(repeat))
    return Point.make("md", scene, collisions=int(collisions), replicas=MD_REPLICAS, repeat=int(repeat))


def _parts(source, scene, collisions, first_repeat):
    parts = max(1, math.ceil(collisions / PART_MAX))
    each = -(-int(collisions) // parts)
    return [_run_point(source, scene, each, first_repeat + j) for j in range(parts)]


def _runs(source, scene, pl, tau, dens, theory_values, seed, workers, max_cpu, warnings):
    """Run the plan's points (and one top-up); the pooled estimates and the records."""
    from needlebath.validation.atlas import pool
    from needlebath.validation.executors import run_points
    points = _parts(source, scene, pl.collisions, 0)
    recs = run_points(points, seed, workers=workers)
    bad = [r for r in recs if r.get("status", "ok") != "ok"]
    if bad:
        raise InputError(f"the {source} run at this scene ended {bad[0].get('status')}: {bad[0].get('message')}")
    pooled = pool(recs)
    budget = {q: math.sqrt(max(0.0, (tau * abs(getattr(pooled, q).value)) ** 2 - (dens[q][1] if dens else 0.0) ** 2))
              for q in _Q}
    over = max((getattr(pooled, q).error / budget[q]) if budget[q] > 0 else math.inf for q in _Q)
    if over > 1.0:
        extra = _round_up(pooled.collisions * ((over / RUN_MARGIN) ** 2 - 1.0))
        spent = pooled.cpu_seconds
        est = extra * spent / max(pooled.collisions, 1)
        if max_cpu is not None and spent + est > max_cpu:
            warnings.append(f"the run's error bar is {over:.2f} times its budget; a top-up of {extra:.2g} "
                            f"collisions (about {est:.3g} CPU s) would pass --max-cpu {max_cpu:g}")
        elif extra + pooled.collisions > MAX_COLLISIONS:
            warnings.append(f"the run's error bar is {over:.2f} times its budget; its top-up is beyond the limit")
        else:
            more = run_points(_parts(source, scene, max(extra, MIN_COLLISIONS), len(points)), seed, workers=workers)
            recs = recs + more
            pooled = pool(recs)
    return pooled, recs


def _finish(scene, tau, pl, value, budget, dens, theory_values, cpu, wall, collisions, nxt, seed, runs, warnings,
            dilute=False):
    total = {q: math.sqrt(sum(budget[p][q] ** 2 for p in budget)) for q in _Q}
    if not all(total[q] <= tau * abs(value[q]) for q in _Q):
        warnings.append("the total error bar is above the tolerance")
    return Prediction(scene, Estimate(value["gamma_T"], total["gamma_T"]), Estimate(value["gamma_R"], total["gamma_R"]),
                      pl.source, tau, budget, {q: (dens[q][0] if dens else 0.0) for q in _Q},
                      theory_values["gamma_T"], theory_values["gamma_R"], float(cpu), float(wall), int(collisions),
                      float(pl.cpu_estimate), tau / 10.0, nxt.source, float(nxt.cpu_estimate), pl.reasons,
                      tuple(warnings), seed, VERSION, tuple(runs), dilute)


def _refuse(scene, pl, max_cpu):
    if pl.source is None:
        raise InputError(f"no source can answer at this tolerance: {'; '.join(pl.reasons)}")
    if max_cpu is not None and pl.source != "atlas" and pl.cpu_estimate > max_cpu:
        if max_cpu == 0:
            why = pl.reasons[0].split(": ", 1)[-1] if pl.reasons else "the atlas cannot answer"
            raise InputError(f"the atlas cannot answer ({why}) and runs are forbidden (max_cpu 0)")
        raise InputError(f"tolerance {pl.tolerance:g} needs about {pl.cpu_estimate:.3g} CPU s "
                         f"({pl.source} run of {pl.collisions:.2g} collisions), more than max_cpu {max_cpu:g}")


def _check_common(tolerance, max_cpu, seed, workers):
    tau = parse_tolerance(tolerance)
    if max_cpu is not None:
        if isinstance(max_cpu, bool) or not isinstance(max_cpu, (int, float, np.integer, np.floating)) \
                or not math.isfinite(max_cpu) or max_cpu < 0:
            raise InputError(f"max_cpu must be a finite number of CPU seconds >= 0, got {max_cpu!r}")
        max_cpu = float(max_cpu)
    seed = check_seed(seed)
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise InputError(f"workers must be a whole number >= 1, got {workers!r}")
    return tau, max_cpu, seed


def _answer(scene, tau, pl, answer, atlas, law, work, max_cpu, seed, workers, plan_only, t0, slopes, index,
            theory_values, vals, dilute=False):
    nxt = _plan_one(scene, tau / 10.0, atlas, law, work, slopes, index, vals, theory_values, dilute)[0]
    nan = {q: math.nan for q in _Q}
    if plan_only:
        zero = {p: dict(nan) for p in ("interpolation", "statistical", "density")}
        return Prediction(scene, Estimate(math.nan, math.nan), Estimate(math.nan, math.nan), pl.source, tau, zero,
                          dict(nan), theory_values["gamma_T"], theory_values["gamma_R"], 0.0,
                          time.perf_counter() - t0, 0, float(pl.cpu_estimate), tau / 10.0, nxt.source,
                          float(nxt.cpu_estimate), pl.reasons, (), seed, VERSION, (), dilute)
    _refuse(scene, pl, max_cpu)
    warnings = []
    if pl.source == "atlas":
        value, budget, _limit, dens = answer
        return _finish(scene, tau, pl, value, budget, dens, theory_values, 0.0, time.perf_counter() - t0, 0, nxt,
                       seed, (), warnings, dilute)
    dens = None
    if pl.source == "encounter":
        dens, _ = _density_check(scene, slopes, index, theory_values, tau, dilute)
    pooled, recs = _runs(pl.source, scene, pl, tau, dens, theory_values, seed, workers, max_cpu, warnings)
    if dens and not dilute:  # the relative law applied to the run's own limit (it was sized with the theory's)
        dens = _density_terms(scene, slopes, index, {q: getattr(pooled, q).value for q in _Q})
    value = {q: getattr(pooled, q).value + (dens[q][0] if dens else 0.0) for q in _Q}
    budget = {"interpolation": {q: 0.0 for q in _Q}, "statistical": {q: getattr(pooled, q).error for q in _Q},
              "density": {q: (dens[q][1] if dens else 0.0) for q in _Q}}
    runs = [{k: r.get(k) for k in ("point", "method", "gamma_T", "gamma_T_err", "gamma_R", "gamma_R_err",
                                    "collisions", "cpu_seconds", "seed")} for r in recs]
    return _finish(scene, tau, pl, value, budget, dens, theory_values, pooled.cpu_seconds,
                   time.perf_counter() - t0, pooled.collisions, nxt, seed, runs, warnings, dilute)


def predict(scene: Scene, tolerance=0.01, *, max_cpu: float | None = None, plan: bool = False, seed: int = 0,
            workers: int = 1, atlas=None, density_law=None, work_precision=None, dilute: bool = False) -> Prediction:
    """gamma_T, gamma_R of a scene within a relative tolerance, from the cheapest good-enough source.

    The sources, in order (module docstring): the atlas with the density law a n, an encounter
    DSMC run sized to tau plus the density law, an MD run at the scene sized to tau. The first
    whose total error bar (the budget's parts in quadrature) is expected within tau abs(gamma) for
    both gammas answers.

    Parameters
    ----------
    scene : Scene
        The scene: alpha, m/M, I/(M L^2), n L^2 (reduced units, T = 1).
    tolerance : float or str
        Relative tolerance tau on both gammas, 1 sigma (``0.01`` or ``"1%"``; default 1 %).
    max_cpu : float, optional
        CPU seconds a run may spend at most (0: no run, the atlas only). A plan over it is refused.
    plan : bool
        Only choose: return the source and its CPU estimate (values NaN), run nothing.
    seed : int
        Root seed of the runs; each part's seed derives from it and the part.
    workers : int
        Local worker processes for a run (the answer does not depend on it).
    atlas : Atlas, path or False, optional
        The atlas of the dilute limit (default: the package's, :func:`default_atlas`,
        ``validation/atlas.json``; False: no atlas).
    density_law : DensityLaw or path, optional
        The density law (default: the package's ``validation/density_law.json``).
    work_precision : WorkPrecision, optional
        The encounter DSMC's work-precision table (default: the package's, with c from the
        atlas' nodes when there is an atlas).
    dilute : bool
        Answer the dilute limit n -> 0 (the encounter limit itself: the atlas or an encounter
        DSMC, no density correction, no MD); the scene's density is not used.

    Returns
    -------
    Prediction
        The frozen answer.

    Raises
    ------
    InputError
        For a bad scene, tolerance, max_cpu, seed or workers; for a scene the atlas cannot answer
        with max_cpu 0; for a plan whose CPU estimate is over max_cpu (the message gives it).
    """
    t0 = time.perf_counter()
    _check_scene(scene)
    tau, max_cpu, seed = _check_common(tolerance, max_cpu, seed, workers)
    atlas, law, work = _resolve(atlas, density_law, work_precision)
    from needlebath import theory
    th = theory.solve(scene)
    tv = {"gamma_T": th.gamma_T, "gamma_R": th.gamma_R}
    slopes = law.slopes(scene.restitution, scene.mass_ratio, scene.inertia)
    vals = _atlas_values(atlas, scene) if atlas is not None and _interpolation_rel(atlas) is not None else None
    pl, answer = _plan_one(scene, tau, atlas, law, work, slopes, (), vals, tv, dilute)
    return _answer(scene, tau, pl, answer, atlas, law, work, max_cpu, seed, workers, plan, t0, slopes, (), tv, vals,
                   dilute)


def predict_many(scenes, tolerance=0.01, *, max_cpu: float | None = None, plan: bool = False, seed: int = 0,
                 workers: int = 1, atlas=None, density_law=None, work_precision=None,
                 dilute: bool = False) -> list[Prediction]:
    """:func:`predict` over many scenes, the atlas part vectorised (one interpolation, one theory
    solve and one density-law lookup for all of them).

    Parameters
    ----------
    scenes : sequence of Scene
        The scenes.
    tolerance, max_cpu, plan, seed, workers, atlas, density_law, work_precision, dilute
        As for :func:`predict`; each scene's runs take the same root seed (their points differ).

    Returns
    -------
    list of Prediction
        One per scene, in order.

    Raises
    ------
    InputError
        As :func:`predict`, for the first scene that fails.
    """
    t0 = time.perf_counter()
    scenes = list(scenes)
    for s in scenes:
        _check_scene(s)
    tau, max_cpu, seed = _check_common(tolerance, max_cpu, seed, workers)
    atlas, law, work = _resolve(atlas, density_law, work_precision)
    if not scenes:
        return []
    from needlebath import theory
    a = np.array([s.restitution for s in scenes])
    m = np.array([s.mass_ratio for s in scenes])
    i = np.array([s.inertia for s in scenes])
    th = theory.solve_grid(a, m, i)
    slopes = law.slopes(a, m, i)
    vals = [None] * len(scenes)
    if atlas is not None:
        inside = np.ones(len(scenes), dtype=bool)
        for n, axis in enumerate((atlas.alpha, atlas.log10_mass_ratio, atlas.log10_inertia)):
            c = (a, np.log10(m), np.log10(i))[n]
            inside &= (c >= axis[0] - 1e-12) & (c <= axis[-1] + 1e-12)
        if np.any(inside):
            v = atlas.interpolate(a[inside], m[inside], i[inside])
            for k, j in enumerate(np.flatnonzero(inside)):
                vals[j] = {q: (float(getattr(v, q)[k]), float(getattr(v, q + "_err")[k])) for q in _Q}
        for j in np.flatnonzero(~inside):
            vals[j] = _atlas_values(atlas, scenes[j])  # the line saying which value is out of range
    out = []
    for j, s in enumerate(scenes):
        tv = {q: float(th[q][j]) for q in _Q}
        pl, answer = _plan_one(s, tau, atlas, law, work, slopes, j, vals[j], tv, dilute)
        out.append(_answer(s, tau, pl, answer, atlas, law, work, max_cpu, seed, workers, plan, t0, slopes, j, tv,
                           vals[j], dilute))
    return out


"""Helpers shared by the tests: stand-in methods, reference values, profile re-binning.

Imported as ``helpers`` (pytest puts this folder on ``sys.path``, as it does for
``conftest.py``, which holds the shared fixtures). The stand-ins are picklable by name, so
pool and dask workers find them; importing this module registers ``fake`` and ``broken``
with the point runner, as the sweep tests use them by name.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from needlebath.result import Cost, Estimate, Histogram, Provenance, Relaxation, record
from needlebath.validation import budget
from needlebath.validation import points as runner

# REGRESSION VALUE, produced by the DSMC itself (not an independent reference), for
# Scene(0.5) (alpha = 0.5, m/M = 1, I = 1/12, n L^2 = 1, T = 1): dsmc.run(Scene(0.5),
# 80_000_000, replicas=16, seed=20261213, workers=1), needlebath 0.1.0 (working tree of
# 2026-12-13 with the error-bar and burn-in fixes); 16 replicas, replica and blocking errors
# agree within 6 %. (The Gaussian theory gives 0.518954 and 0.480019: the documented few 0.1 %.)
REGRESSION_REF = {"gamma_T": (0.5180736888234939, 0.00011124346521318607),
       "gamma_R": (0.4800192963867892, 9.695726813111127e-05)}


def rebin(profile, edges):
    """Density (area-weighted) and temperature (weighted by the number of points) of a
    profile in coarser annuli whose edges are edges of its bins, with error bars."""
    r = profile.radii
    h = r[1] - r[0]
    lo, hi = r - h / 2, r + h / 2
    area = np.pi * (hi ** 2 - lo ** 2)
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (lo >= a - 1e-9) & (hi <= b + 1e-9)
        w = area[sel] / area[sel].sum()
        wt = w * profile.density[sel]
        wt /= wt.sum()
        out.append((np.sum(w * profile.density[sel]), np.sqrt(np.sum((w * profile.density_err[sel]) ** 2)),
                    np.sum(wt * profile.temperature[sel]),
                    np.sqrt(np.sum((wt * profile.temperature_err[sel]) ** 2))))
    return np.array(out).T


def rings(profile, edges):
    """Density and temperature of a bath profile in coarser rings whose edges are rounded to
    the profile's own bin edges (:func:`rebin`)."""
    h = profile.radii[1] - profile.radii[0]
    return rebin(profile, np.round(np.asarray(edges) / h) * h)


# --- a stochastic stand-in method (the sweep machinery's tests) -------------------------

CALLS = []


def fake(scene, seed, collisions=1000, replicas=4, **_):
    """Stand-in stochastic method: (1+alpha)/2 plus replica noise of size 1/sqrt(collisions)."""
    CALLS.append(seed)
    streams = np.random.SeedSequence(seed).spawn(replicas)
    draws = np.array([np.random.default_rng(s).normal(0.0, 1.0, 2) for s in streams])
    scale = math.sqrt(replicas / collisions)
    t = (1 + scene.restitution) / 2 + scale * draws[:, 0]
    r = (1 + scene.restitution) / 2 + scale * draws[:, 1]
    est = lambda x: Estimate(float(x.mean()), float(x.std(ddof=1) / math.sqrt(len(x))))
    return record(scene, Provenance.of("fake", seed, collisions=collisions, replicas=replicas),
                  est(t), est(r), Cost(collisions=collisions, wall_seconds=1e-3, cpu_seconds=1e-3))


def broken(scene, seed, **_):
    raise RuntimeError("inelastic collapse detected: 100000 contacts in 1e-3 time units")


runner.register_method("fake", fake)
runner.register_method("broken", broken)


# --- stand-ins for the four methods (the report's tests) ----------------------------------

def _gauss(scene):
    g = (1 + scene.restitution) / 2
    return g, g * (1 - 0.02 * (1 - scene.restitution))


def fake_theory(scene, seed, **_):
    gT, gR = _gauss(scene)
    return record(scene, Provenance.of("theory"), Estimate(gT), Estimate(gR), Cost(wall_seconds=1e-4, cpu_seconds=1e-4))


def _noisy(scene, seed, collisions, replicas, bias=0.0):
    gT, gR = _gauss(scene)
    rng = np.random.default_rng(seed)
    err = 0.5 / math.sqrt(collisions)
    return Estimate(gT + bias + err * rng.normal(), err), Estimate(gR + err * rng.normal(), err)


#: The stand-ins' ladder: the encounter limit differs from the contact operator by a
#: "recollision" shift, the MD from the encounter limit by a "density" shift.
RECOLLISION_T, RECOLLISION_R = 0.01, -0.03
DENSITY_T = 0.02


def fake_dsmc(scene, seed, collisions=1000, replicas=4, rate="exact", operator="contact", histograms=False, **_):
    if operator == "encounter":
        T, R = _noisy(scene, seed, collisions, replicas, bias=RECOLLISION_T * (1 - scene.restitution))
        R = Estimate(R.value + RECOLLISION_R * (1 - scene.restitution), R.error)
        return record(scene, Provenance.of("dsmc", seed, operator="encounter"), T, R,
                      Cost(collisions=collisions, wall_seconds=collisions * 1e-6, cpu_seconds=collisions * 1e-6),
                      operator="encounter", contacts_per_encounter=1.5, recollision_fraction=0.3 * (1 - scene.restitution),
                      hops_per_collision=0.5, miss_fraction=0.4, encounter_time=0.3, overlap_density=2.0,
                      capped_encounters=0)
    T, R = _noisy(scene, seed, collisions, replicas, bias=0.0 if rate == "exact" else 0.01 / scene.density ** 0.5)
    extra = {}
    if histograms:
        edges = np.linspace(-4, 4, 41)
        c = 0.5 * (edges[1:] + edges[:-1])
        h = lambda v: Histogram(edges, np.exp(-c ** 2 / (2 * v)) / math.sqrt(2 * math.pi * v), np.full(40, 1e-3),
                                Estimate(v, 1e-3), Estimate(0.0, 1e-2))
        extra["histograms"] = {"v_normal": h(T.value), "omega": h(R.value), "v_axial": h(T.value)}
    return record(scene, Provenance.of("dsmc", seed, rate=rate), T, R,
                  Cost(collisions=collisions, wall_seconds=collisions * 3e-7, cpu_seconds=collisions * 3e-7), **extra)


def fake_md(scene, seed, collisions=1000, replicas=4, **_):
    if scene.restitution == 0.0:
        raise RuntimeError("stall: 10^6 events without advancing time")
    T, R = _noisy(scene, seed, collisions, replicas,
                  bias=RECOLLISION_T * (1 - scene.restitution) + DENSITY_T * scene.density)
    R = Estimate(R.value + RECOLLISION_R * (1 - scene.restitution), R.error)
    return record(scene, Provenance.of("md", seed), T, R,
                  Cost(collisions=collisions, wall_seconds=collisions * 2e-5, cpu_seconds=collisions * 2e-5),
                  recollision_fraction=0.01 * (1 + scene.density), contact_time_fraction=0.001 * scene.density)


def _relax(scene, gT0, gR0, times, err):
    gT, gR = _gauss(scene)
    t = np.asarray(times)
    method, seed, cost = ("theory", None, Cost()) if err is None else ("dsmc", 1, Cost(wall_seconds=0.1, cpu_seconds=0.1))
    return Relaxation(t, gT + (gT0 - gT) * np.exp(-t), gR + (gR0 - gR) * np.exp(-t),
                      None if err is None else np.full_like(t, err), None if err is None else np.full_like(t, err),
                      scene=scene, cost=cost, provenance=Provenance.of(method, seed))


def fake_theory_relax(scene, seed, gamma_T0, gamma_R0, times, **_):
    return _relax(scene, gamma_T0, gamma_R0, times, None).to_dict()


def fake_dsmc_relax(scene, seed, gamma_T0, gamma_R0, times, replicas=10, **_):
    return _relax(scene, gamma_T0, gamma_R0, times, 0.01).to_dict()


TINY = dataclasses.replace(
    budget.QUICK, name="tiny", alphas=(0.5, 0.9, 1.0), mass_ratios=(0.1, 1.0, 10.0), densities=(0.1, 1.0),
    dsmc_collisions=10_000, md_collisions=1000, relax_times=5, relax_replicas=10,
    wp_dsmc=(1000, 10_000), wp_md=(1000,), wp_reference=100_000, map_alphas=(0.0, 0.9),
    map_mass_ratios=(0.1, 1.0), map_densities=(0.1, 1.0), enc_collisions=10_000, needle_densities=(0.1, 1.0),
    validity_alphas=(0.5, 0.9), validity_mass_ratios=(0.1, 1.0), validity_inertias=(1 / 12, 0.25),
    validity_collisions=10_000, wp_enc=(1000, 10_000), wp_dilute_dsmc=(1000, 10_000), wp_dilute_md=(1000,),
    wp_enc_reference=100_000, enc_map_collisions=10_000)

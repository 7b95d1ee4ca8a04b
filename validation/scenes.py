"""The validation scenes: the paper's figures 2-6 and the studies beyond them, as a ladder.

The report compares four methods, each dropping one approximation of the one before it:

1. ``theory``: the paper's contact operator with the Gaussian ansatz;
2. ``dsmc`` (operator ``contact``): the paper's Boltzmann equation solved exactly (drops the
   Gaussian ansatz);
3. ``dsmc`` (operator ``encounter``): the exact dilute limit, the whole two-body encounter
   as collision operator (drops the single-contact collision: recollisions, chatter,
   sliding with the same point);
4. ``md`` at bath density n: the physical system (drops the dilute limit: depletion, a cold
   neighbourhood, overlapping encounters).

A :class:`Budget` fixes how much work each kind of point gets (``QUICK`` fits in a few
minutes on a laptop, ``FULL`` is the paper's 10^7 collisions per DSMC point, for a
workstation or a cluster); :func:`studies` turns it into a list of :class:`Study`, each a
list of :class:`validation.runner.Point` plus what the charts need to know. Points shared
by several studies (the same key) are computed once.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from needlebath.explicit_md import DEFAULT_COLLAPSE_SPEED
from needlebath.scene import Scene
from needlebath.validation.runner import Point

__all__ = ["Budget", "QUICK", "FULL", "REGRESS", "Study", "studies", "regress_points", "budget"]


@dataclasses.dataclass(frozen=True)
class Budget:
    """How much work each kind of point gets.

    Collision counts are totals over replicas, after burn-in. Densities are n L^2.
    """

    name: str
    dsmc_collisions: int        # paper-figure and breakdown DSMC points
    dsmc_replicas: int
    md_collisions: int          # MD points of the paper figures and the density breakdown
    md_replicas: int
    md_density: float           # the MD's bath density for the paper figures (near the dilute limit)
    alphas: tuple               # Figs 2, 3
    mass_ratios: tuple          # Fig 4 (alpha = 0.9)
    densities: tuple            # density breakdown, frozen-rate study
    breakdown_alphas: tuple
    relax_replicas: int
    relax_times: int            # number of times on the relaxation grid
    wp_dsmc: tuple              # work-precision: collisions per DSMC run
    wp_md: tuple                # work-precision: collisions per MD run
    wp_reference: int           # collisions of the high-precision DSMC reference
    map_collisions: int         # stability-map DSMC points
    map_md_collisions: int      # stability-map MD points
    map_alphas: tuple
    map_mass_ratios: tuple
    map_densities: tuple
    map_time_limit: float | None = None  # wall seconds per MD map cell (None: no limit)
    wp_repeats: int = 3         # independent runs per work-precision level (RMS error)
    # --- the encounter rung (the exact dilute limit) ---
    enc_collisions: int = 1_000_000     # encounter DSMC points of Figs 2-4 and the breakdown
    enc_replicas: int = 8
    breakdown_needles: tuple = (1.0, 0.1, 10.0)  # m/M of the breakdown: M = m, a heavy and a light needle
    breakdown_densities: tuple = ()     # MD densities at M = m (empty: ``densities``)
    needle_densities: tuple = (0.1, 0.3, 1.0)  # MD densities of the heavy and light needles
    fit_max_density: float = 1.0        # the density slope is fitted over n L^2 <= this
    validity_alphas: tuple = (0.0, 0.3, 0.6, 0.9, 0.97)
    validity_mass_ratios: tuple = (0.01, 0.1, 1.0, 10.0)
    validity_inertias: tuple = (1 / 48, 1 / 12, 0.25, 1.0)
    validity_collisions: int = 500_000  # contact and encounter DSMC per validity-map cell
    wp_dilute_density: float = 0.03     # n L^2 of the MD in the dilute speed-accuracy study
    wp_dilute_alpha: float = 0.9        # its restitution
    wp_enc: tuple = (10_000, 100_000, 1_000_000)   # encounter DSMC collisions per run
    wp_dilute_dsmc: tuple = (10_000, 100_000, 1_000_000)  # contact DSMC collisions per run
    wp_dilute_md: tuple = (1_000, 10_000, 100_000)  # MD collisions per run
    wp_enc_reference: int = 10_000_000  # the high-precision encounter limit
    enc_map_collisions: int = 200_000   # encounter stability-map cells


QUICK = Budget(
    name="quick", dsmc_collisions=2_000_000, dsmc_replicas=8, md_collisions=100_000, md_replicas=16,
    md_density=0.1, alphas=(0.1, 0.3, 0.5, 0.7, 0.9, 1.0), mass_ratios=(0.01, 0.1, 1.0, 10.0, 100.0),
    densities=(0.01, 0.1, 0.3, 1.0, 3.0, 10.0), breakdown_alphas=(0.5, 0.9), relax_replicas=4_000,
    relax_times=25, wp_dsmc=(10_000, 100_000, 1_000_000, 10_000_000), wp_md=(1_000, 10_000, 100_000),
    wp_reference=30_000_000, map_collisions=1_000_000, map_md_collisions=20_000,
    map_alphas=(0.0, 0.3, 0.6, 0.9), map_mass_ratios=(0.01, 0.1, 1.0, 10.0),
    map_densities=(0.01, 0.1, 1.0, 10.0), map_time_limit=5.0,
    enc_collisions=500_000, validity_alphas=(0.3, 0.6, 0.9, 0.97), validity_collisions=300_000,
    wp_enc_reference=8_000_000, enc_map_collisions=50_000,
)

FULL = Budget(
    name="full", dsmc_collisions=10_000_000, dsmc_replicas=8, md_collisions=1_000_000, md_replicas=8,
    md_density=0.1, alphas=tuple(np.round(np.linspace(0.0, 1.0, 11), 3)),
    mass_ratios=tuple(float(x) for x in np.geomspace(0.01, 100.0, 9)),
    densities=tuple(float(x) for x in np.geomspace(0.01, 10.0, 7)), breakdown_alphas=(0.5, 0.9),
    relax_replicas=200_000, relax_times=41,
    wp_dsmc=(10_000, 100_000, 1_000_000, 10_000_000), wp_md=(10_000, 100_000, 1_000_000),
    wp_reference=1_000_000_000, map_collisions=1_000_000, map_md_collisions=100_000,
    map_alphas=tuple(np.round(np.linspace(0.0, 0.95, 8), 3)),
    map_mass_ratios=tuple(float(x) for x in np.geomspace(0.01, 100.0, 8)),
    map_densities=tuple(float(x) for x in np.geomspace(0.01, 10.0, 8)),
    enc_collisions=5_000_000, needle_densities=(0.01, 0.03, 0.1, 0.3, 1.0, 3.0), fit_max_density=0.4,
    validity_alphas=tuple(np.round(np.linspace(0.0, 0.95, 8), 3)) + (0.97, 0.99),
    validity_mass_ratios=tuple(float(x) for x in np.geomspace(0.01, 100.0, 9)),
    validity_inertias=(1 / 48, 1 / 24, 1 / 16, 1 / 12, 1 / 8, 0.25, 0.5, 1.0), validity_collisions=2_000_000,
    wp_enc=(10_000, 100_000, 1_000_000, 10_000_000), wp_dilute_dsmc=(10_000, 100_000, 1_000_000, 10_000_000),
    wp_dilute_md=(10_000, 100_000, 1_000_000), wp_enc_reference=300_000_000, enc_map_collisions=1_000_000,
)

#: The reduced set behind ``baseline``/``regress`` (about a minute with compilation).
REGRESS = dataclasses.replace(QUICK, name="regress")


def budget(name: str) -> Budget:
    return {"quick": QUICK, "full": FULL}[name]


@dataclasses.dataclass(frozen=True)
class Study:
    """A group of points charted together.

    ``kind`` says which chart draws it: ``alpha`` (Figs 2, 3), ``mass`` (Fig 4),
    ``histograms`` (Figs 5, 6), ``density`` (dilute-limit breakdown), ``relax``,
    ``frozen`` (frozen against exact rate), ``work_precision`` (DSMC against the theory:
    the Gaussian ansatz), ``work_precision_dilute`` (every method against the encounter
    limit), ``validity`` (contact against encounter DSMC over a scene plane), ``map``
    (stability of one method against its reference), ``encounter_map`` (the encounter
    solver's own cost and health).
    """

    name: str
    title: str
    kind: str
    points: tuple
    meta: dict = dataclasses.field(default_factory=dict)


def _dsmc(scene, b: Budget, collisions=None, **kw):
    return Point.make("dsmc", scene, collisions=collisions or b.dsmc_collisions,
                      replicas=b.dsmc_replicas, rate=kw.pop("rate", "exact"), **kw)


def _md(scene, b: Budget, collisions=None, **kw):
    return Point.make("md", scene, collisions=collisions or b.md_collisions, replicas=b.md_replicas,
                      walls="thermal", **kw)


def _theory(scene):
    # the theory does not depend on the density: one point per (alpha, m/M, I)
    return Point.make("theory", dataclasses.replace(scene, density=1.0))


def _enc(scene, b: Budget, collisions=None, **kw):
    """The encounter DSMC (the exact dilute limit). Its gammas do not depend on n L^2, which
    only sets its clock (time in units of 1/n): one point per (alpha, m/M, I) at n L^2 = 1."""
    return Point.make("dsmc", dataclasses.replace(scene, density=1.0), operator="encounter",
                      collisions=collisions or b.enc_collisions, replicas=kw.pop("replicas", b.enc_replicas), **kw)


#: The encounter DSMC at a quarter of the default collapse speed v_c = 0.01 sqrt(T/M): the
#: encounter map compares the two to show where v_c matters (a method name of its own,
#: registered by :mod:`validation.suite`, since points carry no v_c option).
SMALL_VC_METHOD = "dsmc_encounter_small_vc"
SMALL_COLLAPSE_SPEED = DEFAULT_COLLAPSE_SPEED / 4


def rung(point: Point) -> str:
    """The ladder rung a point belongs to: ``theory``, ``dsmc`` (contact), ``encounter``, ``md``."""
    if point.method == SMALL_VC_METHOD or (point.method == "dsmc" and point.opts.get("operator") == "encounter"):
        return "encounter"
    return point.method


def studies(b: Budget) -> list[Study]:
    """All studies of a validation run at budget ``b``."""
    out = []
    hist_alphas = (0.5, 0.9)
    for name, inertia, fig in (("fig2", 1 / 12, 2), ("fig3", 1 / 16, 3)):
        pts = []
        for a in b.alphas:
            s = Scene(restitution=a, mass_ratio=1.0, inertia=inertia, density=1.0)
            hist = inertia == 1 / 12 and a in hist_alphas
            pts += [_theory(s), _dsmc(s, b, histograms=hist or None), _enc(s, b),
                    _md(dataclasses.replace(s, density=b.md_density), b)]
        out.append(Study(name, f"Fig. {fig}: gamma_T, gamma_R against alpha (M = m, I = 1/{12 if fig == 2 else 16})",
                         "alpha", tuple(pts), {"inertia": inertia, "mass_ratio": 1.0}))
    pts = []
    for m in b.mass_ratios:
        s = Scene(restitution=0.9, mass_ratio=m, inertia=1 / 12, density=1.0)
        pts += [_theory(s), _dsmc(s, b), _enc(s, b), _md(dataclasses.replace(s, density=b.md_density), b)]
    out.append(Study("fig4", "Fig. 4: gamma_T, gamma_R against m/M (alpha = 0.9, I = 1/12)", "mass",
                     tuple(pts), {"restitution": 0.9, "inertia": 1 / 12}))
    pts = [_dsmc(Scene(restitution=a, inertia=1 / 12), b, histograms=True) for a in hist_alphas]
    pts += [_theory(Scene(restitution=a, inertia=1 / 12)) for a in hist_alphas]
    out.append(Study("fig56", "Figs. 5, 6: distributions of the normal velocity and of omega (DSMC)",
                     "histograms", tuple(pts), {"alphas": hist_alphas}))
    pts, configs = [], []
    for a in b.breakdown_alphas:
        for m in b.breakdown_needles:
            s = Scene(restitution=a, mass_ratio=m, inertia=1 / 12, density=1.0)
            ns = tuple(b.breakdown_densities or b.densities) if m == 1.0 else tuple(b.needle_densities)
            configs.append((a, m, ns))
            hist = (a in hist_alphas and m == 1.0) or None  # the same point as Fig. 2's
            pts += [_theory(s), _dsmc(s, b, histograms=hist), _enc(s, b)]
            pts += [_md(dataclasses.replace(s, density=n), b) for n in ns]
    out.append(Study("density", "Breakdown of the dilute limit: MD against the encounter limit as n L^2 grows",
                     "density", tuple(pts), {"alphas": b.breakdown_alphas, "configs": tuple(configs),
                                             "fit_max_density": b.fit_max_density}))
    s = Scene(restitution=0.5, mass_ratio=1.0, inertia=1 / 12, density=1.0)
    # the Boltzmann equation's clock runs at n: times are given as n t, each method's
    # scene converts them with its own density (the MD runs near the dilute limit)
    scaled = np.linspace(0.0, 6.0, b.relax_times)
    start = dict(gamma_T0=3.0, gamma_R0=0.2)
    md_scene = dataclasses.replace(s, density=b.md_density)
    # The theory's ODEs assume the needle's velocity distribution is isotropic (theta averaged
    # out, as in eq 9), which holds when the needle turns many times between collisions, i.e.
    # at low density. At n L^2 = 1 the axial velocity only relaxes through rotation and lags
    # (found by the DSMC): the DSMC runs at both densities so the report shows it.
    pts = [Point.make("theory", s, task="relax", times=tuple(scaled), **start),
           Point.make("dsmc", md_scene, task="relax", replicas=b.relax_replicas,
                      times=tuple(scaled / b.md_density), **start),
           Point.make("dsmc", s, task="relax", replicas=b.relax_replicas, times=tuple(scaled), **start),
           Point.make("md", md_scene, task="relax", replicas=b.relax_replicas,
                      times=tuple(scaled / b.md_density), **start),
           # the MD's dilute limit, on the MD's clock (the encounter operator's time unit is 1/n)
           Point.make("dsmc", md_scene, task="relax", operator="encounter", replicas=b.relax_replicas,
                      times=tuple(scaled / b.md_density), **start)]
    out.append(Study("relax", "Thermalisation in time from gamma_T = 3, gamma_R = 0.2 (alpha = 0.5, M = m)",
                     "relax", tuple(pts), start))
    pts = [_theory(Scene(restitution=0.5))]
    for n in b.densities:
        for rate in ("exact", "frozen"):
            pts.append(_dsmc(Scene(restitution=0.5, density=n), b, rate=rate))
    out.append(Study("frozen", "Frozen-rate DSMC (the paper's algorithm) against the exact one, by bath density",
                     "frozen", tuple(pts), {"restitution": 0.5}))
    s = Scene(restitution=0.5, mass_ratio=1.0, inertia=1 / 12, density=1.0)
    pts = [_theory(s), Point.make("dsmc", s, collisions=b.wp_reference, replicas=max(8, b.dsmc_replicas),
                                  rate="exact")]
    # repeats differ only by their ``repeat`` option, hence by their seeds
    pts += [_dsmc(s, b, collisions=c, rate=rate, repeat=k) for c in b.wp_dsmc for rate in ("exact", "frozen")
            for k in range(b.wp_repeats)]
    out.append(Study("work_precision", "Speed against accuracy, the Gaussian ansatz: theory and DSMC against "
                     "a high-precision contact DSMC (alpha = 0.5, M = m, I = 1/12)",
                     "work_precision", tuple(pts), {"reference_collisions": b.wp_reference}))
    # a dilute bath: every method against the truth the MD converges to, the encounter limit
    s = Scene(restitution=b.wp_dilute_alpha, mass_ratio=1.0, inertia=1 / 12, density=1.0)
    sd = dataclasses.replace(s, density=b.wp_dilute_density)
    pts = [_theory(s), _enc(s, b, collisions=b.wp_enc_reference, replicas=max(8, b.enc_replicas))]
    pts += [_dsmc(s, b, collisions=c, rate="exact", repeat=k) for c in b.wp_dilute_dsmc
            for k in range(b.wp_repeats)]
    pts += [_enc(s, b, collisions=c, repeat=k) for c in b.wp_enc for k in range(b.wp_repeats)]
    pts += [_md(sd, b, collisions=c, repeat=k) for c in b.wp_dilute_md for k in range(b.wp_repeats)]
    out.append(Study("work_precision_dilute", f"Speed against accuracy in a dilute bath (n L^2 = "
                     f"{b.wp_dilute_density:g}): every method against a high-precision encounter limit "
                     f"(alpha = {b.wp_dilute_alpha:g}, M = m, I = 1/12)", "work_precision_dilute", tuple(pts),
                     {"reference_collisions": b.wp_enc_reference, "density": b.wp_dilute_density,
                      "restitution": b.wp_dilute_alpha}))
    for axis, values in (("mass_ratio", b.validity_mass_ratios), ("inertia", b.validity_inertias)):
        pts = []
        for a in b.validity_alphas:
            for v in values:
                sv = Scene(restitution=a, **{axis: v})
                # a heavy needle relaxes slowly (long correlation times): more collisions there
                c = b.validity_collisions * (4 if sv.mass_ratio < 0.05 else 1)
                pts += [_dsmc(sv, b, collisions=c), _enc(sv, b, collisions=c)]
        out.append(Study(f"validity_{axis}", f"Where the paper's equation holds in the dilute limit: contact "
                         f"against encounter DSMC over (alpha, {'m/M' if axis == 'mass_ratio' else 'I/(M L^2)'})",
                         "validity", tuple(pts), {"axis": axis, "alphas": b.validity_alphas, "values": values}))
    for method in ("theory", "dsmc", "md"):
        for axis, values in (("mass_ratio", b.map_mass_ratios), ("density", b.map_densities)):
            pts = []
            for a in b.map_alphas:
                for v in values:
                    kw = {axis: v}
                    s = Scene(restitution=a, inertia=1 / 12, **kw)
                    if method == "theory":
                        pts.append(_theory(s))
                        pts.append(_dsmc(s, b, collisions=b.map_collisions))  # its reference
                    elif method == "dsmc":
                        pts.append(_dsmc(s, b, collisions=b.map_collisions))
                        pts.append(_theory(s))
                    else:
                        # the MD against its own dilute limit: green where it converges to it
                        if axis == "mass_ratio":
                            s = dataclasses.replace(s, density=b.md_density)
                        pts.append(_md(s, b, collisions=b.map_md_collisions, time_limit=b.map_time_limit))
                        pts.append(_enc(s, b, collisions=b.enc_map_collisions))
            out.append(Study(f"map_{method}_{axis}", f"Stability map of {method} over (alpha, "
                             f"{'m/M' if axis == 'mass_ratio' else 'n L^2'})", "map", tuple(pts),
                             {"method": method, "axis": axis, "alphas": b.map_alphas, "values": values,
                              "time_limit": b.map_time_limit if method == "md" else None}))
    pts = []
    for a in b.map_alphas:  # (default v_c, v_c / 4) pairs, alpha-major
        for m in b.map_mass_ratios:
            s = Scene(restitution=a, mass_ratio=m)
            pts += [_enc(s, b, collisions=b.enc_map_collisions),
                    Point.make(SMALL_VC_METHOD, s, collisions=b.enc_map_collisions, replicas=b.enc_replicas)]
    out.append(Study("map_encounter_mass_ratio", "The encounter solver over (alpha, m/M): cost per encounter, "
                     "contacts, capped encounters, and where v_c matters", "encounter_map", tuple(pts),
                     {"alphas": b.map_alphas, "values": b.map_mass_ratios, "small_vc": SMALL_COLLAPSE_SPEED}))
    return out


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
    """
    pts = [_theory(Scene(restitution=a)) for a in (0.1, 0.5, 0.9, 1.0)]
    pts += [_theory(Scene(restitution=0.9, mass_ratio=m, inertia=i)) for m in (0.1, 10.0) for i in (1 / 12, 1 / 16)]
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

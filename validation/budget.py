"""How much work each kind of validation point gets, and the points a study is made of.

A :class:`Budget` fixes the collisions, replicas and grids of every study: ``QUICK`` fits
in a few minutes on a laptop, ``FULL`` is the paper's 10^7 collisions per DSMC point, for a
workstation or a cluster. The point makers (:func:`theory_point`, :func:`dsmc_point`,
:func:`encounter_point`, :func:`md_point`) give every study the same points for the same
scene, so points shared by several studies (the same key) are computed once.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from needlebath.validation.points import ARRIVAL_FIELDS, Point

__all__ = ["Budget", "QUICK", "FULL", "budget", "theory_point", "dsmc_point", "encounter_point", "md_point",
           "fed_point"]


@dataclasses.dataclass(frozen=True)
class Budget:
    """How much work each kind of point gets.

    Collision counts are totals over replicas, after burn-in. Densities are n L^2; CPU times
    in seconds.

    Parameters
    ----------
    name : str
        The budget's name (``quick``, ``full``).
    dsmc_collisions, dsmc_replicas : int
        Collisions and replicas of the contact DSMC points of the paper figures and the
        density breakdown (:func:`dsmc_point`).
    md_collisions, md_replicas : int
        Collisions and replicas of the MD points of the paper figures and the density
        breakdown (:func:`md_point`).
    md_density : float
        The MD's bath density for the paper figures, the relaxation and the MD's map over
        m/M (near the dilute limit).
    alphas : tuple of float
        Restitutions of Figs 2 and 3.
    mass_ratios : tuple of float
        Mass ratios m/M of Fig 4 (alpha = 0.9).
    densities : tuple of float
        Densities of the frozen-rate study, and of the density breakdown at M = m when
        ``breakdown_densities`` is empty.
    breakdown_alphas : tuple of float
        Restitutions of the density breakdown.
    relax_replicas : int
        Ensemble size of each stochastic relaxation.
    relax_times : int
        Number of times on the relaxation grid.
    wp_dsmc : tuple of int
        Collisions per contact DSMC run of the Gaussian ansatz's work-precision levels.
    wp_md : tuple of int
        Collisions per MD run of a work-precision level; no study reads it (the dilute
        study's MD levels are ``wp_dilute_md``).
    wp_reference : int
        Collisions of the high-precision contact DSMC reference.
    map_collisions : int
        Collisions of the stability maps' contact DSMC points.
    map_md_collisions : int
        Collisions of the stability maps' MD points.
    map_alphas, map_mass_ratios, map_densities : tuple of float
        The stability maps' grids (also the encounter map's alphas and mass ratios).
    map_time_limit : float or None
        CPU seconds per MD map cell (None: no limit).
    wp_repeats : int
        Independent runs per work-precision level (RMS error).
    enc_collisions, enc_replicas : int
        Collisions and replicas of the encounter DSMC points of Figs 2-4 and the breakdown,
        and of the density study's fed points.
    breakdown_needles : tuple of float
        m/M of the breakdown: M = m, a heavy and a light needle.
    breakdown_densities : tuple of float
        MD densities at M = m (empty: ``densities``).
    needle_densities : tuple of float
        MD densities of the breakdown's other needles.
    fit_max_density : float
        The density slope is fitted over n L^2 <= this.
    validity_alphas, validity_mass_ratios, validity_inertias : tuple of float
        The validity planes' grids (inertias I/(M L^2)).
    validity_collisions : int
        Collisions of the contact and the encounter DSMC per validity cell (four times as
        many where m/M < 0.05).
    wp_dilute_density : float
        n L^2 of the MD in the dilute speed-accuracy study.
    wp_dilute_alpha : float
        Its restitution.
    wp_enc, wp_dilute_dsmc, wp_dilute_md : tuple of int
        Collisions per run of its encounter DSMC, contact DSMC and MD levels.
    wp_enc_reference : int
        Collisions of its high-precision encounter limit.
    enc_map_collisions : int
        Collisions of the encounter map's cells and of the MD map's encounter references.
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
    map_time_limit: float | None = None  # CPU seconds per MD map cell (None: no limit)
    wp_repeats: int = 3         # independent runs per work-precision level (RMS error)
    # --- the encounter rung (the exact dilute limit) ---
    enc_collisions: int = 1_000_000     # encounter DSMC points of Figs 2-4 and the breakdown
    enc_replicas: int = 8
    #: Replicas of the fed rung's points (their collisions are ``enc_collisions``): its own
    #: arrival measures are held to their targets by replica error bars, which need the
    #: degrees of freedom (with 8, a t of 7 degrees exceeds 3 in 2 % of the comparisons)
    fed_replicas: int = 32
    breakdown_needles: tuple = (1.0, 0.1, 10.0)  # m/M of the breakdown: M = m, a heavy and a light needle
    breakdown_densities: tuple = ()     # MD densities at M = m (empty: ``densities``)
    needle_densities: tuple = (0.1, 0.3, 1.0)  # MD densities of the heavy and light needles
    fit_max_density: float = 0.3        # the density slope is fitted over n L^2 <= this: the range over
    #                                     which benchmarks/density_law.py found the linear law adequate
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


# The full budget's log-spaced grids, written out: they enter the point keys, hence the seeds, and
# numpy.geomspace is not the same to the last bit on every CPU (its SIMD power on AVX-512 machines
# gives 0.037275937203149395 and 26.826957952797244, 1 ulp off). These are the bits it gave on the
# machines that computed the stored results (tests/test_budget_grids.py holds them to the exact grids
# to 1e-14; the key digests of tests/test_validation_studies.py pin them).
MASS_RATIOS_9 = (0.01, 0.03162277660168379, 0.1, 0.31622776601683794, 1.0, 3.1622776601683795, 10.0,
                 31.622776601683793, 100.0)
MASS_RATIOS_8 = (0.01, 0.0372759372031494, 0.13894954943731375, 0.517947467923121, 1.9306977288832496,
                 7.196856730011514, 26.826957952797247, 100.0)
DENSITIES_7 = (0.01, 0.03162277660168379, 0.1, 0.31622776601683794, 1.0, 3.1622776601683795, 10.0)
DENSITIES_8 = (0.01, 0.02682695795279726, 0.07196856730011521, 0.19306977288832497, 0.517947467923121,
               1.3894954943731375, 3.727593720314938, 10.0)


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
    mass_ratios=MASS_RATIOS_9,
    densities=DENSITIES_7, breakdown_alphas=(0.5, 0.9),
    relax_replicas=100_000, relax_times=41,  # limits.MAX_REPLICAS: the largest ensemble of one call
    wp_dsmc=(10_000, 100_000, 1_000_000, 10_000_000), wp_md=(10_000, 100_000, 1_000_000),
    wp_reference=1_000_000_000, map_collisions=1_000_000, map_md_collisions=100_000,
    map_alphas=tuple(np.round(np.linspace(0.0, 0.95, 8), 3)),
    map_mass_ratios=MASS_RATIOS_8,
    map_densities=DENSITIES_8,
    # fit_max_density: the M = m grid (10^(k/2)) has 0.316, within 5 % of the 0.3 the law was measured to
    enc_collisions=5_000_000, needle_densities=(0.01, 0.03, 0.1, 0.3, 1.0, 3.0), fit_max_density=0.32,
    validity_alphas=tuple(np.round(np.linspace(0.0, 0.95, 8), 3)) + (0.97, 0.99),
    validity_mass_ratios=MASS_RATIOS_9,
    validity_inertias=(1 / 48, 1 / 24, 1 / 16, 1 / 12, 1 / 8, 0.25, 0.5, 1.0), validity_collisions=2_000_000,
    wp_enc=(10_000, 100_000, 1_000_000, 10_000_000), wp_dilute_dsmc=(10_000, 100_000, 1_000_000, 10_000_000),
    wp_dilute_md=(10_000, 100_000, 1_000_000), wp_enc_reference=300_000_000, enc_map_collisions=1_000_000,
)


def budget(name: str) -> Budget:
    """The budget called ``quick`` or ``full``.

    Parameters
    ----------
    name : str
        ``quick`` or ``full``.

    Returns
    -------
    Budget
        :data:`QUICK` or :data:`FULL`.
    """
    return {"quick": QUICK, "full": FULL}[name]


def theory_point(scene) -> Point:
    """The theory on ``scene``; it does not depend on the density: one point per (alpha, m/M, I).

    Parameters
    ----------
    scene : Scene
        The scene; its density is set to n L^2 = 1.

    Returns
    -------
    Point
        The point, whose key (hence seed) follows from its method, scene and options.
    """
    return Point.make("theory", dataclasses.replace(scene, density=1.0))


def dsmc_point(scene, b: Budget, collisions=None, rate="exact", **options) -> Point:
    """The contact DSMC (the paper's equation) on ``scene`` at the budget's collisions and replicas.

    Parameters
    ----------
    scene : Scene
        The scene.
    b : Budget
        Gives the collisions and replicas.
    collisions : int, optional
        Collisions instead of the budget's.
    rate : str
        ``exact`` or the paper's ``frozen`` rate.
    **options
        Further options of :func:`needlebath.dsmc.run`.

    Returns
    -------
    Point
        The point, whose key (hence seed) follows from its method, scene and options.
    """
    return Point.make("dsmc", scene, collisions=collisions or b.dsmc_collisions, replicas=b.dsmc_replicas,
                      rate=rate, **options)


def encounter_point(scene, b: Budget, collisions=None, replicas=None, **options) -> Point:
    """The encounter DSMC (the exact dilute limit). Its gammas do not depend on n L^2, which
    only sets its clock (time in units of 1/n): one point per (alpha, m/M, I) at n L^2 = 1.

    Parameters
    ----------
    scene : Scene
        The scene; its density is set to n L^2 = 1.
    b : Budget
        Gives the collisions and replicas.
    collisions, replicas : int, optional
        Instead of the budget's.
    **options
        Further options of :func:`needlebath.dsmc.run`.

    Returns
    -------
    Point
        The point, whose key (hence seed) follows from its method, scene and options.
    """
    return Point.make("dsmc", dataclasses.replace(scene, density=1.0), operator="encounter",
                      collisions=collisions or b.enc_collisions, replicas=replicas or b.enc_replicas, **options)


def md_point(scene, b: Budget, collisions=None, **options) -> Point:
    """The MD with thermal walls on ``scene`` at the budget's collisions and replicas.

    Parameters
    ----------
    scene : Scene
        The scene, at its density n L^2.
    b : Budget
        Gives the collisions and replicas.
    collisions : int, optional
        Instead of the budget's.
    **options
        Further options of :func:`needlebath.explicit_md.run`.

    Returns
    -------
    Point
        The point, whose key (hence seed) follows from its method, scene and options.
    """
    return Point.make("md", scene, collisions=collisions or b.md_collisions, replicas=b.md_replicas,
                      walls="thermal", **options)


def fed_point(md: Point, arrivals, collisions: int, replicas: int) -> Point:
    """The fed encounter rung of an MD point: the encounter operator on the MD's scene (its
    density only sets the clock) fed ``arrivals`` (a :class:`needlebath.dsmc.Arrivals`, the
    MD record's measured arrivals). The arrivals are part of the key, so a point is computed
    again only when the MD's numbers change.

    Parameters
    ----------
    md : Point
        The MD point.
    arrivals : needlebath.dsmc.Arrivals
        The arrivals its record measured.
    collisions, replicas : int
        The fed run's budget.

    Returns
    -------
    Point
        The point, whose key (hence seed) follows from its method, scene and options.
    """
    return Point.make("dsmc", md.scene, operator="encounter", collisions=collisions, replicas=replicas,
                      arrivals=tuple(getattr(arrivals, f) for f in ARRIVAL_FIELDS))

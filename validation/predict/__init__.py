"""predict: gamma_T, gamma_R of any needle at a stated tolerance, from the cheapest rung that
is good enough.

Given a scene (alpha, m/M, I/(M L^2), n L^2) and a relative tolerance tau on both gammas,
:func:`predict` answers from the first of three sources whose total error bar (1 sigma,
relative) is within tau:

1. ``atlas``: the tabulated encounter limit (:class:`needlebath.validation.atlas.Atlas`, the
   exact dilute limit) plus the leading density correction a n (:class:`DensityLaw`). The
   error budget is the atlas' measured interpolation error (``excess_relative`` of its
   held-out scenes), the nodes' statistical error and n times the error of a. Needs
   n L^2 <= :data:`MAX_DENSITY` (where the linear law was measured to hold), a known slope,
   and (abs(a) + 2 err a) n <= tau abs(gamma) (a correction that might exceed the tolerance is one
   whose next order is not known to be negligible).
2. ``encounter``: an encounter DSMC run at the scene's needle, sized to tau by its
   work-precision law error = c N^-1/2 (:class:`WorkPrecision`), plus the density law as in 1.
3. ``md``: the event-driven MD at the scene itself (no density law), sized likewise.

Every stochastic run is a validation :class:`~needlebath.validation.points.Point`, split into
parts of at most :data:`PART_MAX` collisions whatever the workers, so the same seed gives the
same answer with any ``workers``. A run whose measured error bar misses its budget gets one
top-up sized by error ~ N^-1/2 from the measured error; the parts are pooled by inverse
variance (:func:`needlebath.validation.atlas.pool`).

The subpackage's modules: :mod:`~needlebath.validation.predict.tables` (the tolerance, the
density law, the work-precision law), :mod:`~needlebath.validation.predict.choice` (plans and the
answer) and :mod:`~needlebath.validation.predict.density_law` (the builder of the density law).
"""

from needlebath.validation.predict.tables import (ENCOUNTER_REPLICAS, GRID_INERTIA_BAND, MAX_DENSITY, OUTSIDE_FACTOR, SIZING_SAFETY,
                                                  DensityLaw, DensitySlopes, WorkPrecision, parse_tolerance,
                                                  work_precision_from_records)
from needlebath.validation.predict.choice import (ATLAS_CPU_ESTIMATE, ATLAS_FILE, MD_CPU_FACTOR, MD_ERROR_FACTOR,
                                                  MD_LOW_DENSITY, MD_LOW_DENSITY_FACTOR, MD_REPLICAS,
                                                  MD_SLOW_ALPHA, MD_SLOW_FACTOR, MIN_COLLISIONS, PART_MAX,
                                                  RUN_MARGIN, SOURCES, AtlasAnswer, Plan, Prediction, atlas_answer,
                                                  default_atlas, plan, predict, predict_many)
from needlebath.validation.predict.density_law import (BUILD_DENSITIES, DENSITY_LAW_NEEDLES,
                                                       build_density_law, density_law_from_records,
                                                       density_law_points)

__all__ = ["MAX_DENSITY", "GRID_INERTIA_BAND", "SOURCES", "ENCOUNTER_REPLICAS", "MD_REPLICAS", "MIN_COLLISIONS", "PART_MAX",
           "RUN_MARGIN", "SIZING_SAFETY", "MD_ERROR_FACTOR", "MD_CPU_FACTOR", "MD_SLOW_ALPHA", "MD_SLOW_FACTOR",
           "MD_LOW_DENSITY", "MD_LOW_DENSITY_FACTOR", "OUTSIDE_FACTOR", "ATLAS_CPU_ESTIMATE", "DensitySlopes",
           "DensityLaw", "WorkPrecision", "Plan", "Prediction", "AtlasAnswer", "parse_tolerance", "plan", "predict",
           "predict_many", "atlas_answer", "default_atlas", "ATLAS_FILE", "DENSITY_LAW_NEEDLES", "work_precision_from_records", "density_law_points", "density_law_from_records",
           "build_density_law", "BUILD_DENSITIES"]

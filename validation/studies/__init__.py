"""The studies of a validation report, one module each, found and ordered by this registry.

A study module defines

- ``ORDER``: its place in the report (sections appear in increasing ORDER);
- ``SUMMARY``: the top-level keys of ``results.json`` it fills, each with its value when
  the study has nothing to say (``{}`` for none);
- ``studies(budget) -> list[Study]``: its points at a budget (one module may make several
  studies, e.g. Figs 2 and 3);
- ``analyse(study, get) -> Analysis``: the numbers, from the records alone (``get(point)``
  is the point's record or None);
- ``render(study, analysis) -> Rendering``: the charts, tables and captions, from the
  analysis alone;
- optionally ``followups(study, get) -> list[Point]``: points that depend on the records of
  the study's own points (the density study's fed encounter points, fed the arrivals its MD
  points measured). The suite runs them as a second phase, through the same results file
  (resumable, seeded by their keys), and adds them to the study's points.

A new study is one new module in this package: :func:`registry` imports every module here
whose name does not start with an underscore.
"""

from __future__ import annotations

import dataclasses
import importlib
import pkgutil
from functools import lru_cache

__all__ = ["Study", "Analysis", "Rendering", "registry", "all_studies"]


@dataclasses.dataclass(frozen=True)
class Study:
    """A group of points charted together.

    ``kind`` names the chart in ``results.json`` (``alpha``, ``mass``, ``histograms``,
    ``density``, ``relax``, ``frozen``, ``work_precision``, ``work_precision_dilute``,
    ``validity``, ``map``, ``encounter_map``, ``atlas_check``); ``meta`` holds what its analysis needs to know
    beyond the points (axes, grids, the reference's collisions).

    Parameters
    ----------
    name : str
        The study's name, unique in a report (its figures' and entries' name).
    title : str
        Its title in the report.
    kind : str
        The chart it is, as above.
    points : tuple of Point
        The points it needs.
    meta : dict
        What its analysis needs beyond the points.
    """

    name: str
    title: str
    kind: str
    points: tuple
    meta: dict = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class Analysis:
    """The numbers of one study.

    Attributes
    ----------
    numbers : dict
        What its rendering draws and tabulates.
    ladder : list of dict
        Scenes judged along the ladder, each ``{"scene", "recs", "cells"}``: the scene dict,
        ``{rung: record}`` and the verdict table's row (:func:`validation.ladder.verdict_cells`).
    summary : dict
        Values of top-level ``results.json`` keys (dicts are merged over studies).
    record : dict
        Extra keys of this study's entry in ``results.json["studies"]``.
    headline : str or None
        One line for the report's verdict section.
    notes : list of str
        Lines for the ``notes`` of ``results.json`` (what the study could not do, and why).
    """

    numbers: dict = dataclasses.field(default_factory=dict)
    ladder: list = dataclasses.field(default_factory=list)
    summary: dict = dataclasses.field(default_factory=dict)
    record: dict = dataclasses.field(default_factory=dict)
    headline: str | None = None
    notes: list = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class Rendering:
    """A study's part of the report: paragraphs, tables (validation.report.Table) and figures.

    Parameters
    ----------
    text : list of str
        Paragraphs.
    tables : list of Table
        Tables (:class:`validation.report.Table`).
    figures : list of Figure
        Figures (:class:`validation.report.Figure`).
    """

    text: list = dataclasses.field(default_factory=list)
    tables: list = dataclasses.field(default_factory=list)
    figures: list = dataclasses.field(default_factory=list)


@lru_cache(maxsize=None)
def registry() -> tuple:
    """Every study module of this package, in report order (their ORDER)."""
    modules = [importlib.import_module(f"{__name__}.{info.name}") for info in pkgutil.iter_modules(__path__)
               if not info.name.startswith("_")]
    return tuple(sorted(modules, key=lambda m: m.ORDER))


def all_studies(budget) -> list:
    """(module, study) for every study of every module at ``budget``, in report order.

    Parameters
    ----------
    budget : Budget
        The report's budget (:class:`needlebath.validation.budget.Budget`).

    Returns
    -------
    list of tuple
        (study module, :class:`Study`) pairs, modules in their ``ORDER``.
    """
    return [(module, st) for module in registry() for st in module.studies(budget)]

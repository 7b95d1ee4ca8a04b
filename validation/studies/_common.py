"""What several studies share: reading records, and the short texts of numbers in tables."""

from __future__ import annotations

import math

from needlebath.validation.ladder import is_ok


def diagnostic(rec, key):
    """A record's diagnostic ``key`` (at the top level or under ``diagnostics``; an Estimate's value)."""
    if not rec:
        return None
    for where in (rec, rec.get("diagnostics") or {}):
        v = where.get(key)
        if isinstance(v, dict):
            v = v.get("value")
        if v is not None:
            return v
    return None


def num(x) -> str:
    """Four significant figures, ``-`` for none."""
    return "-" if x is None else f"{x:.4g}"


def pm(v, e, fmt=".4f") -> str:
    """``v ± e`` (``v`` alone without an error bar, ``-`` for none)."""
    if v is None or not math.isfinite(v):
        return "-"
    return f"{v:{fmt}} ± {e:{fmt}}" if e else f"{v:{fmt}}"


def cpu_seconds(rec) -> float:
    """The CPU seconds a record cost (its wall seconds when it has no CPU time)."""
    return rec.get("cpu_seconds") or rec.get("wall_seconds") or 0.0


def paired(points, get, ncols):
    """(point, its partner) records of a map laid out as pairs, alpha-major: yields (i, j, a, b)."""
    pts = list(points)
    for idx in range(0, len(pts), 2):
        cell = idx // 2
        yield cell // ncols, cell % ncols, get(pts[idx]), get(pts[idx + 1])


def repeats(st, get, reference, label) -> dict:
    """Records of a speed-against-accuracy study by level: ``(label(point), collisions)`` -> the
    records of its independent repeats (those with a result), the reference point left out."""
    levels = {}
    for p in st.points:
        if p is reference:
            continue
        r = get(p)
        if is_ok(r):
            levels.setdefault((label(p), p.opts.get("collisions", 0)), []).append(r)
    return levels


def cell_notes(alphas, values, preset) -> list:
    """A map's note grid (rows alpha, columns ``values``), with ``preset`` {(i, j): text} filled in."""
    notes = [[""] * len(values) for _ in alphas]
    for (i, j), text in preset.items():
        notes[i][j] = text
    return notes

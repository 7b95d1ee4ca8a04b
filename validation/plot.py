"""Plots of sweep and points files: any fields against any scene parameter, as error-bar curves.

Reads the JSON Lines files that ``needlebath sweep --resume`` and ``needlebath validate``
(``OUT/points.jsonl``) write, or the JSON of ``sweep --json`` (``{"points": [...]}``). A
field is named as in the records (``gamma_T``, ``collision_frequency``, ``wall_seconds``),
as a scene field (``restitution``, ``mass_ratio``, ``inertia``, ``density``; ``alpha`` is
``restitution``) or as a method option (``collisions``, ``operator``, ``rate``, ...); a
field ``q`` is drawn with the error bar ``q_err`` when the records have one.

Log axes: the records do not say how a grid was written, so a ``:log`` grid is recognised
by its spacing. The x axis is logarithmic when its values are positive, at least three,
and geometrically but not linearly spaced (ratios of neighbours equal to 1e-6), as
``start:stop:count:log`` makes them.

Drawing only (matplotlib, Agg backend); :func:`curves` takes ``ax=None`` and returns the Axes.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from needlebath.scene import InputError  # noqa: E402

__all__ = ["load_points", "field_names", "value", "curves", "save", "is_geometric", "FORMATS", "ALIASES"]

#: Output formats of :func:`save`.
FORMATS = ("png", "svg", "pdf")
#: Names accepted for scene fields.
ALIASES = {"alpha": "restitution", "m/M": "mass_ratio", "I": "inertia", "n": "density"}
_SCENE = ("restitution", "mass_ratio", "inertia", "density", "temperature")
_LABELS = {"restitution": "normal restitution alpha", "mass_ratio": "mass ratio m/M",
           "inertia": "inertia I/(M L^2)", "density": "bath density n L^2",
           "gamma_T": "gamma_T = <M v^2>/(2T)", "gamma_R": "gamma_R = <I omega^2>/T"}
#: Fields that tell one curve from another by default (those that vary among the records).
_GROUPING = ("method", "task") + _SCENE


def load_points(path) -> list[dict]:
    """Records of a points file: JSON Lines (one record a line) or JSON ``{"points": [...]}``.

    A last line cut short by an interruption is skipped; any other unreadable line is an
    InputError naming the line.

    Parameters
    ----------
    path : str or os.PathLike
        The points or sweep file.

    Returns
    -------
    list of dict
        The records (entries that are not JSON objects left out).

    Raises
    ------
    InputError
        For a path that is not a readable file, an unreadable line, or a file without records.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path} is not a file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read {path}: {getattr(exc, 'strerror', None) or exc}") from None
    stripped = text.lstrip()
    if stripped.startswith("{") and "\n{" not in stripped.rstrip():
        try:  # one JSON object: sweep --json, or a single record
            data = json.loads(text)
            recs = data["points"] if isinstance(data, dict) and "points" in data else [data]
            if isinstance(recs, list):
                return _check_records(path, recs)
        except ValueError:
            pass  # perhaps one JSON line: read it as JSON Lines below
    lines = text.splitlines()
    recs = []
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            recs.append(json.loads(line))
        except ValueError:
            if number == len(lines) and not text.endswith("\n"):
                break  # a line cut short by an interruption
            raise InputError(f"{path}, line {number}: not JSON") from None
    return _check_records(path, recs)


def _check_records(path, recs):
    recs = [r for r in recs if isinstance(r, dict)]
    if not recs:
        raise InputError(f"{path} holds no points")
    return recs


def value(rec: dict, name: str):
    """The value of field ``name`` in a record (scene and options included), or None.

    Parameters
    ----------
    rec : dict
        A record.
    name : str
        A scene field (or an alias of :data:`ALIASES`), a top-level field, a method option or
        a parameter, looked up in that order.

    Returns
    -------
    object or None
        The field's value; None when the record has no such field.
    """
    name = ALIASES.get(name, name)
    if name in _SCENE:
        return (rec.get("scene") or {}).get(name)
    if name in rec:
        return rec[name]
    opts = rec.get("options") or {}
    if name in opts:
        return opts[name]
    return (rec.get("parameters") or {}).get(name)


def _scalar(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def field_names(recs: list[dict]) -> list[str]:
    """Every numeric field some record has (scene, top level, options), sorted.

    Parameters
    ----------
    recs : list of dict
        Records.

    Returns
    -------
    list of str
        The names of the scene fields, top-level fields (error bars ``*_err`` aside) and
        options whose value is a number in some record.
    """
    names = set()
    for r in recs:
        names.update(k for k, v in (r.get("scene") or {}).items() if _scalar(v))
        names.update(k for k, v in r.items() if _scalar(v) and not k.endswith("_err"))
        names.update(k for k, v in (r.get("options") or {}).items() if _scalar(v))
    return sorted(names)


def _label_value(v):
    return f"{v:g}" if _scalar(v) else str(v)


def is_geometric(xs) -> bool:
    """True for >= 3 positive values spaced geometrically and not linearly (a ``:log`` grid).

    Parameters
    ----------
    xs : iterable of float or None
        The values (None ignored, repeated values counted once).

    Returns
    -------
    bool
        Whether the distinct values are at least three, positive, with neighbour ratios equal
        to a relative 1e-6 and differences not equal.
    """
    x = np.unique(np.asarray([v for v in xs if v is not None], dtype=float))
    if len(x) < 3 or np.any(x <= 0):
        return False
    ratios = x[1:] / x[:-1]
    diffs = np.diff(x)
    geometric = np.allclose(ratios, ratios[0], rtol=1e-6)
    linear = np.allclose(diffs, diffs[0], rtol=1e-6)
    return bool(geometric and not linear)


def curves(recs: list[dict], x: str, ys: list[str], *, by: list[str] | None = None, xscale: str = "auto",
           ax=None, title: str | None = None):
    """Draw ``ys`` against ``x`` with error bars, one curve per group of records; returns the Axes.

    Records whose ``x`` or ``y`` is missing or not a finite number (failed points, relaxation
    curves) are left out.

    Parameters
    ----------
    recs : list of dict
        Sweep records (:func:`load_points`).
    x : str
        Field on the horizontal axis (``alpha``, ``mass_ratio``, ...).
    ys : list of str
        Fields to draw; ``q_err`` is the error bar of ``q`` (one standard error).
    by : list of str, optional
        Fields whose values tell the curves apart (``method``, ``operator``, ``density``).
        Default: every grouping field (method, task, scene fields, options) that varies
        among the records, other than ``x``.
    xscale : {"auto", "linear", "log"}
        ``auto``: logarithmic for a geometric grid (:func:`is_geometric`).
    ax : matplotlib Axes, optional
        Axes to draw on (a new figure when None).
    title : str, optional
        The panel's title.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.

    Raises
    ------
    InputError
        One line, listing the fields present, for a field no record has; or when no record
        has finite values of ``x`` and ``ys``.
    """
    present = field_names(recs)
    names = set(present) | set(ALIASES)
    groupable = set(present) | set(_GROUPING) | {k for r in recs for k in (r.get("options") or {})}
    bad = [f for f in [x, *ys] if f not in names]
    bad_by = [f for f in (by or []) if f not in groupable and f not in ALIASES]
    if bad or bad_by:
        extra = sorted(groupable - set(present))
        raise InputError(f"no field {', '.join(repr(b) for b in bad + bad_by)} in the points; fields present: "
                         f"{', '.join(present)}" + (f"; and for --by: {', '.join(extra)}" if bad_by else ""))
    xk = ALIASES.get(x, x)
    if by is None:
        candidates = list(_GROUPING) + sorted({k for r in recs for k in (r.get("options") or {})})
        by = [f for f in dict.fromkeys(candidates) if f != xk
              and len({json.dumps(value(r, f), sort_keys=True) for r in recs}) > 1]
    groups: dict[tuple, list[dict]] = {}
    for r in recs:
        groups.setdefault(tuple(json.dumps(value(r, f), sort_keys=True) for f in by), []).append(r)
    own_figure = ax is None
    if own_figure:
        _, ax = plt.subplots(figsize=(6.4, 4.4))
    markers = "osD^vP*X"
    drawn = 0
    xs_all = []
    for gi, (gkey, members) in enumerate(sorted(groups.items())):
        label_g = ", ".join(f"{ALIASES.get(f, f)}={_label_value(json.loads(k))}" for f, k in zip(by, gkey))
        color = f"C{gi % 10}"
        for yi, y in enumerate(ys):
            pts = []
            for r in members:
                xv, yv, ev = value(r, xk), value(r, y), value(r, f"{y}_err")
                if _scalar(xv) and _scalar(yv) and math.isfinite(xv) and math.isfinite(yv):
                    pts.append((xv, yv, ev if _scalar(ev) and math.isfinite(ev) else 0.0))
            if not pts:
                continue
            pts.sort()
            px, py, pe = (np.array(c, dtype=float) for c in zip(*pts))
            xs_all += list(px)
            label = y if not label_g else f"{y} ({label_g})"
            ax.errorbar(px, py, yerr=pe if np.any(pe > 0) else None, color=color, marker=markers[yi % len(markers)],
                        ms=4, lw=1.1, capsize=2.5, mfc=color if yi == 0 else "white", label=label)
            drawn += 1
    if not drawn:
        if own_figure:
            plt.close(ax.figure)  # nothing to show: do not leave an empty figure open
        raise InputError(f"no point has finite values of {x} and {', '.join(ys)}")
    if xscale == "log" or (xscale == "auto" and is_geometric(xs_all)):
        ax.set_xscale("log")
    ax.set_xlabel(_LABELS.get(xk, xk))
    ax.set_ylabel(_LABELS.get(ys[0], ys[0]) if len(ys) == 1 else ", ".join(ys))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def save(ax, path, fmt: str | None = None) -> Path:
    """Write the Axes' figure to ``path`` as png, svg or pdf (``fmt``, or the file's suffix).

    The figure is closed afterwards.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        An Axes of the figure.
    path : str or os.PathLike
        The output file.
    fmt : str, optional
        One of :data:`FORMATS`; default the file's suffix, or png without one.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    InputError
        For an unknown format or a file that cannot be written.
    """
    path = Path(path)
    fmt = fmt or path.suffix.lstrip(".").lower() or "png"
    if fmt not in FORMATS:
        raise InputError(f"format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    try:
        ax.figure.savefig(path, format=fmt, dpi=130, bbox_inches="tight")
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
    finally:
        plt.close(ax.figure)
    return path

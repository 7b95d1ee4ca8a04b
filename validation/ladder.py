"""The ladder of methods and its statistics: each rung against the rung before it.

====  ==========================================  =============================================
rung  method                                      drops, compared with the rung before
====  ==========================================  =============================================
1     ``theory`` (contact operator, Gaussian      -
      ansatz)
2     ``dsmc``, operator ``contact`` (exact for   the Gaussian ansatz
      the paper's equation)
3     ``dsmc``, operator ``encounter`` (exact     the single-contact collision (recollisions,
      dilute limit)                               chatter, sliding with the same point)
4     ``md`` at bath density n (the physical      the dilute limit (depletion, cold
      system)                                     neighbourhood, overlapping encounters)
====  ==========================================  =============================================

Each neighbouring pair therefore measures one approximation, and the report names a cause
for a gap only through the pair that isolates it (:data:`PAIRS`); the three differences add
up to the theory-to-MD gap (:func:`attribute`). Everything here works on records (the flat
dicts of :func:`needlebath.result.record`): :func:`compare` two of them, judge a scene
(:func:`verdict`, :func:`pair_cell`), lay a study's judged scenes out as the verdict figure's
grid (:func:`verdict_matrix`), split a gap (:func:`attribute`), fit the leading density
correction (:func:`density_slope`), and the one-line texts of those numbers.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from needlebath.validation.points import RUNGS

__all__ = ["K_AGREE", "RUNGS", "RUNG_LABEL", "PAIRS", "PAIR_KEY", "PAIR_TITLE", "ONE_PERCENT", "QUANTITIES",
           "VERDICT_HEADER", "VERDICT_TITLES", "DENSITY_PARTS", "is_ok", "compare", "value_text",
           "scene_label", "pair_cell", "verdict", "verdict_cells", "VerdictCell", "VerdictColumn", "VerdictMatrix",
           "difference_cell", "verdict_matrix", "split_density", "split_carrier", "attribute", "attribution_text", "density_slope", "pair_counts", "study_summary"]

#: Agreement threshold in combined error bars for verdicts and maps.
K_AGREE = 3.0
RUNG_LABEL = {"theory": "theory", "dsmc": "contact DSMC", "encounter": "encounter DSMC", "md": "MD",
              "fed": "fed encounter DSMC", "overlap": "overlap-only MD"}
#: Neighbouring rungs (upper, lower) and the one approximation their difference measures.
PAIRS = (("dsmc", "theory", "Gaussian ansatz"), ("encounter", "dsmc", "recollisions"),
         ("md", "encounter", "density"))
#: The verdict table's column (and results.json key) of each pair.
PAIR_KEY = {"Gaussian ansatz": "DSMC − theory", "recollisions": "encounter − DSMC", "density": "MD − encounter"}
PAIR_TITLE = {"Gaussian ansatz": "Gaussian ansatz (DSMC − theory)",
              "recollisions": "recollisions (encounter − contact DSMC)",
              "density": "density (MD − encounter)"}
#: Relative departure that the dilute-limit breakdown and the validity map look for.
ONE_PERCENT = 0.01
#: The two temperatures and their short names in the report.
QUANTITIES = (("gamma_T", "γT"), ("gamma_R", "γR"))


def is_ok(rec) -> bool:
    """Whether a record holds a result (status ok and a gamma_T).

    Parameters
    ----------
    rec : dict or None
        A record (:func:`needlebath.result.record`); a record without ``status`` counts as ok.

    Returns
    -------
    bool
        False for None, a failed record, or one whose ``gamma_T`` is None.
    """
    return rec is not None and rec.get("status", "ok") == "ok" and rec.get("gamma_T") is not None


def compare(a: dict, b: dict, quantity: str):
    """Difference of two records in one quantity, with its combined error bar.

    Parameters
    ----------
    a, b : dict
        Records holding ``quantity`` and, optionally, ``quantity + "_err"`` (a missing or
        None error counts as 0).
    quantity : str
        The field compared, e.g. ``gamma_T`` or ``gamma_R``.

    Returns
    -------
    tuple of float
        (a - b, combined error hypot(err_a, err_b), deviation (a - b) / error in error bars
        (0 for 0 ± 0, ±inf for a nonzero difference with no error), relative difference
        (a - b) / b, NaN when b is 0).
    """
    x, y = a[quantity], b[quantity]
    ex, ey = a.get(f"{quantity}_err") or 0.0, b.get(f"{quantity}_err") or 0.0
    err = math.hypot(ex, ey)
    diff = x - y
    return diff, err, _sigma(diff, err), diff / y if y else math.nan


def _sigma(diff, err) -> float:
    """A difference in units of its error bar (0 for 0 ± 0, ±inf for a nonzero one with no error)."""
    return diff / err if err > 0 else (0.0 if diff == 0 else math.copysign(math.inf, diff))


def value_text(rec, q) -> str:
    """``value ± error`` of a record's quantity, or why there is none.

    Parameters
    ----------
    rec : dict or None
        A record.
    q : str
        The quantity, e.g. ``gamma_T``.

    Returns
    -------
    str
        ``"0.9876 ± 0.0012"`` (the value alone when the error is 0 or missing), ``"-"`` for no
        record, ``"failed (<failure>)"`` for a record without a result.
    """
    if not is_ok(rec):
        return "-" if rec is None else f"failed ({rec.get('failure')})"
    e = rec.get(f"{q}_err") or 0.0
    return f"{rec[q]:.4f}" if e == 0 else f"{rec[q]:.4f} ± {e:.4f}"


def scene_label(s: dict, density=False) -> str:
    """``alpha=0.5, m/M=1, I=1/12`` (and the density when ``density``).

    Parameters
    ----------
    s : dict
        The scene's fields: ``restitution``, ``mass_ratio``, ``inertia`` (the needle's reduced
        moment of inertia, I / (M L^2)) and, when ``density``, ``density`` (n L^2).
    density : bool
        Whether to append ``nL²=...``.

    Returns
    -------
    str
        The label; inertias 1/12, 1/16, 1/48, 1/24 are written as fractions.
    """
    lab = f"alpha={s['restitution']:g}, m/M={s['mass_ratio']:g}, I={_frac(s['inertia'])}"
    return lab + (f", nL²={s['density']:g}" if density else "")


def _frac(i):
    """1/12, 1/16, 1/48, 1/24 as fractions, any other inertia as a number."""
    for d in (12, 16, 48, 24):
        if abs(i - 1 / d) < 1e-12:
            return f"1/{d}"
    return f"{i:.4g}"


_LABEL = {"theory": "theory", "dsmc": "DSMC", "encounter": "encounter", "md": "MD"}


def pair_cell(upper: dict | None, lower: dict | None, k: float = K_AGREE) -> str:
    """One verdict cell: upper − lower for γT and γR, in % of lower and in combined error bars.

    ``"agree within k=3: γT +0.12% (+1.3σ), γR -0.05% (-0.4σ)"`` when both are within k
    error bars, ``"differ: ..."`` otherwise, ``"-"`` when either record is missing.

    Parameters
    ----------
    upper, lower : dict or None
        Records of the upper and the lower rung of a pair (:data:`PAIRS`).
    k : float
        Agreement threshold in combined error bars.

    Returns
    -------
    str
        The cell's text.
    """
    if not (is_ok(upper) and is_ok(lower)):
        return "-"
    parts, worst = [], 0.0
    for q, name in QUANTITIES:
        diff, err, dev, rel = compare(upper, lower, q)
        parts.append(f"{name} {100 * rel:+.2f}% ({dev:+.1f}σ)")
        worst = max(worst, abs(dev))
    head = f"agree within k={k:g}" if worst <= k else "differ"
    return f"{head}: " + ", ".join(parts)


def verdict(recs: dict, k: float = K_AGREE):
    """Agreement along the ladder on one scene: (text, worst deviation in error bars).

    Only neighbouring rungs are compared (:data:`PAIRS`), since each such pair differs by one
    approximation; pairs with a zero combined error bar are skipped.

    Parameters
    ----------
    recs : dict
        Rung (``theory``, ``dsmc``, ``encounter``, ``md``) -> record, None when not run.
    k : float
        Agreement threshold in combined error bars.

    Returns
    -------
    tuple of (str, float)
        ``"agree (k=3; worst 1.2σ)"`` or ``"differ: ..."`` naming up to two pairs beyond k
        (with the rungs missing appended), and the largest abs(deviation) over the compared
        pairs and quantities; ``("no comparison possible ...", nan)`` when no pair can be
        compared.
    """
    pairs = []
    for hi, lo, name in PAIRS:
        a, b = recs.get(hi), recs.get(lo)
        if not (is_ok(a) and is_ok(b)):
            continue
        for q, qname in QUANTITIES:
            diff, err, dev, rel = compare(a, b, q)
            if err > 0:
                pairs.append((abs(dev), f"{_LABEL[hi]} − {_LABEL[lo]} {qname} {100 * rel:+.2f}% ({dev:+.1f}σ)"))
    missing = [m for m in recs if not is_ok(recs[m])]
    if not pairs:
        return "no comparison possible" + (f" ({', '.join(missing)} missing)" if missing else ""), math.nan
    worst = max(pairs)
    tail = f"; {', '.join(missing)} missing" if missing else ""
    if worst[0] <= k:
        return f"agree (k={k:g}; worst {worst[0]:.1f}σ){tail}", worst[0]
    bad = [p for p in sorted(pairs, reverse=True) if p[0] > k]
    return "differ: " + "; ".join(p[1] for p in bad[:2]) + (f" (+{len(bad) - 2} more)" if len(bad) > 2 else "") + tail, worst[0]


def attribute(scene_recs: list, quantity: str, *, align: bool = False, k: float = K_AGREE) -> dict | None:
    """Split the theory-to-MD gap of one or more scenes into the three approximations.

    Parameters
    ----------
    scene_recs : list of dict
        One ``{rung: record}`` per scene, with all four rungs. A record shared by several
        scenes (the same dict object, e.g. one encounter limit for many MD densities) is
        one random variable: the error propagation accounts for the correlation.
    quantity : str
        ``gamma_T`` or ``gamma_R``.
    align : bool
        For a summary over scenes: keep only the scenes whose own gap MD − theory exceeds
        ``k`` error bars, and count each scene's differences with the sign of its gap, so
        that gaps of opposite signs add up instead of cancelling (``total`` is then the sum
        of the abs(gaps); the shares still add up to 1).
    k : float
        Threshold in combined error bars of a scene's gap, used with ``align``.

    Returns
    -------
    dict or None
        ``total`` = sum over scenes of (MD − theory), ``total_err``, ``total_rel`` (in units
        of the summed theory values), and ``parts``: for each pair of :data:`PAIRS`,
        ``diff`` (summed upper − lower), ``err``, and ``share`` = diff / total with
        ``share_err`` (linear propagation with the full Jacobian over the distinct records).
        The three diffs add up to ``total`` exactly, so the shares add up to 1. None when a
        rung is missing in any scene, or (with ``align``) no scene has a gap beyond ``k``.
    """
    if not scene_recs:
        return None
    index, values, errors = {}, [], []

    def idx(rec):
        if id(rec) not in index:
            index[id(rec)] = len(values)
            values.append(float(rec[quantity]))
            errors.append(float(rec.get(f"{quantity}_err") or 0.0))
        return index[id(rec)]

    rows, signs = [], []
    for recs in scene_recs:
        if not all(is_ok(recs.get(r)) for r in RUNGS):
            return None
        if align:
            gap = recs["md"][quantity] - recs["theory"][quantity]
            gap_err = math.hypot(recs["md"].get(f"{quantity}_err") or 0.0, recs["theory"].get(f"{quantity}_err") or 0.0)
            if not abs(gap) > k * gap_err:
                continue
            signs.append(math.copysign(1.0, gap))
        else:
            signs.append(1.0)
        rows.append([idx(recs[r]) for r in RUNGS])
    if not rows:
        return None
    x, s = np.array(values), np.array(errors)
    n = len(x)
    # gradients of the summed differences d_i = sum_s sign_s (x[rung i+1] - x[rung i]) and of the total
    grad_d = np.zeros((3, n))
    grad_t = np.zeros(n)
    ref = 0.0
    for row, sign in zip(rows, signs):
        for i in range(3):
            grad_d[i, row[i + 1]] += sign
            grad_d[i, row[i]] -= sign
        grad_t[row[3]] += sign
        grad_t[row[0]] -= sign
        ref += x[row[0]]
    d = grad_d @ x
    total = float(grad_t @ x)
    total_err = float(np.sqrt(np.sum((grad_t * s) ** 2)))
    parts = []
    for i, (hi, lo, name) in enumerate(PAIRS):
        if total != 0:
            g = grad_d[i] / total - d[i] * grad_t / total ** 2
            share, share_err = float(d[i] / total), float(np.sqrt(np.sum((g * s) ** 2)))
        else:
            share = share_err = math.nan
        parts.append({"approximation": name, "pair": PAIR_KEY[name], "diff": float(d[i]),
                      "err": float(np.sqrt(np.sum((grad_d[i] * s) ** 2))), "share": share, "share_err": share_err})
    return {"quantity": quantity, "scenes": len(rows), "aligned": align, "total": total, "total_err": total_err,
            "total_rel": total / ref if ref else math.nan, "total_sigma": total / total_err if total_err > 0 else math.inf,
            "parts": parts}


def attribution_text(att, k=K_AGREE, of=None) -> str:
    """The one-line text of :func:`attribute`'s split.

    ``"MD − theory −7.00% (−14.0σ): Gaussian ansatz 3 ± 2 %, recollisions 60 ± 5 %, density
    37 ± 6 %"``; for an aligned split, the mean abs(gap) over the scenes with a gap beyond k.

    Parameters
    ----------
    att : dict or None
        The result of :func:`attribute`.
    k : float
        Agreement threshold in combined error bars: a single gap within it is not attributed.
    of : int or None
        For an aligned split, the number of scenes it was taken from.

    Returns
    -------
    str
        The text; ``"-"`` for no split, or, when ``of`` is given, that no scene has a gap
        beyond k.
    """
    if att is None:
        return "-" if of is None else f"no scene with |MD − theory| beyond k={k:g}"
    if att["aligned"]:
        head = (f"mean |MD − theory| {100 * att['total_rel']:.2f}% over {att['scenes']} of {of} scenes with a gap "
                f"beyond k={k:g}")
        return head + ": " + ", ".join(f"{p['approximation']} {100 * p['share']:.0f} ± {100 * p['share_err']:.0f} %"
                                       for p in att["parts"])
    head = f"MD − theory {100 * att['total_rel']:+.2f}% ({att['total_sigma']:+.1f}σ)"
    if not abs(att["total_sigma"]) > k:
        return head + f": within k={k:g}, nothing to attribute"
    return head + ": " + ", ".join(f"{p['approximation']} {100 * p['share']:.0f} ± {100 * p['share_err']:.0f} %"
                                   for p in att["parts"])


def density_slope(densities, values, errors, limit: float, limit_err: float, n_max: float) -> dict | None:
    """The leading density correction: weighted least squares of y = y0 + c n.

    The data are the MD values at the densities n L^2 <= ``n_max`` and the encounter limit,
    taken as the point n = 0 with its own error bar (so the common error of the limit enters
    the fit once, not once per density).

    Parameters
    ----------
    densities : sequence of float
        The MD bath densities n L^2.
    values, errors : sequence of float
        The MD values of the quantity at those densities and their error bars.
    limit, limit_err : float
        The encounter (dilute) limit and its error bar, the point at n = 0.
    n_max : float
        The largest density n L^2 taken into the fit.

    Returns
    -------
    dict or None
        ``slope`` c (per unit n L^2) and ``slope_err``, ``intercept`` y0 and
        ``intercept_err``, ``intercept_minus_limit`` (y0 - limit in error bars of that
        difference: the limit is one of the fitted points, Cov(y0, limit) = Var(y0), so
        Var(y0 - limit) = limit_err^2 - Var(y0)),
        ``chi2``, ``dof``, the ``densities`` used and ``n_max``. None with fewer than one MD
        density, or a zero error bar.
    """
    n = [0.0] + [float(d) for d, v, e in zip(densities, values, errors) if d <= n_max]
    y = [float(limit)] + [float(v) for d, v, e in zip(densities, values, errors) if d <= n_max]
    s = [float(limit_err)] + [float(e) for d, v, e in zip(densities, values, errors) if d <= n_max]
    if len(n) < 2 or not all(e > 0 and math.isfinite(e) for e in s):
        return None
    n, y, w = np.array(n), np.array(y), 1.0 / np.array(s) ** 2
    A = np.stack([np.ones_like(n), n], axis=1)
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    beta = cov @ (A.T @ (w * y))
    chi2 = float(np.sum(w * (y - A @ beta) ** 2))
    return {"slope": float(beta[1]), "slope_err": float(math.sqrt(cov[1, 1])), "intercept": float(beta[0]),
            "intercept_err": float(math.sqrt(cov[0, 0])), "chi2": chi2, "dof": len(n) - 2,
            "densities": [float(v) for v in n[1:]], "n_max": float(n_max),
            "intercept_minus_limit": float((beta[0] - limit) / math.sqrt(max(limit_err ** 2 - cov[0, 0], 1e-300)))}


VERDICT_HEADER = ["scene", "theory γT", "theory γR", "DSMC γT", "DSMC γR", "encounter γT", "encounter γR",
                  "MD γT", "MD γR", "DSMC − theory", "encounter − DSMC", "MD − encounter", "verdict"]
#: The same columns as shown in the report (the pairs named for the approximation they measure).
VERDICT_TITLES = VERDICT_HEADER[:9] + [PAIR_TITLE[n] for _, _, n in PAIRS] + ["verdict"]


def verdict_cells(scene: dict, recs: dict, density: bool = False) -> list:
    """One row of the verdict table: the scene, each rung's values, each pair's cell, the verdict.

    Parameters
    ----------
    scene : dict
        The scene's fields (:func:`scene_label`).
    recs : dict
        Rung -> record (None when not run).
    density : bool
        Whether the scene's label shows the bath density.

    Returns
    -------
    list of str
        The cells in the order of :data:`VERDICT_HEADER`.
    """
    text, _ = verdict(recs)
    return ([scene_label(scene, density)] + [value_text(recs.get(m), q) for m in RUNGS for q, _ in QUANTITIES]
            + [pair_cell(recs.get(hi), recs.get(lo)) for hi, lo, _ in PAIRS] + [text])


#: The two parts of MD − encounter that a density study may carry (a row's ``split``): the effect of
#: the changed bath the needle meets, and what is left of the difference.
#: The parts of MD − encounter the verdict figure draws (:func:`split_density`): the mean
#: arrivals (bath), the overlapping encounters (overlap), and what neither carries
#: (correlation); remainder = overlap + correlation.
DENSITY_PARTS = ("bath", "overlap", "correlation")


class VerdictCell(NamedTuple):
    """One cell of the verdict figure: one difference between neighbouring rungs, one quantity."""

    value: float    #: upper − lower, in % of the lower rung's value (NaN when missing)
    err: float      #: its combined error bar, in the same % (NaN when missing)
    sigma: float    #: value / err: the difference in combined error bars (±inf for a zero error bar)
    within: bool    #: abs(sigma) <= k: no difference resolved at k combined error bars
    missing: str    #: why the cell holds no difference (``"no MD"``, ``"MD failed"``); empty when it does


class VerdictColumn(NamedTuple):
    """One column of the verdict figure: a neighbouring pair of rungs (:data:`PAIRS`) and a quantity."""

    quantity: str        #: ``gamma_T`` or ``gamma_R``
    approximation: str   #: the approximation the pair measures (a name of :data:`PAIRS`)
    parts: tuple         #: sub-columns (:data:`DENSITY_PARTS` for a split density column), () for one
    title: str           #: the column's header (:data:`PAIR_TITLE`)


@dataclasses.dataclass(frozen=True)
class VerdictMatrix:
    """A study's judged scenes as a grid: scenes down, pairs of rungs across (per quantity).

    ``cells[i][j]`` is a tuple of :class:`VerdictCell` for scene ``i`` and column ``j``: one
    cell that fills the column, or, when the column has ``parts`` and the scene carries a
    split, one cell per part in the order of ``parts``.
    """

    scenes: tuple     #: one label per scene, top to bottom
    columns: tuple    #: :class:`VerdictColumn` per column, left to right (quantities grouped)
    cells: tuple      #: ``cells[i][j]``: tuple of :class:`VerdictCell`
    k: float = K_AGREE  #: the agreement threshold of ``within``, in combined error bars
    breaks: tuple = ()  #: rows that start a new needle, when a needle has several rows (MD densities)


def _absent(rec, r) -> str:
    """Why rung ``r``'s record holds no result ('' when it does)."""
    if is_ok(rec):
        return ""
    return f"no {RUNG_LABEL[r]}" if rec is None else f"{RUNG_LABEL[r]} failed"


def _cell(diff, err, ref, k) -> VerdictCell:
    """A difference ``diff`` ± ``err`` (in gamma) as a cell in % of the reference value ``ref``."""
    sigma = _sigma(diff, err)
    return VerdictCell(100 * diff / ref, 100 * err / abs(ref), sigma, abs(sigma) <= k, "")


def _gap(why) -> VerdictCell:
    return VerdictCell(math.nan, math.nan, math.nan, False, why)


def difference_cell(upper, lower, quantity: str, upper_rung: str, lower_rung: str,
                    k: float = K_AGREE) -> VerdictCell:
    """upper − lower for ``quantity`` as a verdict-figure cell (% of lower, combined error bars).

    Parameters
    ----------
    upper, lower : dict or None
        Records of the upper and the lower rung.
    quantity : str
        ``gamma_T`` or ``gamma_R``.
    upper_rung, lower_rung : str
        The rungs' names (keys of :data:`RUNG_LABEL`), for the text of a missing cell.
    k : float
        Agreement threshold in combined error bars.

    Returns
    -------
    VerdictCell
        The difference; an empty cell (NaN, with ``missing`` saying why) when a record holds
        no result or the lower value is 0.
    """
    why = _absent(upper, upper_rung) or _absent(lower, lower_rung)
    if why:
        return _gap(why)
    if not lower[quantity]:
        return _gap(f"{RUNG_LABEL[lower_rung]} {quantity} = 0")
    diff, err, _, _ = compare(upper, lower, quantity)
    return _cell(diff, err, lower[quantity], k)


def _part_cells(split, encounter, quantity, k) -> tuple:
    """The split density cells of one scene: each part's difference in gamma, in % of the encounter value."""
    out = []
    for part in DENSITY_PARTS:
        entry = (split.get(part) or {}).get(quantity)
        if not is_ok(encounter):
            out.append(_gap(_absent(encounter, "encounter")))
        elif entry is None or entry.get("value") is None:
            out.append(_gap(f"no {part}"))
        elif not encounter[quantity]:
            out.append(_gap(f"encounter {quantity} = 0"))
        else:
            out.append(_cell(float(entry["value"]), float(entry.get("err") or 0.0), encounter[quantity], k))
    return tuple(out)


def split_density(md: dict, encounter: dict, fed: dict, input_err: dict, overlap: dict | None = None) -> dict | None:
    """MD − encounter split at the fed encounter rung and the overlap-only MD, in differences
    of gamma.

    The four rungs form a 2 x 2, returns off/on x overlaps off/on: the encounter limit (off,
    off), the fed rung (the returns' mean arrivals, no overlaps), the overlap-only MD (no
    returns, overlaps) and the MD (both). The parts:

    * ``total`` = MD − encounter;
    * ``bath`` = fed − encounter: what the changed arrivals do, each encounter still alone;
    * ``overlap`` = overlap-only MD − encounter: the overlapping encounters alone;
    * ``correlation`` = MD − overlap-only MD − bath: what neither the overlaps nor the mean
      arrivals carry (the returning points' correlation with the needle, the cold wake,
      depletion beyond the mean arrivals, and their interplay with the overlaps);
    * ``remainder`` = MD − fed = overlap + correlation.

    bath + overlap + correlation = total, and bath + remainder = total, in value (to
    rounding). Errors: the records' statistical errors as independent (separate runs), the
    fed value's with its inherited error from the inputs taken as independent of the MD's
    gamma error: err(total) = hypot(MD, enc), err(bath) = hypot(fed, input, enc),
    err(remainder) = hypot(MD, fed, input), err(overlap) = hypot(ovl, enc), err(correlation)
    = hypot(MD, ovl, fed, input, enc) (correlation = MD − ovl − fed + enc). The parts share
    records, so their errors do not add in quadrature to the total's.

    Parameters
    ----------
    md : dict
        The MD record at the bath density.
    encounter : dict
        The encounter DSMC record (the dilute limit).
    fed : dict
        The fed encounter DSMC record (fed the MD's arrivals).
    input_err : dict
        Quantity -> the fed value's error inherited from its inputs
        (:func:`needlebath.dsmc.arrivals.input_error`).
    overlap : dict or None
        The overlap-only MD record; without it ``overlap`` and ``correlation`` are None.

    Returns
    -------
    dict or None
        ``{part: {quantity: {"value", "err"}}}`` for ``total``, ``remainder`` and
        :data:`DENSITY_PARTS`, over ``gamma_T`` and ``gamma_R``. None when the MD, encounter
        or fed record holds no result.
    """
    if not (is_ok(md) and is_ok(encounter) and is_ok(fed)):
        return None
    with_overlap = is_ok(overlap)
    out = {"total": {}, "bath": {}, "remainder": {}, "overlap": {} if with_overlap else None,
           "correlation": {} if with_overlap else None}
    for q, _ in QUANTITIES:
        x_md, x_enc, x_fed = md[q], encounter[q], fed[q]
        e_md, e_enc = md.get(f"{q}_err") or 0.0, encounter.get(f"{q}_err") or 0.0
        e_fed = math.hypot(fed.get(f"{q}_err") or 0.0, input_err.get(q) or 0.0)
        out["total"][q] = {"value": x_md - x_enc, "err": math.hypot(e_md, e_enc)}
        out["bath"][q] = {"value": x_fed - x_enc, "err": math.hypot(e_fed, e_enc)}
        out["remainder"][q] = {"value": x_md - x_fed, "err": math.hypot(e_md, e_fed)}
        if with_overlap:
            x_ovl, e_ovl = overlap[q], overlap.get(f"{q}_err") or 0.0
            ov = x_ovl - x_enc
            out["overlap"][q] = {"value": ov, "err": math.hypot(e_ovl, e_enc)}
            out["correlation"][q] = {"value": (x_md - x_enc) - (x_fed - x_enc) - ov,
                                     "err": math.sqrt(e_md ** 2 + e_ovl ** 2 + e_fed ** 2 + e_enc ** 2)}
    return out


def split_carrier(split: dict, quantity: str, k: float = K_AGREE) -> str:
    """Which part of MD − encounter carries the gap in ``quantity``.

    Of the parts of :data:`DENSITY_PARTS` present (or ``bath`` and ``remainder`` when the
    split has no overlap part) that are resolved, abs(value) beyond ``k`` of its own error
    bars, the one with the largest abs(value).

    Parameters
    ----------
    split : dict
        A split of :func:`split_density`.
    quantity : str
        ``gamma_T`` or ``gamma_R``.
    k : float
        Resolution threshold in error bars.

    Returns
    -------
    str
        The part's name, or ``"neither resolved"`` when no part is resolved.
    """
    parts = {p: split[p][quantity] for p in DENSITY_PARTS if split.get(p)}
    if "overlap" not in parts:  # no overlap-only MD: the remainder is one part
        parts["remainder"] = split["remainder"][quantity]
    resolved = [p for p, e in parts.items() if abs(e["value"]) > k * e["err"]]
    if not resolved:
        return "neither resolved"
    return max(resolved, key=lambda p: abs(parts[p]["value"]))


def verdict_matrix(rows, k: float = K_AGREE) -> VerdictMatrix:
    """The grid the verdict figure draws from a study's judged scenes.

    Parameters
    ----------
    rows : list of dict
        The study's ladder rows, each ``{"scene", "recs", "cells"}`` (``Analysis.ladder``;
        the label is the verdict table's scene cell), optionally with ``split``:
        ``{"bath": {"gamma_T": {"value", "err"}, "gamma_R": {...}}, "remainder": {...}}``,
        the parts of MD − encounter as differences in gamma.
    k : float
        Agreement threshold in combined error bars.

    Returns
    -------
    VerdictMatrix
        Rows: the scenes in the order given, with ``breaks`` where a new needle starts (when a
        needle has several rows, e.g. the MD at several densities). Columns: for gamma_T then
        gamma_R, each pair of :data:`PAIRS` (upper − lower in % of the lower rung). The density
        column has the sub-columns :data:`DENSITY_PARTS` (in % of the encounter value) when any
        scene carries a split; a scene without one then fills the column with its whole
        MD − encounter.
    """
    split = any(row.get("split") for row in rows)
    columns = tuple(VerdictColumn(q, name, DENSITY_PARTS if split and hi == "md" else (), PAIR_TITLE[name])
                    for q, _ in QUANTITIES for hi, lo, name in PAIRS)
    rungs = {name: (hi, lo) for hi, lo, name in PAIRS}
    grid = []
    for row in rows:
        recs, line = row["recs"], []
        for col in columns:
            hi, lo = rungs[col.approximation]
            if col.parts and row.get("split"):
                line.append(_part_cells(row["split"], recs.get("encounter"), col.quantity, k))
            else:
                line.append((difference_cell(recs.get(hi), recs.get(lo), col.quantity, hi, lo, k),))
        grid.append(tuple(line))
    labels = tuple(row["cells"][0] if row.get("cells") else scene_label(row["scene"]) for row in rows)
    needles = [tuple(sorted((key, v) for key, v in row["scene"].items() if key != "density")) for row in rows]
    breaks = tuple(i for i in range(1, len(rows)) if needles[i] != needles[i - 1])
    if len(breaks) == len(rows) - 1:  # one row per needle: nothing to group
        breaks = ()
    return VerdictMatrix(labels, columns, tuple(grid), k, breaks)


def pair_counts(rows):
    """Per pair: (scenes within k, scenes judged), each distinct pair of records counted once.

    A scene is within when both γT and γR agree within :data:`K_AGREE` combined error bars.

    Parameters
    ----------
    rows : list of dict
        Ladder rows, each with ``recs``: rung -> record.

    Returns
    -------
    dict
        Approximation name of :data:`PAIRS` -> (scenes within k, scenes judged).
    """
    out = {}
    for hi, lo, name in PAIRS:
        seen, agree, judged = set(), 0, 0
        for row in rows:
            a, b = row["recs"].get(hi), row["recs"].get(lo)
            if not (is_ok(a) and is_ok(b)):
                continue
            ident = (id(a), id(b))
            if ident in seen:
                continue
            seen.add(ident)
            judged += 1
            agree += all(abs(compare(a, b, q)[2]) <= K_AGREE for q, _ in QUANTITIES)
        out[name] = (agree, judged)
    return out


def study_summary(rows):
    """Per study: agreement of each pair, and how the theory-to-MD gap splits.

    Parameters
    ----------
    rows : list of dict
        Ladder rows of all studies, each with ``study`` (its name) and ``recs``: rung ->
        record.

    Returns
    -------
    tuple of (list, dict)
        The summary table (per study: name, number of rows, ``"a of n"`` per pair, the
        aligned attribution text of γT and γR), and the same numbers per study:
        ``pairs_within_k`` and, per quantity, the aligned :func:`attribute` over the rows with
        all four rungs.
    """
    table, numbers = [], {}
    for study in dict.fromkeys(r["study"] for r in rows):
        sr = [r for r in rows if r["study"] == study]
        counts = pair_counts(sr)
        cells = [study, str(len(sr))]
        for _, _, name in PAIRS:
            a, n = counts[name]
            cells.append(f"{a} of {n}" if n else "-")
        numbers[study] = {"pairs_within_k": {n: list(c) for n, c in counts.items()}}
        for q, _ in QUANTITIES:
            complete = [r["recs"] for r in sr if all(is_ok(r["recs"].get(x)) for x in RUNGS)]
            att = attribute(complete, q, align=True)
            numbers[study][q] = att
            cells.append(attribution_text(att, of=len(complete)) if complete else "-")
        table.append(cells)
    return table, numbers

"""The tensor-product cubic interpolating spline of the atlas, in numpy alone.

The atlas interpolates its ratios limit / theory on a rectilinear grid by the tensor product of
cubic B-splines with not-a-knot end conditions: the spline of
``scipy.interpolate.RegularGridInterpolator(..., method="cubic")``, and of
``scipy.interpolate.make_interp_spline(x, y, k=3)`` along each axis. It is written here so that
an answer of ``needlebath predict`` needs no scipy import (about 0.2 s, more than the answer
itself) and costs one vectorised evaluation: the coefficients are computed once, when the atlas is
read, the evaluation of a query is 4^3 products per value.

The coefficients of a tensor-product interpolant separate: if A_k is the collocation matrix of
axis k (A_k[i, j] = B_j(x_i), the B-spline basis at the nodes), the coefficients are the node
values with A_k^-1 applied along each axis in turn (de Boor, *A Practical Guide to Splines*,
ch. XVII). Each axis has at most a few tens of nodes, so A_k^-1 is formed densely.

A query is evaluated from the four B-splines that do not vanish at it on each axis (de Boor's
recursion, ch. X) and the 4 x 4 x 4 block of coefficients they multiply.
"""

from __future__ import annotations

import numpy as np

__all__ = ["not_a_knot_knots", "basis", "TensorSpline"]

#: Spline degree (cubic).
DEGREE = 3


def not_a_knot_knots(x: np.ndarray) -> np.ndarray:
    """The knots of the not-a-knot cubic interpolant through the sites ``x``.

    The end knots are repeated 4 times and the interior knots are the sites less the second and
    the second-to-last (the "not-a-knot" condition: the third derivative is continuous there),
    as ``scipy.interpolate.make_interp_spline(x, y, k=3)`` chooses them. With 2 or 3 sites
    the interpolant is of degree 1 or 2: :class:`TensorSpline` then lowers the degree of that axis.

    Parameters
    ----------
    x : numpy.ndarray
        At least 4 increasing sites, shape (n,).

    Returns
    -------
    numpy.ndarray
        n + 4 knots.
    """
    x = np.asarray(x, dtype=float)
    return np.concatenate([np.repeat(x[0], DEGREE + 1), x[2:-2], np.repeat(x[-1], DEGREE + 1)])


def basis(t: np.ndarray, x: np.ndarray, k: int = DEGREE) -> tuple[np.ndarray, np.ndarray]:
    """The k + 1 B-splines of degree k on knots ``t`` that do not vanish at each of ``x``.

    de Boor's recursion: B_{j,0} = 1 on [t_j, t_j+1), and
    B_{j,r}(x) = (x - t_j) / (t_{j+r} - t_j) B_{j,r-1}(x) + (t_{j+r+1} - x) / (t_{j+r+1} - t_{j+1}) B_{j+1,r-1}(x),
    written for the k + 1 non-zero ones only. A point on the last knot belongs to the last
    interval (the spline is continuous there), as in scipy.

    Parameters
    ----------
    t : numpy.ndarray
        Knots, with k + 1 repeated at each end.
    x : numpy.ndarray
        Points within [t_k, t_{n}], shape (m,).
    k : int
        Degree.

    Returns
    -------
    first : numpy.ndarray
        Shape (m,), ints: the index of the first of the non-zero B-splines at each point.
    values : numpy.ndarray
        Shape (m, k + 1): B_{first + r}(x) for r = 0..k.
    """
    x = np.asarray(x, dtype=float)
    n = len(t) - k - 1  # number of B-splines
    # the knot interval [t_mu, t_mu+1) holding x, mu in [k, n - 1]
    mu = np.clip(np.searchsorted(t, x, side="right") - 1, k, n - 1)
    if len(x) <= _SCALAR:
        return mu - k, np.array([_basis_at(t, float(xj), int(mj), k) for xj, mj in zip(x, mu)]).reshape(len(x), k + 1)
    values = np.zeros((len(x), k + 1))
    values[:, 0] = 1.0
    for r in range(1, k + 1):
        saved = np.zeros(len(x))
        for s in range(r):
            right = t[mu + s + 1]
            left = t[mu + s + 1 - r]
            term = values[:, s] / (right - left)
            values[:, s] = saved + (right - x) * term
            saved = (x - left) * term
        values[:, r] = saved
    return mu - k, values


#: Up to this many points :func:`basis` runs the recursion on Python floats (the same operations
#: in the same order, hence the same bits): for one query it is several times faster than numpy.
_SCALAR = 4


def _basis_at(t, x: float, mu: int, k: int) -> list:
    """:func:`basis` at one point x in the knot interval mu, on Python floats."""
    values = [1.0] + [0.0] * k
    for r in range(1, k + 1):
        saved = 0.0
        for s in range(r):
            right = float(t[mu + s + 1])
            left = float(t[mu + s + 1 - r])
            term = values[s] / (right - left)
            values[s] = saved + (right - x) * term
            saved = (x - left) * term
        values[r] = saved
    return values


class TensorSpline:
    """The tensor-product interpolating spline of values on a rectilinear grid: cubic with
    not-a-knot ends, or multilinear.

    Parameters
    ----------
    axes : sequence of numpy.ndarray
        The d grid axes, each increasing, with at least 2 sites (an axis with 2 or 3 sites is
        interpolated with degree 1 or 2, the not-a-knot spline's degree there).
    values : numpy.ndarray
        Shape (n_1, ..., n_d) or (n_1, ..., n_d, q): q values interpolated together.
    degree : int
        3 (cubic, not-a-knot) or 1 (multilinear).
    """

    def __init__(self, axes, values, degree: int = DEGREE):
        if degree not in (1, DEGREE):
            raise ValueError(f"degree must be 1 or {DEGREE}, got {degree!r}")
        self.axes = tuple(np.asarray(a, dtype=float) for a in axes)
        values = np.asarray(values, dtype=float)
        d = len(self.axes)
        self.trailing = values.shape[d:]
        self.degrees = tuple(min(degree, len(a) - 1) for a in self.axes)
        self.knots = tuple(_knots(a, k) for a, k in zip(self.axes, self.degrees))
        coef = values
        for ax, (a, t, k) in enumerate(zip(self.axes, self.knots, self.degrees)):
            first, b = basis(t, a, k)
            colloc = np.zeros((len(a), len(a)))
            for r in range(k + 1):
                colloc[np.arange(len(a)), first + r] = b[:, r]
            coef = np.moveaxis(np.tensordot(np.linalg.inv(colloc), np.moveaxis(coef, ax, 0), axes=1), 0, ax)
        self.coefficients = coef

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """The spline at points, shape (m, d) -> (m,) + the values' trailing shape.

        Parameters
        ----------
        points : numpy.ndarray
            Shape (m, d), within the grid (not checked: the caller clips).

        Returns
        -------
        numpy.ndarray
            The interpolated values.
        """
        points = np.asarray(points, dtype=float)
        first, b = zip(*(basis(t, points[:, n], k) for n, (t, k) in enumerate(zip(self.knots, self.degrees))))
        # the (k+1)^d coefficients that multiply non-zero B-splines, gathered at once, then contracted
        d = len(self.axes)
        index = tuple((f[:, None] + np.arange(k + 1)).reshape((-1,) + (1,) * n + (k + 1,) + (1,) * (d - n - 1))
                      for n, (f, k) in enumerate(zip(first, self.degrees)))
        block = self.coefficients[index]  # (m, k+1, ..., k+1) + trailing
        for bn in b:  # contract one axis at a time: the leading B-spline axis of the block
            block = np.einsum("mi,mi...->m...", bn, block)
        return block


def _knots(x: np.ndarray, k: int) -> np.ndarray:
    """The knots of the interpolant of degree k through the sites x: not-a-knot for k = 3
    (:func:`not_a_knot_knots`), the sites themselves for k = 1 (the piecewise-linear
    interpolant), and for k = 2 on 3 sites the quadratic through them."""
    if k == DEGREE:
        return not_a_knot_knots(x)
    if k == 1:
        return np.concatenate([[x[0]], x, [x[-1]]])
    if k == 2 and len(x) == 3:
        return np.concatenate([np.repeat(x[0], 3), np.repeat(x[-1], 3)])
    raise ValueError(f"no interpolant of degree {k} on {len(x)} sites")

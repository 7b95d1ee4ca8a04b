"""The atlas' spline (numpy alone) against scipy's: the same interpolant to round-off."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator, make_interp_spline
from scipy.sparse.linalg import spsolve

from needlebath.validation.spline import TensorSpline, basis, not_a_knot_knots


@pytest.mark.parametrize("shape", [(14, 9, 4), (4, 4, 4), (14, 6, 7), (5, 8)])
def test_cubic_is_scipys_not_a_knot_tensor_spline(shape):
    rng = np.random.default_rng(sum(shape))
    axes = [np.cumsum(0.2 + rng.random(n)) for n in shape]
    values = rng.random(shape + (2,))
    ours = TensorSpline(axes, values)
    ref = RegularGridInterpolator(axes, values, method="cubic", solver=spsolve)
    q = np.stack([a[0] + (a[-1] - a[0]) * rng.random(3000) for a in axes], axis=-1)
    q[:2] = [[a[0] for a in axes], [a[-1] for a in axes]]  # the corners
    assert np.abs(ours(q) - ref(q)).max() < 1e-12
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
    assert np.abs(ours(nodes) - values.reshape(-1, 2)).max() < 1e-13  # through the nodes
    # one query or many: the same interpolant (the scalar basis path against the numpy one; not
    # held to the bit, which would hold this CPU's summation order in einsum to every other's)
    assert np.allclose(ours(q[:3]), ours(q)[:3], rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("shape", [(3, 2, 5), (2, 2, 2), (14, 9, 4)])
def test_linear_is_scipys_multilinear(shape):
    rng = np.random.default_rng(7)
    axes = [np.cumsum(0.1 + rng.random(n)) for n in shape]
    values = rng.random(shape + (2,))
    ref = RegularGridInterpolator(axes, values, method="linear")
    q = np.stack([a[0] + (a[-1] - a[0]) * rng.random(1000) for a in axes], axis=-1)
    assert np.abs(TensorSpline(axes, values, degree=1)(q) - ref(q)).max() < 1e-14


def test_basis_is_scipys_bspline_basis_and_sums_to_one():
    x = np.array([0.0, 0.3, 0.5, 1.1, 1.7, 2.0, 2.8])
    t = not_a_knot_knots(x)
    y = np.random.default_rng(1).random(len(x))
    spline = make_interp_spline(x, y, k=3)
    assert np.array_equal(t, spline.t)
    pts = np.linspace(0.0, 2.8, 57)
    first, b = basis(t, pts)
    assert np.allclose(b.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    got = np.array([np.dot(b[j], spline.c[first[j]:first[j] + 4]) for j in range(len(pts))])
    assert np.abs(got - spline(pts)).max() < 1e-13


def test_bad_degree_is_refused():
    with pytest.raises(ValueError, match="degree"):
        TensorSpline([np.arange(4.0)], np.arange(4.0), degree=2)

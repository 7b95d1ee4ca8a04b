"""The written-out log-spaced grids of the budgets and the atlas are the geometric grids.

They enter point keys (hence seeds), so they are literals, the bits numpy.geomspace gave on the
machines that computed the stored results, rather than numpy.geomspace itself, whose SIMD power
differs by 1 ulp on some CPUs (AVX-512). Their exact bits are pinned by the key digests
(tests/test_validation_studies.py, the atlas' points); here each literal is held to the exact
geometric grid (Python's decimal at 50 digits) to 1e-14, so that a mistyped digit fails.
"""

from __future__ import annotations


from decimal import Decimal, getcontext

import pytest

from needlebath.validation import atlas, budget


def _geomspace_50_digits(start: str, stop: str, n: int) -> tuple:
    getcontext().prec = 50
    a, b = Decimal(start), Decimal(stop)
    ratio = (b / a) ** (Decimal(1) / Decimal(n - 1))
    return tuple(float(a * ratio ** k) for k in range(n))


@pytest.mark.parametrize("values, start, stop", [
    (budget.MASS_RATIOS_9, "0.01", "100"), (budget.MASS_RATIOS_8, "0.01", "100"),
    (budget.DENSITIES_7, "0.01", "10"), (budget.DENSITIES_8, "0.01", "10"),
    (atlas.MASS_RATIOS, "0.01", "100"), (atlas.INERTIAS, "0.0625", "1"), (atlas.REFINED_INERTIAS, "0.0625", "1"),
])
def test_grid_literals_are_the_geometric_grids(values, start, stop):
    exact = _geomspace_50_digits(start, stop, len(values))
    assert len(values) == len(exact)
    for v, x in zip(values, exact):
        assert abs(v - x) <= 1e-14 * x, (v, x)  # geomspace goes through log10 and back: a few ulp


def test_the_budgets_use_them():
    assert budget.FULL.mass_ratios == budget.MASS_RATIOS_9 == budget.FULL.validity_mass_ratios
    assert budget.FULL.map_mass_ratios == budget.MASS_RATIOS_8
    assert budget.FULL.densities == budget.DENSITIES_7 and budget.FULL.map_densities == budget.DENSITIES_8
    assert atlas.REFINED_INERTIAS[::2] == atlas.INERTIAS


def test_the_command_line_log_grid_gives_the_same_bits_on_every_cpu():
    from needlebath.cli.args import geometric_grid, grid
    assert tuple(geometric_grid(0.01, 100.0, 8)) == budget.MASS_RATIOS_8  # 1 ulp off with AVX-512 geomspace
    assert tuple(geometric_grid(0.01, 10.0, 8)) == budget.DENSITIES_8
    assert tuple(grid("0.01:100:9:log")) == budget.MASS_RATIOS_9
    assert list(geometric_grid(0.5, 3.0, 1)) == [0.5]

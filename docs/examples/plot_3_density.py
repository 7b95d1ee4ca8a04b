"""
The density correction
======================

The explicit MD (rung 4) is the physical system at bath density n; the encounter DSMC
(rung 3) is its exact dilute limit n -> 0. Here the MD runs at a few n L^2 against that
limit (a band of one error bar), at alpha = 0.5 and m/M = 1.

The budgets are small (1.5e4 MD collisions a density, 2 replicas; a few seconds each after
the kernels compile), so only the trend shows: ``benchmarks/density_law.py`` measures the
law of the correction at 1e3 times this budget.
"""

import matplotlib.pyplot as plt

from needlebath import Scene, dsmc, explicit_md

densities = [0.1, 0.3, 1.0]
limit = dsmc.run(Scene(0.5, density=1.0), 100_000, replicas=2, seed=1, operator="encounter")
md = [explicit_md.run(Scene(0.5, density=n), 15_000, replicas=2, seed=1) for n in densities]

fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharex=True)
for ax, quantity in zip(axes, ("gamma_T", "gamma_R")):
    e = getattr(limit, quantity)
    ax.axhspan(e.value - e.error, e.value + e.error, color="0.8", label="encounter limit (n -> 0)")
    values = [getattr(r, quantity) for r in md]
    ax.errorbar(densities, [v.value for v in values], yerr=[v.error for v in values], fmt="o",
                capsize=3, label="MD")
    ax.set_xscale("log")
    ax.set_xlabel("bath density n L^2")
    ax.set_ylabel(quantity)
axes[0].legend()
fig.tight_layout()

"""
The ladder at Fig. 2's scenes
=============================

The needle's temperature ratios gamma_T = <M v^2>/(2T) and gamma_R = <I omega^2>/T over
the restitution alpha, for a homogeneous needle (I = M L^2/12) as heavy as a bath point
(m/M = 1), by the first three rungs of the ladder: the Gaussian theory (eqs 14-17, a
line), the exact DSMC of the paper's equation (contact operator) and the DSMC of the
whole two-body encounter (the exact dilute limit of the explicit bath).

The budgets here are small (4e4 collisions a point, 2 replicas; a few seconds in all),
so the error bars are wide; ``needlebath validate --full`` runs the paper's precision.
The gap between the contact and the encounter points is the recollision rung: what the
paper's single-contact collision leaves out.
"""

import matplotlib.pyplot as plt
import numpy as np

from needlebath import Scene, dsmc, theory

alphas_line = np.linspace(0.0, 1.0, 101)
line = theory.solve_grid(alphas_line, mass_ratio=1.0, inertia=1 / 12)

alphas = [0.1, 0.3, 0.5, 0.7, 0.9]
runs = {operator: [dsmc.run(Scene(a, mass_ratio=1.0, inertia=1 / 12), 40_000, replicas=2, seed=1,
                            operator=operator) for a in alphas]
        for operator in ("contact", "encounter")}

fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharex=True)
for ax, quantity in zip(axes, ("gamma_T", "gamma_R")):
    ax.plot(alphas_line, line[quantity], "k-", label="theory (Gaussian ansatz)")
    for (operator, results), marker in zip(runs.items(), ("o", "s")):
        values = [getattr(r, quantity) for r in results]
        ax.errorbar(alphas, [e.value for e in values], yerr=[e.error for e in values], fmt=marker,
                    capsize=3, label=f"DSMC, {operator} operator")
    ax.set_xlabel("restitution alpha")
    ax.set_ylabel(quantity)
axes[0].legend()
fig.tight_layout()

# %%
# The theory and the contact DSMC solve the same equation; they differ by the Gaussian
# ansatz alone, which is small. The encounter DSMC departs from both.
for a, c, e in zip(alphas, runs["contact"], runs["encounter"]):
    print(f"alpha = {a}: gamma_T contact {c.gamma_T.value:.3f}({1000 * c.gamma_T.error:.0f}), "
          f"encounter {e.gamma_T.value:.3f}({1000 * e.gamma_T.error:.0f})")

"""
Relaxation to the stationary state
==================================

A needle prepared hot in translation and cold in rotation (gamma_T0 = 3, gamma_R0 = 0.2)
relaxes towards the stationary temperature ratios. ``theory.relax`` integrates the energy
balance under the Gaussian ansatz; ``dsmc.relax`` follows an ensemble of exact DSMC
replicas of the same equation (contact operator) and gives each time's mean with one
standard error.

The ensemble is small (300 replicas, a few seconds), so the error bars are visible; time
is in units of L sqrt(M/T), and at bath density n L^2 = 0.2 the rates scale with n.
"""

import matplotlib.pyplot as plt
import numpy as np

from needlebath import Scene, dsmc, theory

scene = Scene(0.5, mass_ratio=1.0, inertia=1 / 12, density=0.2)
times = np.linspace(0.0, 60.0, 31)
th = theory.relax(scene, 3.0, 0.2, times)
ds = dsmc.relax(scene, 3.0, 0.2, times, replicas=300, seed=1)

fig, ax = plt.subplots(figsize=(6, 3.8))
for quantity, colour in (("gamma_T", "C0"), ("gamma_R", "C1")):
    ax.plot(th.times, getattr(th, quantity), "-", color=colour, label=f"{quantity}, theory")
    ax.errorbar(ds.times, getattr(ds, quantity), yerr=getattr(ds, quantity + "_err"), fmt="o",
                color=colour, ms=3, capsize=2, label=f"{quantity}, DSMC ({ds.replicas} replicas)")
ax.set_xlabel("time t / (L sqrt(M/T))")
ax.set_ylabel("temperature ratio")
ax.legend()
fig.tight_layout()

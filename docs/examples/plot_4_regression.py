"""
A regression check
==================

``needlebath baseline`` runs a set of points and stores their values with error bars;
``needlebath regress`` re-runs them with the same seeds and reports what moved beyond
``--sigma`` combined error bars. The same through the Python API, on a tiny set of points
(the theory and two contact DSMC points at a small budget, 2e4 collisions; a few seconds), drawn as the deviation of
each quantity in combined error bars. Same seed, same numbers: every deviation is zero.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

from needlebath import Scene
from needlebath.validation.points import Point
from needlebath.validation.regress import format_table, regress, write_baseline

points = [Point.make("theory", Scene(0.5)),
          Point.make("dsmc", Scene(0.5), collisions=20_000, replicas=2),
          Point.make("dsmc", Scene(0.9, mass_ratio=0.1), collisions=20_000, replicas=2)]

with tempfile.TemporaryDirectory() as folder:
    path = Path(folder) / "baseline.json"
    write_baseline(points, path, seed=2026)
    passed, rows, info = regress(path, sigma=4.0)

print(format_table(rows, 4.0))
print("passed:", passed)

fig, ax = plt.subplots(figsize=(7, 3.2))
labels = [f"{r['point']}\n{r['quantity']}" for r in rows]
ax.barh(range(len(rows)), [r["deviation"] for r in rows], color=["C2" if r["passed"] else "C3" for r in rows])
ax.axvline(-4, color="k", ls="--")
ax.axvline(4, color="k", ls="--")
ax.set_yticks(range(len(rows)), labels, fontsize=6)
ax.set_xlim(-5, 5)
ax.set_xlabel("deviation from the baseline / combined error bars")
fig.tight_layout()

"""
How many primitives? Cost against K (Fig. 7, left)
==================================================

More primitives always fit the letters better, but past some ``K`` the gain is
small: the extra primitives only split strokes the others already describe. The
paper plots the cost per letter ``F / N`` against ``K`` for 5, 10 and 20 classes
and finds it levelling off between ``K = 15`` and ``20``, earlier for fewer
classes, which need fewer distinct strokes.
"""

# %%
# Fifteen small fits
# ------------------
# For a quick picture we use only 8 letters per class and a loose stopping
# rule (``tol=1e-3``), so the fifteen fits take about a minute. The first 5 and
# 10 classes of the key (what ``fetch_character_trajectories(classes=5)`` and
# ``classes=10`` load) are subsets of the 20, with the same letters for each
# class. The benchmark ``benchmarks/bench_cost_vs_k.py`` makes the same table
# with all the letters and the default ``tol=1e-4``.
import matplotlib.pyplot as plt
import numpy as np

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import fetch_character_trajectories

letters = fetch_character_trajectories(download_if_missing=False)
rng = np.random.RandomState(0)
picked = np.concatenate(
    [
        rng.choice(np.flatnonzero(letters.target == letter), 8, replace=False)
        for letter in letters.target_names
    ]
)
X, y = letters.data[picked], letters.target[picked]

n_components = [5, 10, 15, 20, 25]
cost, error = {}, {}
for n_classes in (5, 10, 20):
    subset = np.isin(y, letters.target_names[:n_classes])
    X_subset = X[subset]
    cost[n_classes], error[n_classes] = [], []
    for k in n_components:
        model = ShiftSemiNMF(n_components=k, tol=1e-3, random_state=0)
        model.fit(X_subset)
        cost[n_classes].append(model.objective_[-1] / len(X_subset))
        error[n_classes].append(model.reconstruction_err_ / np.linalg.norm(X_subset))
    print(
        f"|C| = {n_classes:2d}: F/N",
        " ".join(f"{c:6.2f}" for c in cost[n_classes]),
    )

# %%
# The curves
# ----------
# Left, the objective per letter (reconstruction error plus the sparsity and
# competition penalties); right, the relative reconstruction error
# ``||V - R|| / ||V||``. The error levels off at a smaller ``K`` for five
# classes than for twenty, which need more distinct strokes. With so few
# letters and one initialisation per fit the curves are noisy: a fit with more
# primitives can end in a worse local minimum. When a primitive ends up unused,
# a warning says so: ``K`` is then more than these few letters need.
fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
for n_classes in cost:
    left.plot(n_components, cost[n_classes], "o-", label=f"|C| = {n_classes}")
    right.plot(n_components, error[n_classes], "o-", label=f"|C| = {n_classes}")
left.set_xlabel("number of primitives K")
left.set_ylabel("F / N")
right.set_xlabel("number of primitives K")
right.set_ylabel("relative reconstruction error")
left.legend()
plt.show()

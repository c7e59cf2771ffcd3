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
# Eighteen fits on all the letters
# --------------------------------
# Every letter of the first 5 and 10 classes of the key (what
# ``fetch_character_trajectories(classes=5)`` and ``classes=10`` load) and of
# all 20, for ``K = 5, 10, ..., 30``. A fit takes seconds; a looser stopping
# rule (``tol=2e-3``, at most 100 iterations) keeps the eighteen within a few
# minutes.
# ``benchmarks/bench_cost_vs_k.py`` prints the same table with the default
# ``tol=1e-4``.
import warnings

import matplotlib.pyplot as plt
import numpy as np
from sklearn.exceptions import ConvergenceWarning

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import fetch_character_trajectories

letters = fetch_character_trajectories(download_if_missing=False)
X, y = letters.data, letters.target

n_components = [5, 10, 15, 20, 25, 30]
cost, error = {}, {}
for n_classes in (5, 10, 20):
    X_subset = X[np.isin(y, letters.target_names[:n_classes])]
    cost[n_classes], error[n_classes] = [], []
    for k in n_components:
        model = ShiftSemiNMF(n_components=k, tol=2e-3, max_iter=100, random_state=0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            model.fit(X_subset)
        cost[n_classes].append(model.objective_[-1] / len(X_subset))
        error[n_classes].append(
            (model.reconstruction_err_ / np.linalg.norm(X_subset)) ** 2
        )
    print(
        f"|C| = {n_classes:2d} ({len(X_subset)} letters): F/N",
        " ".join(f"{c:6.2f}" for c in cost[n_classes]),
    )

# %%
# The curves
# ----------
# Left, the objective per letter (reconstruction error plus the sparsity and
# competition penalties); right, the relative squared reconstruction error
# ``||V - R||^2 / ||V||^2`` of the training letters. Both fall steeply up to
# about ``K = 15`` and flatten after it, earlier for five classes than for
# twenty, which need more distinct strokes: as in the paper, the extra
# primitives past that point only split strokes that others already describe.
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

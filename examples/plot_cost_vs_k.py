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
# Eighteen fits to convergence, from the benchmark's stored table
# ---------------------------------------------------------------
# Every letter of the first 5 and 10 classes of the key (what
# ``fetch_character_trajectories(classes=5)`` and ``classes=10`` load) and of
# all 20, for ``K = 5, 10, ..., 30``, each fitted until an iteration lowers the
# objective by less than ``tol = 1e-4`` of its value, in the paper's
# configuration of the lower layer. Those eighteen fits take minutes, more than
# the documentation's build can spend, so this example does not refit them: it
# draws the table that the benchmark printed, stored as ``doc/cost_vs_k.txt``
# beside the documentation's sources. The first line of the file is the
# command that prints it::
#
#     python benchmarks/bench_cost_vs_k.py --preset paper --n-letters 0 \
#         --max-iter 500 --components 5,10,15,20,25,30
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

# The docs build runs every example from its own folder, examples/.
table = Path("..") / "doc" / "cost_vs_k.txt"
lines = table.read_text().splitlines()
print("\n".join(lines))
rows = np.array([line.split() for line in lines[3:]], dtype=float)
n_classes, n_components = rows[:, 0].astype(int), rows[:, 2].astype(int)
print(f"iterations: {rows[:, 5].min():.0f} to {rows[:, 5].max():.0f} of max_iter=500")

# %%
# The curves
# ----------
# Left, the objective per letter (reconstruction error plus the sparsity and
# competition penalties); right, the relative reconstruction error
# ``||V - R|| / ||V||`` of the training letters.
fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
for count in np.unique(n_classes):
    mine = n_classes == count
    label = f"|C| = {count}"
    left.plot(n_components[mine], rows[mine, 3], "o-", label=label)
    right.plot(n_components[mine], rows[mine, 4], "o-", label=label)
left.set_xlabel("number of primitives K")
left.set_ylabel("F / N")
right.set_xlabel("number of primitives K")
right.set_ylabel("relative reconstruction error")
left.legend()
plt.show()

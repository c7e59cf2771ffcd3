"""Penalties on the codes: everything the solver needs of one, in one interface.

Each sample's penalty is a sum of terms, each a :class:`CodePenalty`. The
solver, its compiled code step and the tiles of long samples handle every
penalty of the form

``P(H_n) = linear sum(H_n) + quadratic/2 ||H_n||^2 + coupling h(H_n)``

of one sample's codes ``H_n`` ``(K, T)``, ``H_n >= 0``, where ``h`` is the
local competition of :mod:`shiftnmf.primitives._competition` (kernel ``z`` of
``width``). With the total activity ``s = sum_k H_n[k]`` its gradient is

``dP/dH[k, t] = threshold[t] + curvature H[k, t]``,  with
``threshold = linear + 2 coupling (z * s)`` and
``curvature = quadratic - 2 coupling``:

the gradient at a zero code, which the screening and the candidates of the
code step compare with the data term's, and the self-curvature, which turns it
into the gradient at a non-zero one. A penalty says how much it adds to each
of these weights (:meth:`CodePenalty.weights`); the compiled kernels see only
their sum (:class:`Weights`), so the step does not dispatch on penalties and
costs the same whatever they are. Beside the weights a penalty gives its part
of the bound on the codes' curvature (:meth:`CodePenalty.lipschitz`, the
first step size), the lag up to which it couples codes (``reach``: the
competition's is the tiles' and windows' unit) and whether debiasing keeps it
(:meth:`CodePenalty.debiased`). The penalty a long sample's tile feels from
its neighbours' codes is the coupling's field, which
:mod:`shiftnmf.primitives._tiles` computes from the same weights.

L1 (:class:`L1`) and the local competition (:class:`Competition`, its
kernels in :mod:`shiftnmf.primitives._competition`) are the two penalties of
the model.
"""

from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np

from ._competition import (
    competition_of_totals,
    kernel_reach,
    sample_totals,
    triangular_kernel,
)

# The code step's floating-point rules, shared by the parts of it compiled
# here: sums may be reordered (and so vectorised); nothing else of IEEE
# arithmetic is relaxed, so NaN and infinities still propagate.
FAST_SUMS = {"reassoc", "contract"}


class Weights(NamedTuple):
    """The penalties' weights, summed, as the compiled kernels take them.

    ``field`` ``(N, T)`` adds ``sum_t field[n, t] * sum_k H[n, k, t]`` to sample
    ``n``'s penalty, or is a ``(0, 0)`` array for none: the competition with
    codes held fixed outside the sample (the neighbouring tiles of a long one,
    :mod:`shiftnmf.primitives._tiles`) is linear in its codes.
    """

    linear: float  # on sum(H)
    quadratic: float  # on ||H||^2 / 2
    coupling: float  # on the competition h(H)
    width: float  # of the competition's kernel
    field: np.ndarray


@dataclass(frozen=True)
class CodePenalty:
    """A penalty on the codes: its weights and what the solver asks of it.

    A subclass is a frozen dataclass of its hyper-parameters that defines
    :meth:`weights`, and :meth:`lipschitz` where it has curvature; the other
    methods have the defaults of a penalty that couples no two codes and that
    debiasing drops.
    """

    def weights(self):
        """Its share of :class:`Weights`: a dict of ``linear``, ``quadratic``,
        ``coupling`` and ``width`` (with ``coupling``), the others 0."""
        raise NotImplementedError

    def lipschitz(self, n_components):
        """Its part of the bound on the curvature of F in one sample's codes."""
        return 0.0

    @property
    def reach(self):
        """The largest lag ``|t - t'|`` at which it couples two codes."""
        return 0

    def debiased(self):
        """The penalty :func:`~shiftnmf.primitives._solver.debias` refits the
        amplitudes under, or None where it is dropped (it shrinks them)."""
        return None


@dataclass(frozen=True)
class L1(CodePenalty):
    """``alpha sum(H)``: the sparsity of the codes (eq. 6's first penalty)."""

    alpha: float

    def weights(self):
        return {"linear": self.alpha}


@dataclass(frozen=True)
class Competition(CodePenalty):
    """``weight h(H)``: the local competition between activations (eqs. 7-8)."""

    weight: float
    width: float  # of the triangular kernel, in steps

    def weights(self):
        return {"coupling": self.weight, "width": self.width}

    def lipschitz(self, n_components):
        # h's Hessian is 2 (z (x) 1_K - I); the kernel is non-negative, so its
        # largest gain is the sum of its taps.
        if self.weight <= 0:
            return 0.0
        gain = float(triangular_kernel(self.width).sum())
        return 2 * self.weight * (n_components * gain + 1)

    @property
    def reach(self):
        return kernel_reach(self.width)


def combine(penalties, field=None):
    """The :class:`Weights` of a sequence of penalties (``field`` None: none)."""
    total = {"linear": 0.0, "quadratic": 0.0, "coupling": 0.0}
    width = None
    for penalty in penalties:
        share = penalty.weights()
        for name in total:
            total[name] += float(share.get(name, 0.0))
        if "width" in share:
            if width is not None:
                raise ValueError(
                    "The code step smooths with one competition kernel; got two "
                    "penalties that couple codes."
                )
            width = float(share["width"])
    return Weights(
        total["linear"], total["quadratic"], total["coupling"],
        1.0 if width is None else width,
        np.zeros((0, 0)) if field is None else field,
    )  # fmt: skip


@numba.njit(nogil=True, cache=True)
def value_from_parts(weights, linear, competition, square):
    """One sample's penalty from ``sum(H_n)``, ``h(H_n)`` and ``||H_n||^2``.

    ``competition`` is not read without coupling. The field is not included.
    """
    pen = weights.linear * linear
    if weights.coupling > 0:
        pen += weights.coupling * competition
    if weights.quadratic != 0:
        pen += 0.5 * weights.quadratic * square
    return pen


@numba.njit(nogil=True, cache=True)
def sample_value(weights, total, linear, square, smoothed):
    """One sample's penalty (less the field's part) from its totals.

    ``total`` is ``sum_k H[k, n]`` ``(T,)``, ``linear`` the sum of the codes and
    ``square`` their squared norm. ``smoothed`` receives ``z * total`` (it is
    left as it is without coupling).
    """
    h = 0.0
    if weights.coupling > 0:
        h = competition_of_totals(total, square, weights.width, smoothed)
    return value_from_parts(weights, linear, h, square)


@numba.njit(nogil=True, cache=True, fastmath=FAST_SUMS)
def zero_gradient(weights, n, smoothed, threshold):
    """``threshold`` ``(T,)`` = the penalty's gradient at a zero code of sample ``n``.

    ``smoothed`` is ``z * total`` from :func:`sample_value` (any array of
    finite values without coupling). It is the same for every primitive.
    """
    for t in range(threshold.size):
        threshold[t] = weights.linear + 2 * weights.coupling * smoothed[t]
    if weights.field.size:
        for t in range(threshold.size):
            threshold[t] += weights.field[n, t]


@numba.njit(nogil=True, cache=True)
def self_curvature(weights):
    """``dP/dH[k, t] - threshold[t]`` per unit of ``H[k, t]``."""
    return weights.quadratic - 2 * weights.coupling


@numba.njit(nogil=True, cache=True, fastmath=FAST_SUMS)
def field_value(field, n, total):
    """``sum_t field[n, t] * total[t]``: sample ``n``'s penalty from the field."""
    term = 0.0
    for t in range(total.size):
        term += field[n, t] * total[t]
    return term


@numba.njit(nogil=True, cache=True)
def values(Hk, weights):
    """The penalty (less the field's part) of every sample of ``Hk`` ``(K, N, T)``,
    float64 ``(N,)``."""
    K, N, T = Hk.shape
    pen = np.empty(N)
    total, smoothed = np.empty(T), np.empty(T)
    for n in range(N):
        linear, square = sample_totals(Hk, n, total)
        pen[n] = sample_value(weights, total, linear, square, smoothed)
    return pen

"""A penalty added by the recipe of ``doc/architecture.rst``, for the tests only.

``weight/2 ||H||^2`` on the codes (the ridge part of an elastic net): it
shrinks large amplitudes more than small ones. This module and
``tests/test_penalties.py`` are all it takes; the solver, its compiled code
step and the tiles of long samples use it through its weights.
"""

from dataclasses import dataclass

from shiftnmf.primitives._penalties import CodePenalty


@dataclass(frozen=True)
class SquaredL2(CodePenalty):
    """``weight/2 ||H||^2``."""

    weight: float

    def weights(self):
        return {"quadratic": self.weight}

    def lipschitz(self, n_components):
        # Its Hessian is weight times the identity.
        return self.weight

"""Events summed onto the grid of a code ``(n_samples, n_components, n_timesteps)``."""

import numpy as np


def summed_codes(sample, component, step, amplitude, shape, dtype):
    """The code of the given ``shape`` and ``dtype`` with every event's
    ``amplitude`` added at ``(sample, component, step)``.

    Events at one entry are summed, in float64 and in their order, by one
    ``bincount`` over the flat indices: ``np.add.at`` on the code took
    ``ActivityAligner`` a sixth of its fit on the letters.
    """
    flat = np.ravel_multi_index((sample, component, step), shape)
    total = np.bincount(flat, weights=amplitude, minlength=int(np.prod(shape)))
    return total.reshape(shape).astype(dtype, copy=False)

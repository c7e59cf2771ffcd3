"""Numerical kernels of the activity alignment: event times, warps, optimizer.

Activations ``H`` are ``(n_samples, n_components, n_timesteps)``; their non-zero
entries are its events. Everything here works on plain arrays and
knows nothing of estimators.

A sample's warp maps its time ``t`` to aligned (template) time

.. math::

    \\tau = c_n + d_n + b_n (t - c_n),

where :math:`c_n` is the sample's mean event time, :math:`d_n` the offset (how
far the event centroid moves) and :math:`b_n` the stretch (``b > 1`` spreads the
events out, i.e. undoes a faster execution). Pivoting at the centroid keeps
offset and stretch nearly uncorrelated in the objective, so box bounds on both
are meaningful and the gradient ascent is well conditioned. Internally the
optimiser uses :math:`m_n = c_n + d_n` and :math:`\\beta_n = b_n r_n` with
:math:`r_n = \\max(\\mathrm{std}(t), 1)`, so that both gradient coordinates are
in time steps.

Per-sample sums use ``np.bincount`` over the event list, which adds each
sample's events in the same order whatever else is in the batch: results do not
depend on which other samples are aligned together.
"""

from typing import NamedTuple

import numpy as np
from scipy.ndimage import gaussian_filter1d

from .._class_statistics import class_event_statistics
from .._codes_grid import summed_codes


class EventTimes(NamedTuple):
    """The events of a batch of activations, flattened in C order."""

    sample: np.ndarray
    component: np.ndarray
    time: np.ndarray
    amplitude: np.ndarray
    center: np.ndarray
    spread: np.ndarray
    count: np.ndarray
    standardized_time: np.ndarray
    shape: tuple


def event_times(H):
    """Collect the events of ``H`` (n_samples, n_components, n_timesteps).

    Returns
    -------
    events : EventTimes
        Per event: ``sample``, ``component``, ``time`` (float), ``amplitude``
        and ``standardized_time`` :math:`(t - c_n) / r_n`; per sample:
        ``center`` :math:`c_n` (the middle of the time axis for a sample
        without events), ``spread`` :math:`r_n` and ``count``.
    """
    n_samples, _, n_timesteps = H.shape
    sample, component, time_index = np.nonzero(H)
    amplitude = H[sample, component, time_index]
    time = time_index.astype(np.float64)
    count = np.bincount(sample, minlength=n_samples)
    total = np.bincount(sample, weights=time, minlength=n_samples)
    center = np.full(n_samples, (n_timesteps - 1) / 2)
    np.divide(total, count, out=center, where=count > 0)
    deviation = time - center[sample]
    variance = np.zeros(n_samples)
    np.divide(
        np.bincount(sample, weights=deviation**2, minlength=n_samples),
        count,
        out=variance,
        where=count > 0,
    )
    spread = np.maximum(np.sqrt(variance), 1.0)
    return EventTimes(
        sample=sample,
        component=component,
        time=time,
        amplitude=amplitude,
        center=center,
        spread=spread,
        count=count,
        standardized_time=deviation / spread[sample],
        shape=H.shape,
    )


def smooth_templates(intensity, sigma):
    """Gaussian-smooth intensity matrices along time (``sigma`` in steps).

    The optimiser climbs these: without smoothing a event a few steps away from
    a sharp peak feels no gradient at all.
    """
    if sigma == 0:
        return np.asarray(intensity, dtype=np.float64)
    return gaussian_filter1d(
        np.asarray(intensity, dtype=np.float64), sigma, axis=-1, mode="constant"
    )


def warp_times(events, offsets, stretches):
    """Aligned time of every event, :math:`c_n + d_n + b_n (t - c_n)`."""
    s = events.sample
    center = events.center[s]
    return center + offsets[s] + stretches[s] * (events.time - center)


def warp_codes(events, offsets, stretches, dtype):
    """Move every event to the grid point nearest its aligned time.

    Amplitudes landing on the same grid point are summed. Events that land
    outside ``[0, n_timesteps)`` are put on the nearest end: letters start with
    a primitive at or near ``t = 0``, and a sample aligned a few steps earlier
    than its recording would otherwise lose its first stroke. The total
    amplitude of each primitive is therefore kept exactly. Halves round up.

    Returns
    -------
    aligned : ndarray of shape ``events.shape`` and the given dtype
    """
    grid = np.floor(warp_times(events, offsets, stretches) + 0.5)
    grid = np.clip(grid, 0, events.shape[2] - 1).astype(np.intp)
    return summed_codes(
        events.sample, events.component, grid, events.amplitude, events.shape, dtype
    )


def correlation(events, templates, template_index, position, scale, active=None):
    """Normalised cross-correlation of each sample with its template, and gradient.

    The warped binary event train of sample ``n`` is a sum of unit impulses at
    :math:`\\tau_s = m_n + \\beta_n z_s`; its cross-correlation with the linearly
    interpolated template :math:`\\tilde I` is :math:`\\sum_s \\tilde I_{k_s}(\\tau_s)`,
    divided by :math:`\\sqrt{n_{events}}\\,\\lVert \\tilde I \\rVert_F` so that scores
    of different classes are comparable. The template is 0 outside its time axis.

    Parameters
    ----------
    events : EventTimes
    templates : ndarray of shape (n_templates, n_components, n_timesteps)
    template_index : ndarray of int of shape (n_samples,)
        Template each sample is compared with.
    position, scale : ndarray of shape (n_samples,)
        :math:`m_n` and :math:`\\beta_n`.
    active : ndarray of bool of shape (n_samples,) or None
        The samples to score (None: all); the others get a score and
        gradient of 0.

    Returns
    -------
    score : ndarray of shape (n_samples,)
    gradient : ndarray of shape (n_samples, 2)
        Derivatives with respect to ``position`` and ``scale`` (right
        derivatives where the interpolant has a kink).
    """
    n_templates, n_components, n_timesteps = templates.shape
    n_samples = events.shape[0]
    padded = np.zeros((n_templates, n_components, n_timesteps + 2))
    padded[:, :, 1:-1] = templates
    padded = padded.reshape(-1)

    s, z, component = events.sample, events.standardized_time, events.component
    if active is not None:
        keep = active[s]
        s, z, component = s[keep], z[keep], component[keep]
    tau = position[s] + scale[s] * z
    clipped = np.clip(tau, -1.0, n_timesteps)
    left = np.minimum(np.floor(clipped).astype(np.intp), n_timesteps - 1)
    frac = clipped - left
    row = (template_index[s] * n_components + component) * (n_timesteps + 2)
    low = padded[row + left + 1]
    high = padded[row + left + 2]
    slope = high - low
    value = low + frac * slope
    slope[(tau < -1.0) | (tau >= n_timesteps)] = 0.0

    norms = np.sqrt(np.einsum("ckt,ckt->c", templates, templates))
    denominator = np.sqrt(events.count) * norms[template_index]
    weight = np.zeros(n_samples)
    np.divide(1.0, denominator, out=weight, where=denominator > 0)
    score = weight * np.bincount(s, weights=value, minlength=n_samples)
    gradient = np.stack(
        [
            np.bincount(s, weights=slope, minlength=n_samples),
            np.bincount(s, weights=slope * z, minlength=n_samples),
        ],
        axis=1,
    )
    return score, gradient * weight[:, None]


def warp_grid(offset_bounds, stretch_bounds, grid_size):
    """Starting points of the coarse search, the identity warp first.

    Offsets are evenly spaced, stretches geometrically; the identity is added
    when missing, and a size of 1 gives the identity alone on that axis. Points
    are ordered by their distance from the identity, so that among equally good
    starting points the search keeps the mildest warp.

    Returns
    -------
    grid : ndarray of shape (n_points, 2)
        ``(offset, stretch)`` pairs.
    """
    (offset_lo, offset_hi), (stretch_lo, stretch_hi) = offset_bounds, stretch_bounds
    n_offsets, n_stretches = grid_size
    # A size of 1 is the identity alone: plain gradient ascent from no warp.
    offsets = [0.0]
    if n_offsets > 1:
        offsets = np.union1d(np.linspace(offset_lo, offset_hi, n_offsets), offsets)
    stretches = [1.0]
    if n_stretches > 1:
        stretches = np.union1d(
            np.geomspace(stretch_lo, stretch_hi, n_stretches), stretches
        )
    offset, stretch = (a.ravel() for a in np.meshgrid(offsets, stretches))
    log_span = np.log(stretch_hi / stretch_lo)
    distance = np.abs(offset) / max(offset_hi - offset_lo, 1e-12) + np.abs(
        np.log(stretch)
    ) / max(log_span, 1e-12)
    order = np.argsort(distance, kind="stable")
    return np.column_stack([offset[order], stretch[order]])


def optimize_warps(
    events,
    templates,
    template_index,
    *,
    offset_bounds,
    stretch_bounds,
    grid_size,
    step_size,
    max_iter,
    tol,
):
    """Offset and stretch maximising each sample's correlation with its template.

    A coarse grid search (:func:`warp_grid`) picks the starting point; then
    projected gradient ascent moves ``(m, beta)`` by ``step_size`` time steps
    along the normalised gradient, keeps a step only if it raises the score and
    halves the step otherwise, until the step is below ``tol`` or ``max_iter``
    steps were tried. Each sample is optimised on its own.

    Parameters
    ----------
    events : EventTimes
    templates : ndarray of shape (n_templates, n_components, n_timesteps)
        Smoothed intensity matrices.
    template_index : ndarray of int of shape (n_samples,)
    offset_bounds, stretch_bounds : tuple of float
        Box bounds on :math:`d_n` and :math:`b_n`.
    grid_size : tuple of int
        Number of offsets and of stretches in the coarse grid.
    step_size, tol : float
        In time steps.
    max_iter : int
        Gradient steps per sample (0: grid search only).

    Returns
    -------
    offsets, stretches, score : ndarray of shape (n_samples,)
    """
    center, spread = events.center, events.spread
    n_samples = center.shape[0]
    best_score = np.full(n_samples, -np.inf)
    position = np.empty(n_samples)
    scale = np.empty(n_samples)
    for offset, stretch in warp_grid(offset_bounds, stretch_bounds, grid_size):
        trial_position = center + offset
        trial_scale = spread * stretch
        trial_score, _ = correlation(
            events, templates, template_index, trial_position, trial_scale
        )
        better = trial_score > best_score
        best_score[better] = trial_score[better]
        position[better] = trial_position[better]
        scale[better] = trial_scale[better]

    lower = np.column_stack([center + offset_bounds[0], spread * stretch_bounds[0]])
    upper = np.column_stack([center + offset_bounds[1], spread * stretch_bounds[1]])
    params = np.column_stack([position, scale])
    score, gradient = correlation(events, templates, template_index, *params.T)
    step = np.full(n_samples, float(step_size))
    norm = np.hypot(gradient[:, 0], gradient[:, 1])
    active = (norm > 0) & (step >= tol)
    for _ in range(max_iter):
        if not active.any():
            break
        direction = np.zeros_like(gradient)
        np.divide(gradient, norm[:, None], out=direction, where=active[:, None])
        trial = np.clip(params + step[:, None] * direction, lower, upper)
        # Only the samples still stepping: the others' steps are settled.
        trial_score, trial_gradient = correlation(
            events, templates, template_index, *trial.T, active=active
        )
        accept = active & (trial_score > score)
        params[accept] = trial[accept]
        score[accept] = trial_score[accept]
        gradient[accept] = trial_gradient[accept]
        norm = np.hypot(gradient[:, 0], gradient[:, 1])
        step[active & ~accept] /= 2.0
        active &= (norm > 0) & (step >= tol)
    return params[:, 0] - center, params[:, 1] / spread, score


def normalize_warps(
    events, offsets, stretches, class_index, n_classes, offset_bounds, stretch_bounds
):
    """Compose each class's warps with the inverse of their mean warp.

    Written as :math:`\\tau = a_n + b_n t`, the class's mean warp is
    :math:`\\bar a + \\bar b t` (arithmetic mean intercept, geometric mean
    stretch); after composing with its inverse the mean warp is the identity, so
    the aligned frame stays the class's average time frame instead of drifting
    or shrinking over the iterations. Samples without events keep the identity.
    The result is clipped to the bounds again.
    """
    has_events = events.count > 0
    weight = has_events.astype(np.float64)
    intercept = events.center + offsets - stretches * events.center
    members = np.bincount(class_index, weights=weight, minlength=n_classes)
    sums = np.stack(
        [
            np.bincount(class_index, weights=weight * intercept, minlength=n_classes),
            np.bincount(
                class_index, weights=weight * np.log(stretches), minlength=n_classes
            ),
        ]
    )
    means = np.zeros_like(sums)
    np.divide(sums, members, out=means, where=members > 0)
    mean_intercept = means[0][class_index]
    mean_stretch = np.exp(means[1])[class_index]
    new_stretches = stretches / mean_stretch
    new_intercept = (intercept - mean_intercept) / mean_stretch
    new_offsets = new_intercept + (new_stretches - 1.0) * events.center
    new_offsets = np.where(has_events, np.clip(new_offsets, *offset_bounds), 0.0)
    new_stretches = np.where(has_events, np.clip(new_stretches, *stretch_bounds), 1.0)
    return new_offsets, new_stretches


def fit_alignment(
    H,
    class_index,
    n_classes,
    *,
    offset_bounds,
    stretch_bounds,
    grid_size,
    step_size,
    max_warp_iter,
    max_iter,
    warp_tol,
    tol,
    template_smoothing,
    normalize=True,
):
    """Alternate between aligning the samples and recomputing the templates.

    Iteration ``i`` aligns every sample to the smoothed intensity matrix of its
    class from iteration ``i - 1`` (the unaligned one first), normalises the
    warps per class (:func:`normalize_warps`; not with ``normalize=False``), and
    recomputes intensity and scaling from the aligned codes. Each sample's
    gradient ascent stops at a step below ``warp_tol``; the iterations stop
    when the events' aligned times moved by at most ``tol`` steps on average
    since the previous iteration.

    A class's templates depend on its own samples only, so once its warps are
    those of an earlier iteration they repeat from there on. On periodic codes
    that happens as a cycle of several iterations (a template matches its
    samples one period apart, then the next template another way), which more
    iterations do not end: such a class is held, from the iteration its
    warps repeat, at the warps of the cycle whose aligned samples correlate
    best with the templates computed from them, and moves no further (a
    fixed point is a cycle of one iteration, and is held where it is).

    Returns
    -------
    offsets, stretches : ndarray of shape (n_samples,)
        The warps that produced the returned matrices.
    intensity, scaling : ndarray of shape (n_classes, n_components, n_timesteps)
        Of the aligned codes.
    aligned : ndarray of the shape and dtype of ``H``
        The aligned codes themselves, those the matrices were computed from.
    n_iter : int
    moved : float
        How far, in steps, the aligned event times moved on average in the
        last iteration (in the first, from the unaligned times): at most
        ``tol`` where the iterations settled.
    """
    events = event_times(H)
    intensity, scaling, _ = class_event_statistics(H, class_index, n_classes)
    previous_times = events.time
    cycles = _Cycles(events, class_index, n_classes, template_smoothing, H.dtype)
    n_iter = 0
    while n_iter < max_iter:
        n_iter += 1
        offsets, stretches, _ = optimize_warps(
            events,
            smooth_templates(intensity, template_smoothing),
            class_index,
            offset_bounds=offset_bounds,
            stretch_bounds=stretch_bounds,
            grid_size=grid_size,
            step_size=step_size,
            max_iter=max_warp_iter,
            tol=warp_tol,
        )
        if normalize:
            offsets, stretches = normalize_warps(
                events,
                offsets,
                stretches,
                class_index,
                n_classes,
                offset_bounds,
                stretch_bounds,
            )
        offsets, stretches = cycles.hold(offsets, stretches)
        aligned = warp_codes(events, offsets, stretches, H.dtype)
        intensity, scaling, _ = class_event_statistics(aligned, class_index, n_classes)
        times = warp_times(events, offsets, stretches)
        moved = np.abs(times - previous_times).mean() if times.size else 0.0
        previous_times = times
        if moved <= tol:
            break
    return offsets, stretches, intensity, scaling, aligned, n_iter, moved


class _Cycles:
    """The warps of every iteration, to hold each class that returns to one."""

    def __init__(self, events, class_index, n_classes, template_smoothing, dtype):
        self.events = events
        self.class_index = class_index
        self.n_classes = n_classes
        self.template_smoothing = template_smoothing
        self.dtype = dtype
        self.members = [np.flatnonzero(class_index == c) for c in range(n_classes)]
        self.held = {}  # class -> the offsets and stretches of its samples
        self.history = []  # the (offsets, stretches) of every iteration

    def hold(self, offsets, stretches):
        """This iteration's warps, with every class that cycles held."""
        offsets, stretches = offsets.copy(), stretches.copy()
        for c, rows in enumerate(self.members):
            if c not in self.held:
                for start, (past_offsets, past_stretches) in enumerate(self.history):
                    if np.array_equal(past_offsets[rows], offsets[rows]) and (
                        np.array_equal(past_stretches[rows], stretches[rows])
                    ):
                        best = max(
                            self.history[start:],
                            key=lambda state: self._own_score(state, rows),
                        )
                        self.held[c] = best[0][rows], best[1][rows]
                        break
            if c in self.held:
                offsets[rows], stretches[rows] = self.held[c]
        self.history.append((offsets, stretches))
        return offsets, stretches

    def _own_score(self, state, rows):
        """Mean correlation of a class's aligned samples with their own templates."""
        offsets, stretches = state
        aligned = warp_codes(self.events, offsets, stretches, self.dtype)
        intensity, _, _ = class_event_statistics(
            aligned, self.class_index, self.n_classes
        )
        score, _ = correlation(
            self.events,
            smooth_templates(intensity, self.template_smoothing),
            self.class_index,
            self.events.center + offsets,
            self.events.spread * stretches,
        )
        return score[rows].mean()

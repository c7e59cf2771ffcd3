"""Generation kernels: integrate-and-fire simulation, spike amplitudes, neighborhoods.

Arrays are ``(n_samples, n_components, n_timesteps)``: one neuron per sample and
primitive, all simulated together; only time is looped over.
"""

import numpy as np
from scipy import sparse
from scipy.ndimage import gaussian_filter1d
from sklearn.neighbors import NearestNeighbors


def integrate_and_fire(drive, thresholds, *, leak, refractory):
    """Simulate leaky integrate-and-fire neurons (the paper's eq. 10).

    With :math:`t'` the time of a neuron's last spike before ``t`` and
    :math:`\\delta` the refractory time,

    .. math::

        u_t = \\begin{cases}
            u_{t-1} - \\nu\\, u_{t-1} + I_t & t - t' \\ge \\delta
                \\text{ (or no spike yet)} \\\\
            I_t - \\nu\\, u_{t-1} & t - t' = 1 \\\\
            0 & 1 < t - t' < \\delta,
        \\end{cases}

    and the neuron spikes when :math:`u_t > \\theta_t`. The potential is not
    reset at the spike itself: the step after it starts from the drive minus
    the leak of the crossing potential, so a neuron can fire at
    :math:`t' + 1` on a strong drive; during :math:`1 < t - t' < \\delta` it is
    held at 0 and cannot fire. A potential at or below 0 never fires, even on a
    negative threshold draw (a neuron without input stays silent).

    Parameters
    ----------
    drive : ndarray of shape (n_samples, n_components, n_timesteps)
        Input current :math:`I_t`.
    thresholds : ndarray broadcastable to ``drive``
        Threshold :math:`\\theta_t`: shape ``(n_samples, 1, n_timesteps)``
        shares one draw per step among a sample's neurons.
    leak : float
        :math:`\\nu` in (0, 1).
    refractory : int
        :math:`\\delta \\ge 1`; 1 and 2 hold no step at 0.

    Returns
    -------
    potential : ndarray of shape (n_samples, n_components, n_timesteps)
        Membrane potential :math:`u_t` (a spike shows as the crossing).
    spikes : ndarray of bool of shape (n_samples, n_components, n_timesteps)
    """
    drive = np.asarray(drive, dtype=np.float64)
    thresholds = np.broadcast_to(thresholds, drive.shape)
    potential = np.zeros_like(drive)
    spikes = np.zeros(drive.shape, dtype=bool)
    u = np.zeros(drive.shape[:2])
    # Steps since the last spike, t - t'; "never fired" counts as long ago.
    since = np.full(drive.shape[:2], max(refractory, 2), dtype=np.intp)
    decay = 1.0 - leak
    for t in range(drive.shape[2]):
        since = np.minimum(since + 1, max(refractory, 2))
        current = drive[:, :, t]
        held = (since > 1) & (since < refractory)
        u = np.where(
            since == 1, current - leak * u, np.where(held, 0.0, decay * u + current)
        )
        fire = ~held & (u > thresholds[:, :, t]) & (u > 0.0)
        potential[:, :, t] = u
        spikes[:, :, t] = fire
        since[fire] = 0
    return potential, spikes


def smoothed_amplitudes(scaling, counts, sigma, *, fallback=True):
    """Amplitude a spike gets at every time: a local, count-weighted mean.

    .. math::

        \\tilde S_{kt} = \\frac{\\sum_{t'} g(t - t')\\, n_{kt'} S_{kt'}}
                              {\\sum_{t'} g(t - t')\\, n_{kt'}},

    with ``g`` a Gaussian of standard deviation ``sigma`` (truncated at 4
    widths) and :math:`n_{kt}` the number of training events. Generated spikes
    often land a step or two away from every training event, where the plain
    scaling matrix is 0; this gives them the amplitude of nearby events instead.
    Where no event is within reach (or ``sigma`` is 0 and none fell on the
    step), the mean amplitude of all the class's events of that primitive is
    used with ``fallback``, and 0 without (a primitive the class never used
    gets 0 either way). ``sigma=0, fallback=False`` is the scaling matrix
    itself.

    Parameters
    ----------
    scaling, counts : ndarray of shape (n_classes, n_components, n_timesteps)
    sigma : float
        In time steps.
    fallback : bool, default=True
        Whether steps without an event within reach get the mean amplitude.

    Returns
    -------
    amplitudes : ndarray of shape (n_classes, n_components, n_timesteps)
    """
    sums = scaling * counts
    totals = counts.sum(axis=-1, keepdims=True)
    means = np.zeros_like(totals)
    if fallback:
        np.divide(sums.sum(axis=-1, keepdims=True), totals, out=means, where=totals > 0)
    if sigma > 0:
        sums = gaussian_filter1d(sums, sigma, axis=-1, mode="constant")
        counts = gaussian_filter1d(counts, sigma, axis=-1, mode="constant")
    amplitudes = np.broadcast_to(means, counts.shape).copy()
    np.divide(sums, counts, out=amplitudes, where=counts > 0)
    return amplitudes


def class_neighborhoods(H, class_index, n_classes, n_neighbors, sigma):
    """Averaging weights over each sample's nearest neighbors in its own class.

    Samples are compared by the Euclidean distance between their codes smoothed
    over time by a Gaussian of standard deviation ``sigma`` (so that events a
    step or two apart count as close, and large events weigh more than small
    ones). Every sample is its own nearest neighbor.

    Parameters
    ----------
    H : ndarray of shape (n_samples, n_components, n_timesteps)
    class_index : ndarray of int of shape (n_samples,)
    n_classes : int
    n_neighbors : int
        Neighborhood size; a class with fewer samples uses all of them.
    sigma : float
        In time steps; 0 compares the codes as they are.

    Returns
    -------
    weights : scipy.sparse.csr_array of shape (n_samples, n_samples)
        Row ``n`` holds ``1 / k`` for each of the ``k`` neighbors of sample
        ``n``, so ``weights @ codes`` averages over neighborhoods.
    """
    rows, columns, values = [], [], []
    for c in range(n_classes):
        members = np.flatnonzero(class_index == c)
        k = min(n_neighbors, len(members))
        features = H[members].astype(np.float64)
        if sigma > 0:
            features = gaussian_filter1d(features, sigma, axis=-1, mode="constant")
        features = features.reshape(len(members), -1)
        _, nearest = NearestNeighbors(n_neighbors=k).fit(features).kneighbors(features)
        rows.append(np.repeat(members, k))
        columns.append(members[nearest].ravel())
        values.append(np.full(len(members) * k, 1.0 / k))
    n_samples = H.shape[0]
    return sparse.csr_array(
        (np.concatenate(values), (np.concatenate(rows), np.concatenate(columns))),
        shape=(n_samples, n_samples),
    )

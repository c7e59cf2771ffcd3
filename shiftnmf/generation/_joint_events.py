"""Kernels of the joint model of a letter's events: centers and shared deviations.

A training sample of a mode has one value per slot of its pattern: the time of
its event there (amplitude-weighted if it has several) and its log amplitude
(of their sum). The joint model draws all the slots of a pattern together:

* every slot starts from the pattern's *centre*, the mean of the mode's samples
  with that pattern, shrunk towards the slot's mean over the whole mode with
  ``shrinkage`` pseudo-samples: an amplitude learnt where a stroke is split one
  way is not given to a pattern that splits it another way;
* the spread of the deviations is learnt about each sample's centre computed
  without it (:func:`left_out_centers`), as a new sample of the pattern would
  deviate, or about the centers themselves, which hold the sample;
* the deviations from the centers share three per-sample *latent* values, a
  time shift, a time stretch (the deviation growing linearly with the slot's
  time) and a log-size offset, drawn from a Gaussian whose covariance is
  learnt over the class (its modes are too small to learn one each);
* what the latent values leave is drawn per slot, with the class's pooled
  residual spreads.

Entries are flattened in the order of a CSR matrix of patterns: sample-major,
slots ascending within a sample.
"""

import numpy as np

from ._psd import psd_factor


def _pattern_sums(values, pattern):
    """Each member's values, and the sums and counts it is centred with."""
    own = np.where(pattern[..., None], values, 0.0)
    _, group = np.unique(pattern, axis=0, return_inverse=True)
    group = group.ravel()
    n_groups = group.max() + 1
    group_sum = np.zeros((n_groups,) + values.shape[1:])
    np.add.at(group_sum, group, own)
    group_size = np.bincount(group, minlength=n_groups)[:, None, None]
    slot_count = pattern.sum(axis=0)[:, None]
    return own, own.sum(axis=0), slot_count, group_sum[group], group_size[group]


def pattern_centers(values, pattern, shrinkage):
    """Each sample's centre on its slots: its pattern's mean, shrunk to the mode's.

    Parameters
    ----------
    values : ndarray of shape (n_members, n_slots, 2)
        Time and log amplitude of every member on every slot (ignored where
        ``pattern`` is False).
    pattern : ndarray of bool of shape (n_members, n_slots)
    shrinkage : float
        Pseudo-samples at the mode's slot means added to every pattern's mean.

    Returns
    -------
    centers : ndarray of shape (n_members, n_slots, 2)
        Zero where ``pattern`` is False.
    """
    _, total, slot_count, group_sum, group_size = _pattern_sums(values, pattern)
    slot_mean = total / np.maximum(slot_count, 1)
    centers = (group_sum + shrinkage * slot_mean) / (group_size + shrinkage)
    return np.where(pattern[..., None], centers, 0.0)


def left_out_centers(values, pattern, shrinkage):
    """Each sample's centre as :func:`pattern_centers` gives it without the sample.

    The pattern's mean and the mode's slot means are taken over the other
    members: the centre from which the model would predict the sample had it
    not seen it, so that the deviations about it have the spread of a new
    sample's.

    Returns
    -------
    centers : ndarray of shape (n_members, n_slots, 2)
    defined : ndarray of bool of shape (n_members, n_slots)
        False where ``pattern`` is, and on the slots no other member has
        (and, with ``shrinkage=0``, on the patterns no other member has):
        there the other members say nothing of the sample.
    """
    own, total, slot_count, group_sum, group_size = _pattern_sums(values, pattern)
    others = slot_count[None] - 1
    slot_mean = (total[None] - own) / np.maximum(others, 1)
    weight = group_size - 1 + shrinkage
    defined = pattern & (others[..., 0] > 0) & (weight[..., 0] > 0)
    centers = (group_sum - own + shrinkage * slot_mean) / np.where(
        weight > 0, weight, 1.0
    )
    return np.where(defined[..., None], centers, 0.0), defined


def _segment_sums(values, sample, n_samples):
    return np.bincount(sample, weights=values, minlength=n_samples)


def letter_latents(residual, slot_time, sample, n_samples):
    """Least-squares latent values of every sample and what they leave.

    Parameters
    ----------
    residual : ndarray of shape (n_entries, 2)
        Time and log-amplitude deviations of every entry from its centre.
    slot_time : ndarray of shape (n_entries,)
        Mean time of every entry's slot: the stretch multiplies its distance
        from the sample's mean slot time.
    sample : ndarray of int of shape (n_entries,)
        Sample of every entry, in ``range(n_samples)``.
    n_samples : int

    Returns
    -------
    latents : ndarray of shape (n_samples, 3)
        Shift, stretch (0 for samples with fewer than 3 slots or all slots at
        one time) and log-size offset.
    leftover : ndarray of shape (n_entries, 2)
        Residuals minus what the latent values explain.
    n_entries : ndarray of int of shape (n_samples,)
    """
    n_entries = np.bincount(sample, minlength=n_samples)
    per = np.maximum(n_entries, 1)
    centered_time = (
        slot_time - (_segment_sums(slot_time, sample, n_samples) / per)[sample]
    )
    shift = _segment_sums(residual[:, 0], sample, n_samples) / per
    offset = _segment_sums(residual[:, 1], sample, n_samples) / per
    spread = _segment_sums(centered_time**2, sample, n_samples)
    fits_stretch = (n_entries >= 3) & (spread > 1e-12)
    stretch = np.where(
        fits_stretch,
        _segment_sums(centered_time * residual[:, 0], sample, n_samples)
        / np.where(fits_stretch, spread, 1.0),
        0.0,
    )
    explained = np.column_stack(
        [shift[sample] + stretch[sample] * centered_time, offset[sample]]
    )
    latents = np.column_stack([shift, stretch, offset])
    return latents, residual - explained, n_entries


def class_deviation_model(latents, leftover, n_entries):
    """Covariance of the latent values and residual spreads, pooled over a class.

    Parameters
    ----------
    latents : ndarray of shape (n_samples, 3)
    leftover : ndarray of shape (n_entries_total, 2)
    n_entries : ndarray of int of shape (n_samples,)

    Returns
    -------
    latent_factor : ndarray of shape (3, 3)
        Lower Cholesky-like factor :math:`L` with :math:`L L^T` the covariance
        of the latent values (the stretch's over the samples that fit one), so
        ``L @ z`` with standard normal ``z`` draws them.
    residual_std : ndarray of shape (2,)
        Pooled standard deviation of the leftover time and log amplitude, each
        sample's degrees of freedom reduced by the latent values fitted to it.
    """
    fits_stretch = n_entries >= 3
    covariance = np.zeros((3, 3))
    if len(latents) >= 2:
        covariance = np.cov(latents, rowvar=False)
    if fits_stretch.sum() >= 2:
        stretched = np.cov(latents[fits_stretch], rowvar=False)
        covariance[1, :] = stretched[1, :]
        covariance[:, 1] = stretched[:, 1]
    else:
        covariance[1, :] = covariance[:, 1] = 0.0
    latent_factor = psd_factor(covariance)
    time_dof = np.clip(n_entries - np.where(fits_stretch, 2, 1), 0, None).sum()
    amplitude_dof = np.clip(n_entries - 1, 0, None).sum()
    residual_std = np.array(
        [
            np.sqrt((leftover[:, 0] ** 2).sum() / time_dof) if time_dof else 0.0,
            np.sqrt((leftover[:, 1] ** 2).sum() / amplitude_dof)
            if amplitude_dof
            else 0.0,
        ]
    )
    return latent_factor, residual_std


def draw_deviations(
    latent_factor, residual_std, slot_time, sample, n_samples, rng, scales
):
    """Deviations from the centers of every entry of ``n_samples`` samples.

    Parameters
    ----------
    latent_factor : ndarray of shape (n_samples, 3, 3)
        Factor of the latent covariance of every sample's class.
    residual_std : ndarray of shape (n_samples, 2)
    slot_time : ndarray of shape (n_entries,)
    sample : ndarray of int of shape (n_entries,)
    n_samples : int
    rng : RandomState instance
    scales : tuple of float
        Factors on the drawn time and log-amplitude deviations.

    Returns
    -------
    deviations : ndarray of shape (n_entries, 2)
    """
    latents = np.einsum(
        "nij,nj->ni", latent_factor, rng.standard_normal((n_samples, 3))
    )
    per = np.maximum(np.bincount(sample, minlength=n_samples), 1)
    centered_time = (
        slot_time - (_segment_sums(slot_time, sample, n_samples) / per)[sample]
    )
    noise = rng.standard_normal((len(sample), 2)) * residual_std[sample]
    deviations = np.column_stack(
        [
            latents[sample, 0] + latents[sample, 1] * centered_time + noise[:, 0],
            latents[sample, 2] + noise[:, 1],
        ]
    )
    return deviations * np.asarray(scales)

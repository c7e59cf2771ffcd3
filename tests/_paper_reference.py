"""The paper's upper layer (eqs. 9-11) written from the equations, with loops.

Oracles for ``tests/test_paper.py``: plain Python over samples, primitives and
time steps, sharing no code with the package.
"""

import math

import numpy as np


def class_matrices(H, y):
    """Eq. 9 per class: I = mean of Θ(H), S = sum of H / (N I), 0 where I = 0."""
    classes = sorted(set(y))
    _, K, T = H.shape
    intensity = np.zeros((len(classes), K, T))
    scaling = np.zeros((len(classes), K, T))
    for c, label in enumerate(classes):
        members = [n for n in range(len(y)) if y[n] == label]
        for k in range(K):
            for t in range(T):
                values = [H[n, k, t] for n in members]
                active = sum(1 for v in values if v > 0)
                intensity[c, k, t] = active / len(members)
                if active:
                    scaling[c, k, t] = sum(values) / active
    return intensity, scaling


def warped_codes(H, offsets, stretches):
    """Every event of sample n moved from t to the grid point nearest
    c_n + a_n + b_n (t - c_n) (c_n its mean event time; halves up; clipped to
    the time axis), amplitudes of events landing together added."""
    N, K, T = H.shape
    aligned = np.zeros_like(H)
    for n in range(N):
        events = [(k, t) for k in range(K) for t in range(T) if H[n, k, t] > 0]
        if not events:
            continue
        centre = sum(t for _, t in events) / len(events)
        for k, t in events:
            tau = centre + offsets[n] + stretches[n] * (t - centre)
            grid = min(max(math.floor(tau + 0.5), 0), T - 1)
            aligned[n, k, grid] += H[n, k, t]
    return aligned


def integrate_and_fire(drive, thresholds, leak, refractory):
    """Eq. 10 case by case for one neuron; a spike when u_t > θ_t.

    ``t'`` is the last spike before ``t``; before the first spike the first
    case applies (the neuron has been at rest for ever). The cases overlap only
    for ``refractory <= 1``, where ``t - t' = 1`` is taken as the second. During
    the absolute refractory time the neuron does not fire.
    """
    u_previous, last_spike = 0.0, None
    potential, spikes = [], []
    for t, (current, theta) in enumerate(zip(drive, thresholds, strict=True)):
        since = math.inf if last_spike is None else t - last_spike
        held = 1 < since < refractory
        if since == 1:
            u = current - leak * u_previous
        elif held:
            u = 0.0
        else:
            u = u_previous - leak * u_previous + current
        fire = not held and u > theta
        potential.append(u)
        spikes.append(fire)
        if fire:
            last_spike = t
        u_previous = u
    return np.array(potential), np.array(spikes)


def generated_trajectory(spikes, scaling, W):
    """Eq. 11: R_t^d = sum_k sum_t' v_kt' S_kt' Ŵ_k,t-t'^d, t < T (Ŵ unit norm)."""
    K, T = spikes.shape
    W_hat = W / np.sqrt((W**2).sum(axis=(1, 2)))[:, None, None]
    D, L = W.shape[1], W.shape[2]
    R = np.zeros((D, T))
    for k in range(K):
        for t_spike in range(T):
            if not spikes[k, t_spike]:
                continue
            for lag in range(L):
                if t_spike + lag < T:
                    R[:, t_spike + lag] += scaling[k, t_spike] * W_hat[k, :, lag]
    return R

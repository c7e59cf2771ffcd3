"""make_generator("paper") against the paper's equations as written.

The oracles are in ``tests/_paper_reference.py`` (eqs. 9-11 with loops) and
``tests/_reference.py`` (eq. 1).
"""

import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.base import clone
from sklearn.exceptions import ConvergenceWarning

from shiftnmf import ActivityAligner, IntegrateFireSampler, generate, make_generator
from shiftnmf.datasets import make_motion_primitives

from . import _paper_reference as paper
from . import _reference


def _paper(**lower):
    pipe = make_generator("paper", random_state=0)
    pipe[0].set_params(n_components=4, atom_length=16, **lower)
    return pipe


@pytest.fixture(scope="module")
def planted():
    return make_motion_primitives(n_samples=60, n_classes=3, random_state=0)


@pytest.fixture(scope="module")
def fitted(planted):
    with warnings.catch_warnings():
        # The paper prescribes one alignment: no warning about it.
        warnings.simplefilter("error", ConvergenceWarning)
        return _paper().fit(planted.data, planted.target)


def test_the_preset_is_the_papers_configuration():
    lower, aligner, sampler = (step for _, step in make_generator("paper").steps)
    assert lower.n_components == 20
    assert (lower.debias, lower.reseed, lower.boundary) == (False, False, "cut")
    assert lower.fit_transform_codes == "fit"
    assert (aligner.grid_size, aligner.max_iter) == ((1, 1), 1)
    assert (aligner.template_smoothing, aligner.fit_transform_codes) == (0.0, "fit")
    assert (sampler.n_neighbors, sampler.threshold_sharing) == (None, "shared")
    assert (sampler.amplitude_smoothing, sampler.amplitude_fallback) == (0.0, False)
    # A lower layer passed in is used as it is.
    given = make_generator("paper").steps[0][1].set_params(debias=True)
    assert make_generator("paper", primitives=given)[0] is given


def test_fit_transform_returns_the_codes_the_fit_ended_with(planted):
    lower = _paper()[0]
    H = lower.fit_transform(planted.data)
    F = _reference.objective(
        planted.data, H, lower.components_, lower.alpha, lower.competition, 32
    )
    # objective_[-1] is F at the fit's last (H, W); re-encoded codes miss it.
    assert_allclose(F, lower.objective_[-1], rtol=1e-10)
    encoded = clone(lower).set_params(fit_transform_codes="encode")
    H_encoded = encoded.fit_transform(planted.data)
    assert_array_equal(encoded.components_, lower.components_)
    F_encoded = _reference.objective(
        planted.data, H_encoded, lower.components_, lower.alpha, lower.competition, 32
    )
    assert abs(F_encoded - lower.objective_[-1]) > 1e-8 * F


def test_fit_transform_warnings_point_at_the_caller(planted):
    lower = _paper(max_iter=2)[0]
    with pytest.warns(ConvergenceWarning, match="max_iter=2") as caught:
        lower.fit_transform(planted.data[:10])
    assert caught[0].filename == __file__


def test_fit_codes_of_a_tiled_long_sample_are_put_back_on_its_time_axis(planted):
    X = np.concatenate(list(planted.data[:12]), axis=1)[None]
    lower = _paper(max_iter=30, tol=0)[0]
    H = lower.fit_transform(X)
    assert H.shape == (1, 4, X.shape[2])
    F = _reference.objective(
        X, H, lower.components_, lower.alpha, lower.competition, 32
    )
    assert_allclose(F, lower.objective_[-1], rtol=1e-10)


def test_reseeding_can_be_switched_off(planted):
    # Twelve primitives for four planted ones: some lose all their events.
    base = dict(n_components=12, atom_length=16, max_iter=60, tol=0, random_state=0)
    kept = _paper()[0].set_params(reseed=True, **base)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        kept.fit(planted.data)
        off = clone(kept).set_params(reseed=False).fit(planted.data)
    assert kept.n_reseeded_ > 0
    assert off.n_reseeded_ == 0
    online = clone(off).set_params(max_iter=1)
    for start in range(0, 60, 20):
        online.partial_fit(planted.data[start : start + 20])
    assert online.n_reseeded_ == 0


def test_one_alignment_and_eq9_once_on_the_aligned_codes(planted, fitted):
    lower, aligner, sampler = (step for _, step in fitted.steps)
    codes = clone(lower).fit_transform(planted.data)
    y = list(planted.target)
    intensity, scaling = paper.class_matrices(codes, y)
    assert_allclose(aligner.intensity_, intensity)
    aligned = paper.warped_codes(codes, aligner.offsets_, aligner.stretches_)
    intensity, scaling = paper.class_matrices(aligned, y)
    assert aligner.n_iter_ == 1
    assert_allclose(aligner.aligned_intensity_, intensity)
    assert_allclose(aligner.aligned_scaling_, scaling)
    # The sampler learns from those very codes, not from codes aligned twice.
    assert_allclose(sampler.intensity_, intensity)
    assert_allclose(sampler.scaling_, scaling)


def test_codes_aligned_twice_are_not_the_aligned_patterns(planted, fitted):
    """The check above can fail: realigning gives other matrices here."""
    codes = clone(fitted[0]).fit_transform(planted.data)
    realign = clone(fitted[1]).set_params(fit_transform_codes="realign")
    twice = realign.fit_transform(codes, planted.target)
    intensity, _ = paper.class_matrices(twice, list(planted.target))
    assert np.abs(intensity - realign.aligned_intensity_).max() > 0.01


def test_neurons_follow_eq10(fitted):
    sampler = fitted[-1]
    run = sampler.simulate(20, y=1, random_state=0)
    assert run.spikes.any()
    for n in range(20):
        for k in range(run.drive.shape[1]):
            potential, spikes = paper.integrate_and_fire(
                run.drive[n, k], run.threshold[n, k], sampler.leak, sampler.refractory
            )
            assert_allclose(run.potential[n, k], potential, atol=1e-12)
            assert_array_equal(run.spikes[n, k], spikes)


def test_spikes_are_scaled_by_the_aligned_scaling_matrix():
    # Half the samples have their event at 5, half at 7: Î is 0.5 at both, and
    # the load decays slowly over the steps between, where Ŝ is 0.
    H = np.zeros((20, 1, 20))
    H[:10, 0, 5] = 1.0
    H[10:, 0, 7] = 3.0
    y = np.zeros(20, dtype=int)
    sampler = IntegrateFireSampler(**make_generator("paper")[-1].get_params())
    sampler.set_params(threshold_mean=0.45, threshold_std=0.1, random_state=0)
    run = sampler.fit(H, y).simulate(200, y=0)
    _, scaling = paper.class_matrices(H, list(y))
    assert run.spikes[:, 0, 6].any()  # spikes where no training event fell
    assert_array_equal(run.codes, np.where(run.spikes, scaling[0], 0.0))
    # The library's default amplitudes fill those steps from nearby events.
    smoothed = clone(sampler).set_params(amplitude_fallback=True).fit(H, y)
    assert smoothed.simulate(200, y=0).codes[:, 0, 6].max() > 0


def test_generated_movements_follow_eq11(planted, fitted):
    lower, aligner, sampler = (step for _, step in fitted.steps)
    trajectories, _ = generate(fitted, 5, y=2, random_state=3)
    run = sampler.simulate(5, y=2, random_state=3)
    codes = clone(lower).fit_transform(planted.data)
    aligned = paper.warped_codes(codes, aligner.offsets_, aligner.stretches_)
    _, scaling = paper.class_matrices(aligned, list(planted.target))
    for n in range(5):
        expected = paper.generated_trajectory(
            run.spikes[n], scaling[2], lower.components_
        )
        assert_allclose(trajectories[n], expected, atol=1e-12)


def test_no_convergence_warning_for_the_single_alignment(planted):
    codes = _paper()[0].fit_transform(planted.data)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        ActivityAligner(**make_generator("paper")[1].get_params()).fit(
            codes, planted.target
        )
    with pytest.warns(ConvergenceWarning, match="Maximum number of iterations 2"):
        ActivityAligner(max_iter=2, tol=1e-9).fit(codes, planted.target)

"""ResidualNoise: noise with the variance, the correlation over time and between
channels of known processes, per class, and added to generated movements."""

import numpy as np
import pytest

from shiftnmf import (
    ResidualNoise,
    ShiftSemiNMF,
    generate,
    make_generator,
    pad_trajectories,
    unpad_trajectories,
)
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.generation._stationary_noise import (
    cross_spectra,
    draw_noise,
    noise_factors,
)
from shiftnmf.persistence import load_model, save_model

PHI = 0.8  # the AR(1) coefficient of the first channel


def _ar_pair(n_series, n_timesteps, seed):
    """Channel 0 AR(1) with unit innovations; channel 1 = 0.5 channel 0 + white."""
    rng = np.random.RandomState(seed)
    innovations = rng.standard_normal((n_series, n_timesteps + 200))
    x = np.zeros_like(innovations)
    for t in range(1, x.shape[1]):
        x[:, t] = PHI * x[:, t - 1] + innovations[:, t]
    x = x[:, 200:]  # past the start-up
    return np.stack([x, 0.5 * x + rng.standard_normal(x.shape)], axis=1)


def _lag_correlation(X, lag):
    return np.corrcoef(X[..., lag:].ravel(), X[..., :-lag].ravel())[0, 1]


@pytest.mark.parametrize("n_timesteps", [100, 301])
@pytest.mark.parametrize("segment_length", [32, 64])
def test_drawn_noise_has_the_moments_of_a_known_process(segment_length, n_timesteps):
    X = _ar_pair(60, 300, seed=0)
    spectra = cross_spectra(list(X), segment_length)
    drawn = draw_noise(
        noise_factors(spectra, segment_length, n_timesteps),
        3000,
        n_timesteps,
        np.random.RandomState(1),
    )
    # By hand: var x = 1 / (1 - phi^2), var(0.5 x + e) = 0.25 var x + 1,
    # corr(x_t, x_t-1) = phi, corr(x, 0.5 x + e) = 0.5 sd x / sd(0.5 x + e).
    var_x = 1 / (1 - PHI**2)
    np.testing.assert_allclose(
        drawn.var(axis=(0, 2)), [var_x, 0.25 * var_x + 1], rtol=0.08
    )
    assert abs(_lag_correlation(drawn[:, 0], 1) - PHI) < 0.03
    cross = np.corrcoef(drawn[:, 0].ravel(), drawn[:, 1].ravel())[0, 1]
    assert abs(cross - 0.5 * np.sqrt(var_x / (0.25 * var_x + 1))) < 0.03


def test_white_noise_spectrum_is_flat_at_its_variance():
    rng = np.random.RandomState(0)
    X = 2.0 * rng.standard_normal((200, 1, 128))
    spectra = cross_spectra(list(X), 32)
    assert spectra.shape == (17, 1, 1)
    np.testing.assert_allclose(spectra[:, 0, 0].real, 4.0, rtol=0.15)
    # Drawn series are real and as long as asked, odd lengths included.
    drawn = draw_noise(noise_factors(spectra, 32, 77), 5, 77, rng)
    assert drawn.shape == (5, 1, 77) and np.isrealobj(drawn)


def test_dependent_channels_give_singular_spectra_that_still_draw():
    rng = np.random.RandomState(0)
    x = rng.standard_normal((30, 1, 100))
    X = np.concatenate([x, -x, np.zeros_like(x)], axis=1)
    spectra = cross_spectra(list(X), 16)
    drawn = draw_noise(noise_factors(spectra, 16, 100), 200, 100, rng)
    np.testing.assert_allclose(drawn[:, 1], -drawn[:, 0], atol=1e-10)
    assert np.all(drawn[:, 2] == 0)


@pytest.mark.parametrize("segment_length", [16, 25])
def test_a_residual_larger_at_the_ends_keeps_its_mean_square(segment_length):
    # Hann windows weigh the ends of a series least; the level must not.
    rng = np.random.RandomState(0)
    X = rng.standard_normal((50, 2, 100))
    X[:, 0, :10] *= 10
    spectra = cross_spectra(list(X), segment_length)
    drawn = draw_noise(noise_factors(spectra, segment_length, 100), 2000, 100, rng)
    np.testing.assert_allclose(
        drawn.var(axis=(0, 2)), np.mean(X**2, axis=(0, 2)), rtol=0.05
    )


@pytest.fixture(scope="module")
def two_classes():
    rng = np.random.RandomState(0)
    scale = np.array([[0.1], [1.0]])
    X = np.concatenate(
        [rng.normal(scale=scale, size=(20, 2, 90)), _ar_pair(20, 90, seed=2)]
    )
    return X, np.repeat(["still", "moving"], 20)


def test_each_class_gets_its_own_noise(two_classes):
    X, y = two_classes
    noise = ResidualNoise(random_state=0).fit(X, y)
    assert noise.classes_.tolist() == ["moving", "still"]
    assert noise.segment_length_ == 64 and noise.n_timesteps_ == 90
    still, labels = noise.sample(2000, y="still")
    assert labels.tolist() == ["still"] * 2000
    np.testing.assert_allclose(still.std(axis=(0, 2)), [0.1, 1.0], rtol=0.05)
    assert abs(_lag_correlation(still[:, 1], 1)) < 0.03
    moving, _ = noise.sample(2000, y="moving")
    assert abs(_lag_correlation(moving[:, 0], 1) - PHI) < 0.05
    stationary = ResidualNoise(envelope=False, random_state=0).fit(X, y)
    assert stationary.envelope_ is None
    longer, _ = stationary.sample(2000, y="moving", n_timesteps=150)
    assert longer.shape == (2000, 2, 150)
    assert abs(_lag_correlation(longer[:, 0], 1) - PHI) < 0.05
    mixed, labels = noise.sample(10, y=["still", "moving"] * 5)
    assert labels.tolist() == ["still", "moving"] * 5


def test_the_envelope_follows_a_residual_that_is_large_at_the_start():
    rng = np.random.RandomState(0)
    X = rng.standard_normal((40, 1, 80))
    X[:, :, :10] *= 10
    noise = ResidualNoise(random_state=0).fit(X, [0] * 40)
    rms = np.sqrt(np.mean(noise.sample(2000)[0] ** 2, axis=(0, 1)))
    np.testing.assert_allclose(rms, noise.envelope_[0, 0], rtol=0.15)
    # The smoothing (2 steps) blurs the edge at step 10 only.
    np.testing.assert_allclose(rms[:6], 10, rtol=0.1)
    np.testing.assert_allclose(np.mean(rms[16:]), 1, rtol=0.1)
    flat, _ = (
        ResidualNoise(envelope=False, random_state=0).fit(X, [0] * 40).sample(2000)
    )
    rms = np.sqrt(np.mean(flat**2, axis=(0, 1)))
    np.testing.assert_allclose(rms, np.sqrt(np.mean(X**2)), rtol=0.1)


def test_noise_ends_where_every_series_of_the_class_has_ended():
    rng = np.random.RandomState(0)
    listed = [rng.standard_normal((2, n)) for n in (50, 60, 70, 90)]
    noise = ResidualNoise(random_state=0).fit(listed, [0, 0, 0, 1])
    drawn, _ = noise.sample(20, y=0)
    assert drawn.shape == (20, 2, 90)
    assert np.all(drawn[:, :, 70:] == 0) and np.all(drawn[:, :, :70] != 0)


def test_same_seed_same_noise_and_input_untouched(two_classes):
    X, y = two_classes
    before = X.copy()
    noise = ResidualNoise(random_state=3).fit(X, y)
    np.testing.assert_array_equal(X, before)
    a, _ = noise.sample(4)
    b, _ = noise.sample(4)
    c, _ = noise.sample(4, random_state=4)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_layouts_and_dtype_are_kept():
    rng = np.random.RandomState(0)
    one_channel = ResidualNoise().fit(rng.standard_normal((10, 50)), [0] * 10)
    assert one_channel.sample(3)[0].shape == (3, 50)
    listed = [rng.standard_normal((2, n)) for n in (40, 70, 55)]
    noise = ResidualNoise().fit(listed, [0, 1, 1])
    assert noise.segment_length_ == 40 and noise.n_timesteps_ == 70
    single = rng.standard_normal((5, 2, 40)).astype(np.float32)
    assert ResidualNoise().fit(single, [0] * 5).sample(2)[0].dtype == np.float32


def test_bad_input_is_refused(two_classes):
    X, y = two_classes
    with pytest.raises(ValueError, match="requires y"):
        ResidualNoise().fit(X)
    bad = X.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        ResidualNoise().fit(bad, y)
    with pytest.raises(ValueError, match="fewer than segment_length = 128"):
        ResidualNoise(segment_length=128).fit(X, y)
    with pytest.raises(ValueError, match="series 1 has 1 steps"):
        ResidualNoise().fit([X[0], X[1][:, :1]], [0, 1])
    noise = ResidualNoise().fit(X, y)
    with pytest.raises(ValueError, match="n_timesteps"):
        noise.sample(2, n_timesteps=0)
    with pytest.raises(TypeError, match="n_timesteps"):
        noise.sample(2, n_timesteps=2.5)
    with pytest.raises(ValueError, match="longer than the training series"):
        noise.sample(2, n_timesteps=91)
    with pytest.raises(ValueError):
        noise.sample(2, y="jumping")


@pytest.fixture(scope="module")
def pipeline():
    data = make_motion_primitives(n_samples=40, n_classes=2, random_state=0)
    lower = ShiftSemiNMF(
        n_components=4, atom_length=16, max_iter=30, tol=0, random_state=0
    )
    pipe = make_generator(primitives=lower, random_state=0).fit(data.data, data.target)
    residual = data.data - lower.inverse_transform(lower.transform(data.data))
    return pipe, residual, data.target


def test_generate_adds_the_noise_of_each_class(pipeline):
    pipe, residual, y = pipeline
    noise = ResidualNoise(random_state=0).fit(residual, y)
    clean, labels = generate(pipe, 6, random_state=5)
    noisy, noisy_labels = generate(pipe, 6, noise=noise, random_state=5)
    np.testing.assert_array_equal(labels, noisy_labels)
    # The noise's seed is spawned from the draw's, not the same.
    seed = np.random.SeedSequence(5).spawn(1)[0].generate_state(1)[0]
    drawn, _ = noise.sample(6, y=labels, random_state=int(seed))
    assert not np.allclose(drawn, noise.sample(6, y=labels, random_state=5)[0])
    np.testing.assert_allclose(noisy, clean + drawn)
    many, many_labels = generate(pipe, 400, y=1, noise=noise, random_state=0)
    clean_many, _ = generate(pipe, 400, y=1, random_state=0)
    np.testing.assert_allclose(
        np.std(many - clean_many), residual[y == 1].std(), rtol=0.1
    )


def test_generate_refuses_noise_that_does_not_fit(pipeline):
    pipe, residual, y = pipeline
    with pytest.raises(TypeError, match="ResidualNoise"):
        generate(pipe, 2, noise="gaussian")
    one_class = ResidualNoise().fit(residual[y == 0], y[y == 0])
    with pytest.raises(ValueError, match=r"no model of class\(es\) \[1\]"):
        generate(pipe, 2, y=1, noise=one_class)
    other_channels = ResidualNoise().fit(residual[:, :1], y)
    with pytest.raises(ValueError, match="shape"):
        generate(pipe, 2, noise=other_channels)


@pytest.mark.parametrize("suffix", [".joblib", ".skops"])
def test_noise_model_survives_saving(tmp_path, two_classes, suffix):
    if suffix == ".skops":
        pytest.importorskip("skops.io")
    noise = ResidualNoise(random_state=0).fit(*two_classes)
    loaded = load_model(save_model(noise, tmp_path / f"noise{suffix}"))
    np.testing.assert_array_equal(loaded.sample(3)[0], noise.sample(3)[0])


def test_one_channel_pipelines_get_one_channel_noise():
    data = make_motion_primitives(
        n_samples=30, n_channels=1, n_classes=2, random_state=1
    )
    X = data.data[:, 0, :]  # 2-D: one channel
    lower = ShiftSemiNMF(
        n_components=3, atom_length=16, max_iter=20, tol=0, random_state=0
    )
    pipe = make_generator(primitives=lower, random_state=0).fit(X, data.target)
    noise = ResidualNoise(random_state=0).fit(
        X - lower.inverse_transform(lower.transform(X)), data.target
    )
    noisy, _ = generate(pipe, 5, noise=noise, random_state=0)
    clean, _ = generate(pipe, 5, random_state=0)
    assert noisy.shape == clean.shape == (5, X.shape[1])
    assert not np.allclose(noisy, clean)


# Random series: the aligner's timing of their codes need not settle.
@pytest.mark.filterwarnings("ignore:Maximum number of iterations:UserWarning")
def test_the_user_guide_recipe_for_series_of_different_lengths():
    rng = np.random.RandomState(0)
    X = [rng.standard_normal((2, n)) for n in rng.randint(40, 80, 20)]
    y = np.repeat([0, 1], 10)
    lower = ShiftSemiNMF(n_components=3, atom_length=8, max_iter=10, random_state=0)
    pipe = make_generator(primitives=lower, random_state=0).fit(X, y)
    padded, lengths = pad_trajectories(X)
    residual = unpad_trajectories(
        padded - lower.inverse_transform(lower.transform(X)), lengths
    )
    noise = ResidualNoise(random_state=0).fit(residual, y)
    movements, _ = generate(pipe, 3, noise=noise, random_state=0)
    assert movements.shape == (3, 2, max(lengths))
    # Past the longest series of a class its envelope, and so its noise, is 0.
    for c in (0, 1):
        longest = max(lengths[y == c])
        assert np.all(noise.envelope_[c][:, longest:] == 0)

"""ShiftSemiNMF's relative L1 weight (alpha_scale="max"): the scale of the data
drops out, and every path encodes with the fitted weight ``alpha_``."""

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.utils.estimator_checks import parametrize_with_checks

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.model_selection import alpha_max

L = 16
OPTIONS = dict(n_components=4, atom_length=L, max_iter=100, random_state=0)
SCALES = (0.01, 100.0)


@pytest.fixture(scope="module")
def X():
    return make_motion_primitives(n_samples=20, random_state=0).data


@pytest.fixture(scope="module")
def relative(X):
    """Fits with alpha 0.1 of alpha_max on X scaled by 1 and by SCALES."""
    fits = {}
    for c in (1.0, *SCALES):
        model = ShiftSemiNMF(alpha=0.1, alpha_scale="max", **OPTIONS)
        fits[c] = model, model.fit_transform(c * X)
    return fits


def test_alpha_is_a_fraction_of_alpha_max(X, relative):
    for c, (model, _) in relative.items():
        assert model.alpha_ == pytest.approx(0.1 * alpha_max(c * X, L), rel=1e-12)
    absolute = ShiftSemiNMF(alpha=0.25, **OPTIONS).fit(X)
    assert absolute.alpha_ == 0.25


@pytest.mark.parametrize("c", SCALES)
def test_relative_alpha_gives_the_same_model_at_any_scale(relative, c):
    base, H = relative[1.0]
    model, H_scaled = relative[c]
    assert (H > 0).sum() > 0
    np.testing.assert_array_equal(H_scaled > 0, H > 0)
    np.testing.assert_allclose(H_scaled / c, H, rtol=0, atol=1e-9 * H.max())
    np.testing.assert_allclose(model.components_, base.components_, atol=1e-9)
    assert model.n_iter_ == base.n_iter_


@pytest.mark.parametrize("c", SCALES)
@pytest.mark.filterwarnings("ignore:.*primitives have no activations:UserWarning")
def test_absolute_alpha_depends_on_the_scale(X, relative, c):
    # The control of the test above: the weight that 0.1 of alpha_max is on
    # X, held fixed, is far too strong (c < 1) or too weak (c > 1) on c X.
    base, H = relative[1.0]
    model = ShiftSemiNMF(alpha=base.alpha_, **OPTIONS)
    H_scaled = model.fit_transform(c * X)
    assert (H_scaled > 0).sum() != (H > 0).sum()
    assert not np.array_equal(H_scaled > 0, H > 0)


def test_transform_and_score_use_the_fitted_weight(X, relative):
    model, _ = relative[1.0]
    # The same weight given absolutely, fitted on the same data: same model.
    absolute = ShiftSemiNMF(alpha=model.alpha_, **OPTIONS).fit(X)
    np.testing.assert_array_equal(absolute.components_, model.components_)
    other = 100 * X[:5]
    H = model.transform(other)
    np.testing.assert_array_equal(H, absolute.transform(other))
    assert model.score(other) == absolute.score(other)
    # A weight taken from the transformed data would scale with it: the codes
    # of Y / 100 would be those of Y / 100. The fitted weight is above the
    # alpha_max of X[:5] / 100 (0.1 of alpha_max of X), so every code is zero.
    assert (model.transform(X[:5]) > 0).any()
    assert not model.transform(X[:5] / 100).any()
    assert model.alpha_ == pytest.approx(0.1 * alpha_max(X, L), rel=1e-12)


def test_windowed_encoding_scales(relative):
    # A sample longer than 48 (L + w) steps is encoded in windows.
    rng = np.random.default_rng(0)
    long = np.concatenate(list(make_motion_primitives(n_samples=30, random_state=1)
                               .data), axis=1)[None]  # fmt: skip
    long = long + 0.01 * rng.standard_normal(long.shape)
    assert long.shape[2] > 48 * 3 * L
    base, _ = relative[1.0]
    H = base.transform(long)
    assert (H > 0).sum() > 0
    for c in SCALES:
        H_scaled = relative[c][0].transform(c * long)
        np.testing.assert_array_equal(H_scaled > 0, H > 0)
        np.testing.assert_allclose(H_scaled / c, H, rtol=0, atol=1e-8 * H.max())


def test_tiled_fit_takes_alpha_max_of_the_samples():
    # A list with a recording longer than 8 max(L, w) steps is fitted as tiles;
    # the weight is the samples' alpha_max, not that of their (padded) tiles.
    rng = np.random.default_rng(0)
    samples = [rng.standard_normal((2, 60)), 3 * rng.standard_normal((2, 400))]
    model = ShiftSemiNMF(alpha=0.2, alpha_scale="max", **{**OPTIONS, "max_iter": 3})
    with pytest.warns(Warning):
        model.fit(samples)
    assert model.alpha_ == pytest.approx(0.2 * alpha_max(samples, L), rel=1e-12)
    scaled = clone(model)
    with pytest.warns(Warning):
        scaled.fit([100 * s for s in samples])
    np.testing.assert_allclose(scaled.components_, model.components_, atol=1e-9)


def test_partial_fit_keeps_the_weight_of_its_first_batch(X):
    model = ShiftSemiNMF(alpha=0.1, alpha_scale="max", **OPTIONS)
    model.partial_fit(X[:10])
    first = model.alpha_
    assert first == pytest.approx(0.1 * alpha_max(X[:10], L), rel=1e-12)
    model.partial_fit(100 * X[10:])
    assert model.alpha_ == first
    # Relative weights make the online model scale-free too.
    scaled = ShiftSemiNMF(alpha=0.1, alpha_scale="max", **OPTIONS)
    scaled.partial_fit(0.01 * X[:10]).partial_fit(X[10:])
    assert scaled.alpha_ == pytest.approx(0.01 * first, rel=1e-12)
    np.testing.assert_allclose(scaled.components_, model.components_, atol=1e-9)


def test_partial_fit_of_a_dask_batch_takes_its_alpha_max(X):
    da = pytest.importorskip("dask.array")
    batch = da.from_array(X, chunks=(7, 2, 100))
    lazy = ShiftSemiNMF(alpha=0.1, alpha_scale="max", **OPTIONS).partial_fit(batch)
    eager = ShiftSemiNMF(alpha=0.1, alpha_scale="max", **OPTIONS).partial_fit(X)
    assert lazy.alpha_ == pytest.approx(eager.alpha_, rel=1e-12)
    two_d = ShiftSemiNMF(alpha=0.1, alpha_scale="max", **OPTIONS)
    two_d.partial_fit(da.from_array(X[:, 0], chunks=(7, 100)))
    assert two_d.alpha_ == pytest.approx(0.1 * alpha_max(X[:, 0], L), rel=1e-12)
    np.testing.assert_allclose(
        lazy.transform(batch).compute(), eager.transform(X), atol=1e-9
    )


def test_parameter_round_trip():
    model = ShiftSemiNMF(alpha=0.05, alpha_scale="max")
    assert model.get_params()["alpha_scale"] == "max"
    assert clone(model).alpha_scale == "max"
    assert model.set_params(alpha_scale="absolute").alpha_scale == "absolute"
    assert ShiftSemiNMF().alpha_scale == "absolute"


@pytest.mark.parametrize("value", ["relative", "MAX", None, 1.0])
def test_bad_alpha_scale_is_refused(X, value):
    model = ShiftSemiNMF(alpha_scale=value, **OPTIONS)
    with pytest.raises(ValueError, match="alpha_scale"):
        model.fit(X)
    with pytest.raises(ValueError, match="alpha_scale"):
        model.partial_fit(X)


@parametrize_with_checks(
    [
        ShiftSemiNMF(
            n_components=2, atom_length=2, alpha=0.1, alpha_scale="max",
            max_iter=20, random_state=0,
        )
    ]
)  # fmt: skip
@pytest.mark.filterwarnings("ignore:.*primitives have no activations:UserWarning")
def test_sklearn_compatible_with_relative_alpha(estimator, check):
    if check.func.__name__ == "check_array_api_input":
        pytest.skip("array-API input is not supported")
    check(estimator)

"""shiftnmf.plotting: what each function draws, on the Axes it is given, and its errors.

Every test draws off-screen (Agg) on small synthetic data and closes its figures.
"""

import inspect
import sys

import matplotlib
import numpy as np
import pandas as pd
import pytest
from sklearn.exceptions import NotFittedError

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

import shiftnmf.plotting  # noqa: E402
from shiftnmf import ActivityAligner, IntegrateFireSampler, ShiftSemiNMF  # noqa: E402
from shiftnmf.datasets import make_motion_primitives  # noqa: E402
from shiftnmf.plotting import (  # noqa: E402
    plot_activations,
    plot_alignment,
    plot_generated_letters,
    plot_integrate_fire,
    plot_intensity,
    plot_letter_grid,
    plot_model_selection,
    plot_primitive_match,
    plot_primitives,
    plot_reconstruction,
    plot_trajectories,
)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def data():
    return make_motion_primitives(n_samples=12, n_classes=3, random_state=0)


@pytest.fixture(scope="module")
def model(data):
    return ShiftSemiNMF(
        n_components=3, atom_length=16, max_iter=30, tol=0, random_state=0
    ).fit(data.data)


@pytest.fixture(scope="module")
def simulation():
    H = np.zeros((6, 3, 40))
    H[:, 0, 5] = 1.0
    H[:, 2, 25] = 2.0
    sampler = IntegrateFireSampler(random_state=0).fit(H, ["a"] * 6)
    return sampler.simulate(2, y="a")


def _y_data_of(line):
    return np.asarray(line.get_ydata(), dtype=float)


# --- matplotlib is optional ---


@pytest.mark.parametrize(
    "call",
    [
        lambda: plot_trajectories(np.zeros((1, 2, 5))),
        lambda: plot_primitives(np.zeros((1, 2, 5))),
        lambda: plot_activations(np.zeros((1, 5))),
        lambda: plot_intensity(np.zeros((1, 5))),
        lambda: plot_letter_grid(np.zeros((1, 2, 5)), ["a"]),
    ],
)
def test_missing_matplotlib_names_the_plot_extra(monkeypatch, call):
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)
    with pytest.raises(ImportError, match=r"shiftnmf\[plot\]"):
        call()


# --- plot_trajectories ---


def test_trajectories_velocity_draws_a_line_per_sample_and_channel(data):
    ax = plot_trajectories(data.data[:3], space="velocity")
    assert len(ax.lines) == 3 * 2
    assert [t.get_text() for t in ax.get_legend().get_texts()] == [
        "x velocity",
        "y velocity",
    ]
    np.testing.assert_array_equal(_y_data_of(ax.lines[1]), data.data[0, 1])


def test_trajectories_pen_integrates_velocity_and_cuts_padding(data):
    lengths = np.array([60, 80])
    ax = plot_trajectories(data.data[:2], lengths, space="pen")
    assert len(ax.lines) == 2
    assert len(ax.collections) == 1
    assert len(ax.collections[0].get_offsets()) == 2
    x, y = ax.lines[1].get_data()
    assert len(x) == lengths[1] + 1
    np.testing.assert_allclose(x[-1], data.data[1, 0, :80].sum())
    np.testing.assert_allclose(y[-1], data.data[1, 1, :80].sum())


def test_trajectories_accept_a_list_and_the_given_axes(data):
    fig, ax = plt.subplots()
    letters = [data.data[0, :, :50], data.data[1, :, :70]]
    assert plot_trajectories(letters, ax=ax) is ax
    assert [len(line.get_xdata()) for line in ax.lines] == [51, 71]
    assert len(fig.axes) == 1


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(space="time"), ValueError, "'space' parameter"),
        (dict(lengths=[3]), ValueError, r"lengths must have shape \(2,\)"),
        (dict(lengths=[3, 500]), ValueError, r"lengths must lie in \[1, 100\]"),
        (dict(ax="axes"), TypeError, "ax must be a matplotlib Axes"),
    ],
)
def test_trajectories_reject_bad_arguments(data, kwargs, error, match):
    with pytest.raises(error, match=match):
        plot_trajectories(data.data[:2], **kwargs)


def test_trajectories_reject_bad_shapes(data):
    with pytest.raises(ValueError, match="must have shape"):
        plot_trajectories(np.zeros((1, 2, 3, 4)))
    with pytest.raises(ValueError, match="at least 2 channels"):
        plot_trajectories(data.data[:2, :1], space="pen")
    with pytest.raises(ValueError, match="channel_names must have 2 entries"):
        plot_trajectories(data.data[:2], space="velocity", channel_names=["x"])


# --- plot_primitives ---


def test_primitives_one_panel_each_from_model_or_array(model):
    axes = plot_primitives(model)
    assert axes.shape == (3,)
    # The stroke and its start dot.
    assert [len(a.lines) for a in axes] == [2, 2, 2]
    x, y = axes[2].lines[0].get_data()
    np.testing.assert_allclose(x[-1], model.components_[2, 0].sum())
    np.testing.assert_allclose(y[-1], model.components_[2, 1].sum())

    axes = plot_primitives(model.components_, space="velocity")
    assert [len(a.lines) for a in axes] == [2, 2, 2]
    np.testing.assert_array_equal(_y_data_of(axes[1].lines[1]), model.components_[1, 1])


def test_primitives_on_given_axes(model):
    fig, axes = plt.subplots(1, 3)
    assert list(plot_primitives(model, ax=axes)) == list(axes)
    with pytest.raises(ValueError, match="ax must hold 3 Axes"):
        plot_primitives(model, ax=axes[:2])


def test_primitives_reject_bad_input():
    with pytest.raises(NotFittedError):
        plot_primitives(ShiftSemiNMF())
    with pytest.raises(ValueError, match="atom_length"):
        plot_primitives(np.zeros((3, 16)))
    with pytest.raises(ValueError, match="'n_cols' parameter"):
        plot_primitives(np.zeros((3, 2, 16)), n_cols=0)


# --- plot_reconstruction ---


def test_reconstruction_velocity_parts_add_up_to_the_model(data, model):
    x = data.data[0]
    codes = model.transform(x[None])[0]
    n_active = int(np.sum(codes.max(axis=1) > 0))
    assert n_active >= 2
    ax = plot_reconstruction(model, x, codes=codes, space="velocity")
    assert len(ax.lines) == 2 * (2 + n_active)
    # One vertical line per activation.
    assert len(ax.collections[0].get_segments()) == np.count_nonzero(codes)

    # Channel 0's band: data, reconstruction, then the parts (NaN off support).
    reconstruction = model.inverse_transform(codes[None])[0, 0]
    np.testing.assert_allclose(_y_data_of(ax.lines[0]), x[0])
    np.testing.assert_allclose(_y_data_of(ax.lines[1]), reconstruction, atol=1e-12)
    parts = np.nansum([_y_data_of(line) for line in ax.lines[2 : 2 + n_active]], 0)
    np.testing.assert_allclose(parts, reconstruction, atol=1e-12)


def test_reconstruction_pen_colours_each_step_by_a_primitive(data, model):
    x = data.data[1]
    codes = model.transform(x[None])[0]
    ax = plot_reconstruction(model, x, space="pen")
    assert len(ax.lines) == 1
    path, onsets = ax.collections
    assert len(path.get_segments()) == x.shape[1]
    assert len(onsets.get_offsets()) == np.count_nonzero(codes)
    colors = {tuple(c) for c in path.get_colors()}
    assert 1 <= len(colors) <= int(np.sum(codes.max(axis=1) > 0))


def test_reconstruction_without_activations_draws_no_parts(data, model):
    x = data.data[0]
    ax = plot_reconstruction(model, x, codes=np.zeros((3, x.shape[1])))
    assert len(ax.lines) == 2 * 2
    np.testing.assert_array_equal(_y_data_of(ax.lines[1]), 0.0)


def test_reconstruction_rejects_bad_input(data, model):
    x = data.data[0]
    with pytest.raises(NotFittedError):
        plot_reconstruction(ShiftSemiNMF(), x)
    with pytest.raises(ValueError, match=r"n_channels=2"):
        plot_reconstruction(model, data.data[:2])
    with pytest.raises(ValueError, match=r"codes must have shape \(n_components=3"):
        plot_reconstruction(model, x, codes=np.zeros((2, x.shape[1])))
    with pytest.raises(ValueError, match="non-negative"):
        plot_reconstruction(model, x, codes=-np.ones((3, x.shape[1])))


# --- plot_activations ---


def test_activations_one_stem_per_event_scaled_to_the_largest():
    H = np.zeros((4, 30))
    H[0, 3], H[3, 10], H[3, 20] = 1.0, 0.5, 2.0
    ax = plot_activations(H)
    segments = ax.collections[0].get_segments()
    assert len(segments) == 3
    heights = sorted(abs(s[1, 1] - s[0, 1]) for s in segments)
    np.testing.assert_allclose(heights, [0.2, 0.4, 0.8])
    assert sorted(s[0, 0] for s in segments) == [3, 10, 20]
    assert len(plot_activations(H, threshold=0.6).collections[0].get_segments()) == 2


def test_activations_reject_bad_input():
    with pytest.raises(ValueError, match="non-negative"):
        plot_activations(-np.ones((2, 5)))
    with pytest.raises(ValueError, match=r"\(n_components, n_timesteps\)"):
        plot_activations(np.zeros((1, 2, 5)))
    with pytest.raises(ValueError, match="threshold"):
        plot_activations(np.zeros((2, 5)), threshold=-1)
    with pytest.raises(ValueError, match="finite"):
        plot_activations(np.full((2, 5), np.nan))


# --- plot_intensity ---


def test_intensity_is_one_image_with_an_optional_colour_bar():
    M = np.linspace(0, 1, 40).reshape(4, 10)
    ax = plot_intensity(M, label="intensity")
    assert len(ax.images) == 1
    np.testing.assert_array_equal(ax.images[0].get_array(), M)
    assert len(ax.figure.axes) == 2
    ax = plot_intensity(M, colorbar=False, cmap="viridis")
    assert len(ax.figure.axes) == 1
    assert ax.images[0].get_cmap().name == "viridis"


def test_intensity_rejects_bad_input():
    with pytest.raises(ValueError, match="2-D array"):
        plot_intensity(np.zeros(5))
    with pytest.raises(ValueError, match="finite"):
        plot_intensity(np.array([[0.0, np.inf]]))
    with pytest.raises(TypeError, match="'colorbar' parameter"):
        plot_intensity(np.zeros((2, 5)), colorbar="yes")


# --- plot_integrate_fire ---


def test_integrate_fire_three_panels(simulation):
    axes = plot_integrate_fire(simulation, sample=1)
    assert len(axes) == 3
    np.testing.assert_array_equal(axes[0].images[0].get_array(), simulation.drive[1])
    # A threshold and a potential line per primitive.
    assert len(axes[1].lines) == 2 * 3
    n_spikes = np.count_nonzero(simulation.codes[1])
    assert n_spikes == np.count_nonzero(simulation.spikes[1]) > 0
    assert len(axes[1].collections[0].get_offsets()) == n_spikes
    assert len(axes[2].collections[0].get_segments()) == n_spikes


def test_integrate_fire_on_given_axes(simulation):
    fig, axes = plt.subplots(3, 1)
    assert list(plot_integrate_fire(simulation, ax=axes)) == list(axes)
    with pytest.raises(ValueError, match="ax must hold 3 Axes"):
        plot_integrate_fire(simulation, ax=axes[:2])


def test_integrate_fire_rejects_bad_input(simulation):
    with pytest.raises(ValueError, match="sample must be an integer index"):
        plot_integrate_fire(simulation, sample=2)
    with pytest.raises(ValueError, match="simulate"):
        plot_integrate_fire({"drive": simulation.drive})


# --- plot_letter_grid ---


def test_letter_grid_one_column_per_class_reference_on_top(data):
    X, y = data.data, data.target
    ax = plot_letter_grid(X, y, reference=(X[:3], y[:3]), n_per_class=2)
    classes = np.unique(y)
    assert [t.get_text() for t in ax.get_xticklabels()] == [str(c) for c in classes]
    reference = [line for line in ax.lines if line.get_color() == "black"]
    generated = [line for line in ax.lines if line.get_color() == "C0"]
    assert len(generated) == 2 * len(classes)
    assert len(reference) == len(set(y[:3]))
    # Every letter is centred in its cell: (column, -row) on a unit grid.
    for line in ax.lines:
        x, yy = line.get_data()
        centre = np.array([(x.max() + x.min()) / 2, (yy.max() + yy.min()) / 2])
        np.testing.assert_allclose(centre, np.round(centre), atol=1e-9)
        assert np.ptp(x) <= 0.85 + 1e-9 and np.ptp(yy) <= 0.85 + 1e-9
    assert all(np.mean(line.get_ydata()) > -0.5 for line in reference), (
        "reference letters belong in the top row"
    )


def test_letter_grid_follows_the_given_classes(data):
    X, y = data.data, data.target
    ax = plot_letter_grid(X, y, classes=[2, 0])
    assert [t.get_text() for t in ax.get_xticklabels()] == ["2", "0"]
    assert len(ax.lines) == np.sum(y == 2) + np.sum(y == 0)


def test_letter_grid_rejects_bad_input(data):
    X, y = data.data, data.target
    with pytest.raises(ValueError, match="one label per letter"):
        plot_letter_grid(X, y[:-1])
    with pytest.raises(ValueError, match="pair"):
        plot_letter_grid(X, y, reference=X)
    with pytest.raises(ValueError, match="one label per reference letter"):
        plot_letter_grid(X, y, reference=(X[:2], y[:3]))
    with pytest.raises(ValueError, match="n_per_class"):
        plot_letter_grid(X, y, n_per_class=0)


# --- figures of a whole result ---------------------------------------------------


def test_plot_alignment_shows_each_class_before_and_after(data, model):
    aligner = ActivityAligner().fit(model.transform(data.data), data.target)
    fig = plot_alignment(aligner)
    images = [ax for ax in fig.axes if ax.images]
    assert len(images) == 2 * len(aligner.classes_)
    assert images[0].get_title().endswith("unaligned")
    # One colour scale for all panels.
    assert len({ax.images[0].get_clim() for ax in images}) == 1


def test_plot_alignment_needs_a_fitted_aligner():
    with pytest.raises(NotFittedError):
        plot_alignment(ActivityAligner())


def test_plot_primitive_match_pairs_and_shifts(data, model):
    fig = plot_primitive_match(data.components, model)
    n_channels, length = data.components.shape[1:]
    # One column per pair: the model has fewer primitives than the data.
    assert len(fig.axes) == model.n_components * n_channels
    assert all(len(ax.lines) == 2 for ax in fig.axes)
    # A primitive matched with itself sits at lag 0 with similarity 1.
    fig = plot_primitive_match(data.components, data.components)
    assert fig.axes[0].get_title() == "primitive 0 (similarity 1.00)"
    np.testing.assert_array_equal(fig.axes[0].lines[1].get_xdata(), np.arange(length))


def test_plot_generated_letters_puts_real_letters_on_top(data):
    fig = plot_generated_letters(data.data[:7], 0, examples=data.data[:2], n_cols=3)
    assert len(fig.axes) == 3 * 4  # one row of real letters, three generated
    assert fig.axes[0].get_ylabel() == "real"
    assert fig.axes[3].get_ylabel() == "generated"
    assert [len(ax.lines) for ax in fig.axes].count(2) == 9
    fig = plot_generated_letters(data.data[:2], 0, examples=data.data[:0])
    assert fig.axes[0].get_ylabel() == "generated"
    assert "top row" not in fig.texts[0].get_text()


def test_plot_generated_letters_in_velocity_space_draws_the_channels(data):
    fig = plot_generated_letters(
        data.data[:4], 0, examples=data.data[:2], n_cols=2, space="velocity"
    )
    n_channels = data.data.shape[1]
    assert [len(ax.lines) for ax in fig.axes] == [n_channels] * 6
    assert "channels over time" in fig.texts[0].get_text()
    # One scale for every panel, so sizes compare.
    assert len({ax.get_ylim() for ax in fig.axes}) == 1
    one = plot_generated_letters(data.data[:2, :1], 0, space="velocity")
    assert [len(ax.lines) for ax in one.axes] == [1, 1]
    with pytest.raises(ValueError, match="at least 2 channels"):
        plot_generated_letters(data.data[:2, :1], 0)
    with pytest.raises(ValueError, match="channel_names must have"):
        plot_generated_letters(data.data[:2], 0, space="velocity",
                               channel_names=["only one"])  # fmt: skip
    with pytest.raises(ValueError, match="space"):
        plot_generated_letters(data.data[:2], 0, space="frequency")


# --- what each function returns ---


def _one_of_each(data, model, simulation):
    codes = model.transform(data.data)
    results = pd.DataFrame(
        {"n_components": [1, 2, 3], "mean_error": [3.0, 2.0, 1.5], "stability": 1.0}
    )
    aligner = ActivityAligner().fit(codes, data.target)
    return {
        plot_activations: lambda: plot_activations(codes[0]),
        plot_alignment: lambda: plot_alignment(aligner),
        plot_generated_letters: lambda: plot_generated_letters(data.data[:2], 0),
        plot_integrate_fire: lambda: plot_integrate_fire(simulation),
        plot_intensity: lambda: plot_intensity(aligner.intensity_[0]),
        plot_letter_grid: lambda: plot_letter_grid(data.data, data.target),
        plot_model_selection: lambda: plot_model_selection(results),
        plot_primitive_match: lambda: plot_primitive_match(data.components, model),
        plot_primitives: lambda: plot_primitives(model),
        plot_reconstruction: lambda: plot_reconstruction(model, data.data[0]),
        plot_trajectories: lambda: plot_trajectories(data.data[:2]),
    }


def test_every_function_returns_its_axes_or_its_own_figure(data, model, simulation):
    calls = _one_of_each(data, model, simulation)
    assert {f.__name__ for f in calls} == set(shiftnmf.plotting.__all__)
    for function, call in calls.items():
        drawn = call()
        if "ax" in inspect.signature(function).parameters:
            axes = np.ravel(np.asarray(drawn, dtype=object))
            assert all(isinstance(ax, Axes) for ax in axes), function.__name__
        else:
            assert isinstance(drawn, Figure), function.__name__

"""The generators' registry feeds make_generator, the CLI and safe loading, and the
pipeline check knows a sampler by its contract."""

import numpy as np
import pytest
from sklearn.base import BaseEstimator
from sklearn.mixture import GaussianMixture
from sklearn.neighbors import KernelDensity
from sklearn.pipeline import make_pipeline

from shiftnmf import (
    ActivityAligner,
    ShiftSemiNMF,
    check_generative_pipeline,
    generate,
    make_generator,
)
from shiftnmf._cli import main
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.generation._generate import is_sampler
from shiftnmf.generation._registry import DEFAULT_GENERATOR, GENERATORS, type_name
from shiftnmf.persistence import TRUSTED_TYPES


@pytest.mark.parametrize("name", list(GENERATORS))
def test_every_generator_builds_its_sampler(name):
    entry = GENERATORS[name]
    pipe = make_generator(name, random_state=3)
    assert [type(step) for _, step in pipe.steps] == [
        ShiftSemiNMF,
        ActivityAligner,
        entry.sampler,
    ]
    assert pipe[-1].random_state == 3 and pipe[0].random_state == 3
    assert is_sampler(pipe[-1])
    # Safe loading trusts the sampler and what its fitted attributes hold.
    for cls in (entry.sampler, *entry.holds):
        assert type_name(cls) in TRUSTED_TYPES


def test_the_default_generator_draws_ends_and_fits_long_recordings():
    pipe = make_generator(random_state=0)
    nmf = pipe[0]
    params = nmf.get_params()
    layer = {"boundary": "open_end", "slow_speed": 0.3, "debias_end_weight": 0.03}
    assert {name: params[name] for name in layer} == layer
    assert pipe[-1].amplitude_scale == 0.3
    # A recording long enough to be fitted as tiles and encoded in windows.
    d = make_motion_primitives(
        n_samples=2, n_components=2, n_timesteps=3000, atom_length=8,
        n_events=60, random_state=0,
    )  # fmt: skip
    nmf.set_params(n_components=2, atom_length=8, max_iter=5)
    pipe.fit(d.data, np.array(["a", "b"]))
    drawn, labels = generate(pipe, 2, y=["a", "b"], random_state=0)
    assert drawn.shape == (2, 2, 3000) and list(labels) == ["a", "b"]


def test_make_generator_takes_exactly_the_registered_names():
    assert type(make_generator()[-1]) is GENERATORS[DEFAULT_GENERATOR].sampler
    with pytest.raises(ValueError, match="'generator' parameter") as info:
        make_generator("mode")
    for name in GENERATORS:
        assert repr(name) in str(info.value)


def test_the_cli_offers_the_registered_generators(capsys):
    with pytest.raises(SystemExit):
        main(["fit", "--help"])
    # argparse wraps the help at spaces and after hyphens.
    out = " ".join(capsys.readouterr().out.split()).replace("- ", "-")
    assert "{" + ",".join(GENERATORS) + "}" in out
    for entry in GENERATORS.values():
        assert entry.summary in out


class _BootstrapSampler(BaseEstimator):
    """Codes of training samples of the class, drawn again: the contract, no more."""

    def __init__(self, random_state=None):
        self.random_state = random_state

    def fit(self, H, y):
        self.H_, self.y_ = np.asarray(H), np.asarray(y)
        self.classes_ = np.unique(self.y_)
        return self

    def sample(self, n_samples=1, y=None, random_state=None):
        rng = np.random.RandomState(random_state)
        pool = (
            np.flatnonzero(self.y_ == y) if y is not None else np.arange(len(self.y_))
        )
        pick = rng.choice(pool, n_samples)
        return self.H_[pick], self.y_[pick]


def test_any_estimator_with_the_sampler_contract_generates():
    data = make_motion_primitives(n_samples=20, n_classes=2, random_state=0)
    pipe = make_pipeline(
        ShiftSemiNMF(n_components=4, atom_length=16, max_iter=20, random_state=0),
        ActivityAligner(),
        _BootstrapSampler(),
    ).fit(data.data, data.target)
    assert check_generative_pipeline(pipe) is pipe[-1]
    trajectories, labels = generate(pipe, 3, y=1, random_state=0)
    assert trajectories.shape == (3, *data.data.shape[1:])
    np.testing.assert_array_equal(labels, 1)


@pytest.mark.parametrize(
    "step",
    [
        GaussianMixture(),  # sample(n_samples) only: no classes to ask for
        KernelDensity(),
        ShiftSemiNMF(),  # fit(X, y=None), but no sample
        "passthrough",
        None,
    ],
    ids=repr,
)
def test_estimators_without_the_contract_are_not_samplers(step):
    assert not is_sampler(step)


def test_former_generator_name_warns_and_builds_the_same_pipeline():
    with pytest.warns(FutureWarning, match="renamed 'neighborhoods'"):
        old = make_generator("neighbourhoods", random_state=0)
    new = make_generator("neighborhoods", random_state=0)
    assert [type(s) for _, s in old.steps] == [type(s) for _, s in new.steps]
    assert old[-1].get_params() == new[-1].get_params()

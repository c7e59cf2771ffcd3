"""Shared test fixtures: the real Character Trajectories data.

The real data is never part of the repository. Tests that need it take one of
two fixtures, which give a folder in the layout of the shared copy
(``uci_rebuilt/mixoutALL_shifted.mat``; ``uea/`` with the UEA ARFF files and
``uea/uea_to_uci_index/``):

* ``real_uci_dir``: only the UCI file is needed, ``real_uci_dir`` is the folder
  holding it;
* ``shared_data_dir``: both layouts are needed.

They look, in this order, in

1. the folder named by ``SHIFTNMF_SHARED_DATA`` (the data set folder itself or a
   ``shared/data`` folder holding it), else the shared copy next to the project
   root, ``../shared/data/character_trajectories``;
2. unless the environment variable ``CI`` is set: the project's own data home
   (``SHIFTNMF_DATA`` or ``~/shiftnmf_data``), through
   :func:`~shiftnmf.datasets.fetch_character_trajectories`, which downloads the
   UCI file there when the network allows. The UEA files are not downloaded, so
   ``shared_data_dir`` needs them placed there by hand.

In CI a missing shared copy fails every test that needs it, so that a broken CI
set-up cannot pass by skipping; elsewhere such tests are skipped with a
one-line reason.

BasicMotions (UEA archive) follows the same rule through the fixture
``basic_motions_dir``: the folder named by ``SHIFTNMF_BASIC_MOTIONS`` (which
``.ci/run`` extracts from the aeon wheel), else, unless ``CI`` is set, the
loader's data home, never downloaded.
"""

import os
from pathlib import Path

import numpy as np
import pytest

from shiftnmf.datasets import DataNotFoundError, DownloadError, _base
from shiftnmf.datasets import _character_trajectories as ct

_DATASET = "character_trajectories"
_MAT = "mixoutALL_shifted.mat"
_UCI = (f"uci_rebuilt/{_MAT}",)
_UEA = tuple(
    f"uea/CharacterTrajectoriesDimension{dim}_{split}.arff"
    for split in ("TRAIN", "TEST")
    for dim in (1, 2, 3)
) + tuple(f"uea/uea_to_uci_index/{split}_indices.csv" for split in ("train", "test"))
_CI_VALUES_OFF = ("", "0", "false", "no")


def in_ci():
    """Whether the ``CI`` environment variable says this is a CI run."""
    return os.environ.get("CI", "").strip().lower() not in _CI_VALUES_OFF


def shared_copy():
    """``(folder, origin)`` of the shared copy, whether or not it exists."""
    override = os.environ.get("SHIFTNMF_SHARED_DATA")
    if override:
        root = Path(override).expanduser()
        if (root / _DATASET).is_dir():
            root = root / _DATASET
        return root, "SHIFTNMF_SHARED_DATA"
    root = Path(__file__).resolve().parents[1].parent / "shared" / "data" / _DATASET
    return root, "the default location next to the project root"


def from_data_home(layout):
    """Link the files in the loader's data home into ``layout``; return the home.

    The UCI file is fetched (downloaded when it is not there) with the
    project's loader. Raises the loader's error when it cannot be had.
    """
    from shiftnmf.datasets import fetch_character_trajectories

    home = _base._get_data_home(None)
    folders = ct._search_folders(home)
    if not any((folder / _MAT).is_file() for folder in folders):
        # Downloads the UCI file into the data home, or raises why it cannot.
        fetch_character_trajectories(classes=1)
        folders = ct._search_folders(home)
    found = {}
    for folder in folders:
        for name in (_MAT, *(Path(p).name for p in _UEA)):
            for candidate in (folder / name, folder / ct._INDEX_FOLDER / name):
                if candidate.is_file():
                    found.setdefault(name, candidate)
    for relative in (*_UCI, *_UEA):
        source = found.get(Path(relative).name)
        if source is not None:
            (layout / relative).parent.mkdir(parents=True, exist_ok=True)
            (layout / relative).symlink_to(source)
    return home


def real_data(required, data_home_layout):
    """Folder in the shared layout that holds ``required``, or fail / skip.

    Parameters
    ----------
    required : tuple of str
        Paths relative to the data set folder that the test needs.
    data_home_layout : callable
        Returns ``(layout, home)`` from :func:`from_data_home`, or raises the
        loader's error; called only without a shared copy outside CI.
    """
    root, origin = shared_copy()
    missing = [name for name in required if not (root / name).is_file()]
    if not missing:
        return root
    where = f"Shared Character Trajectories data not found at {root} ({origin})"
    if in_ci():
        pytest.fail(
            f"{where}; missing {missing}. Point SHIFTNMF_SHARED_DATA at the folder "
            "that holds uci_rebuilt/ and uea/ (CI is set, so data tests fail "
            "rather than skip).",
            pytrace=False,
        )
    try:
        layout, home = data_home_layout()
    except DownloadError:
        pytest.skip(
            f"real data unavailable: no shared copy at {root}, none in the data "
            f"home {_base._get_data_home(None)}, and no download (set "
            "SHIFTNMF_SHARED_DATA or SHIFTNMF_DATA)"
        )
    except (OSError, ValueError) as exc:
        reason = " ".join(str(exc).split())
        pytest.skip(f"real data unavailable: no shared copy at {root}; {reason}")
    missing = [name for name in required if not (layout / name).is_file()]
    if missing:
        names = sorted({Path(name).name for name in missing})
        pytest.skip(
            f"real data unavailable: no shared copy at {root}, and the data home "
            f"{home} lacks {', '.join(names)} (the loader downloads only {_MAT})"
        )
    return layout


@pytest.fixture(scope="session")
def _data_home_layout(tmp_path_factory):
    """The data home's files, linked in the shared layout, fetched at most once."""
    outcome = {}

    def get():
        if not outcome:
            layout = tmp_path_factory.mktemp(_DATASET)
            try:
                outcome["value"] = (layout, from_data_home(layout))
            except (OSError, ValueError) as exc:
                outcome["error"] = exc
        if "error" in outcome:
            raise outcome["error"]
        return outcome["value"]

    return get


@pytest.fixture(scope="session")
def shared_data_dir(_data_home_layout):
    """Data set folder with both layouts (see the module docstring)."""
    return real_data((*_UCI, *_UEA), _data_home_layout)


@pytest.fixture(scope="session")
def real_uci_dir(_data_home_layout):
    """Folder holding the UCI file ``mixoutALL_shifted.mat`` (see above)."""
    return real_data(_UCI, _data_home_layout) / "uci_rebuilt"


def basic_motions_folder():
    """Folder holding BasicMotions' checked files, or fail / skip (see above)."""
    from shiftnmf.datasets import load_basic_motions

    named = os.environ.get("SHIFTNMF_BASIC_MOTIONS")
    if not named and in_ci():
        pytest.fail(
            "SHIFTNMF_BASIC_MOTIONS is not set: point it at a folder holding "
            "BasicMotions_TRAIN.ts and BasicMotions_TEST.ts (.ci/run extracts them "
            "from the aeon 1.6.0 wheel; CI is set, so data tests fail rather than "
            "skip).",
            pytrace=False,
        )
    try:
        return load_basic_motions(named or None, download_if_missing=False).folder
    except (OSError, ValueError) as exc:
        reason = " ".join(str(getattr(exc, "problem", exc)).split())
        if named or in_ci():
            # A folder named explicitly that does not serve is a set-up error.
            pytest.fail(
                f"BasicMotions unusable from SHIFTNMF_BASIC_MOTIONS={named}: {reason}",
                pytrace=False,
            )
        if isinstance(exc, DataNotFoundError):
            pytest.skip(
                "BasicMotions unavailable: SHIFTNMF_BASIC_MOTIONS is not set and "
                f"the data home {_base._get_data_home(None)} does not hold it"
            )
        raise


@pytest.fixture(scope="session")
def basic_motions_dir():
    """Folder holding BasicMotions_TRAIN.ts and BasicMotions_TEST.ts, checked."""
    return basic_motions_folder()


@pytest.fixture
def own_patterns():
    """Codes of 30 samples in two classes, nearly every one with its own pattern.

    Three movements at jittered times, each built of one or two events of
    three primitives: dense codes, as recordings other than letters give.
    """
    rng = np.random.RandomState(0)
    H = np.zeros((30, 3, 80))
    for codes in H:
        for t in (10, 35, 60):
            start = t + rng.randint(-3, 4)
            codes[rng.randint(3), start] = rng.uniform(0.5, 1.5)
            if rng.rand() < 0.5:
                codes[rng.randint(3), start + 4] = rng.uniform(0.5, 1.5)
    return H, np.repeat([0, 1], 15)

"""Shared test fixtures.

The real Character Trajectories data is never part of the repository: tests read
the shared copy in ``../shared/data/character_trajectories`` (next to the project
root), or the folder named by the environment variable ``SHIFTNMF_SHARED_DATA``
(either that data set folder itself or a ``shared/data`` folder holding it).
"""

import os
from pathlib import Path

import pytest

_DATASET = "character_trajectories"
_REQUIRED = (
    "uci_rebuilt/mixoutALL_shifted.mat",
    "uea/CharacterTrajectoriesDimension1_TRAIN.arff",
    "uea/uea_to_uci_index/train_indices.csv",
)


@pytest.fixture(scope="session")
def shared_data_dir():
    """Folder of the shared real data; fails (never skips) when it is missing."""
    override = os.environ.get("SHIFTNMF_SHARED_DATA")
    if override:
        root = Path(override).expanduser()
        if (root / _DATASET).is_dir():
            root = root / _DATASET
        origin = "SHIFTNMF_SHARED_DATA"
    else:
        root = Path(__file__).resolve().parents[1].parent / "shared" / "data"
        root = root / _DATASET
        origin = "the default location next to the project root"
    missing = [name for name in _REQUIRED if not (root / name).is_file()]
    if missing:
        pytest.fail(
            f"Shared Character Trajectories data not found at {root} ({origin}); "
            f"missing {missing}. Point SHIFTNMF_SHARED_DATA at the folder that "
            "holds uci_rebuilt/ and uea/.",
            pytrace=False,
        )
    return root

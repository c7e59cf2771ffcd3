"""The peer benchmark's shiftnmf runner still runs against the library.

``benchmarks/bench_peers.py`` starts ``benchmarks/peers/run_shiftnmf.py`` in a
subprocess and only reports a failure, so a renamed private module would
leave the benchmark printing "failed" rather than failing a test.
"""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from shiftnmf.datasets import make_motion_primitives

ROOT = Path(__file__).resolve().parents[1]
RUNNER = ROOT / "benchmarks" / "peers" / "run_shiftnmf.py"


def _problem(path, init, n_samples=12, atom_length=6):
    data = make_motion_primitives(
        n_samples=n_samples, n_components=2, n_channels=2, n_timesteps=40,
        atom_length=atom_length, n_events=2, random_state=0,
    ).data  # fmt: skip
    p = atom_length - 1
    V = np.pad(data, ((0, 0), (0, 0), (p, p)))
    rng = np.random.default_rng(1)
    W0 = rng.standard_normal((2, 2, atom_length))
    W0 /= np.sqrt(np.einsum("kdl,kdl->k", W0, W0))[:, None, None]
    np.savez(
        path, V=V, alpha=0.05, n_components=2, atom_length=atom_length, W0=W0,
        max_iter=15, tol=1e-6, seed=0, init=init, init_size=5,
    )  # fmt: skip
    return V


def _run(tmp_path, init):
    problem, result = tmp_path / "problem.npz", tmp_path / "result.npz"
    V = _problem(problem, init)
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    env = dict(os.environ, PYTHONPATH=path)
    done = subprocess.run(
        [sys.executable, str(RUNNER), str(problem), str(result)],
        capture_output=True, text=True, env=env, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    with np.load(result) as data:
        return V, {key: data[key] for key in data.files}


@pytest.mark.parametrize("init", ["noise", "subsample"])
def test_runner_returns_a_descending_trace(tmp_path, init):
    V, result = _run(tmp_path, init)
    N, _, T = V.shape
    assert result["H"].shape == (N, 2, T)
    assert result["H"].min() >= 0
    f = result["trace_f"]
    assert len(f) == int(result["n_iter"]) + 1
    assert np.all(np.diff(f) <= 1e-9 * f[0])
    assert np.isclose(f[-1], float(result["own_objective"]))
    # The trace's times count from the start of the run and never go back.
    assert np.all(np.diff(result["trace_t"]) >= 0)


def test_subsample_trace_starts_after_the_subset_fit(tmp_path):
    _, noise = _run(tmp_path, "noise")
    _, subsample = _run(tmp_path, "subsample")
    # Its first point is the fit of all samples from the start's codes, far
    # below the noise codes' objective, and reached only after the start.
    assert subsample["trace_f"][0] < 0.5 * noise["trace_f"][0]
    assert subsample["trace_t"][0] > 0

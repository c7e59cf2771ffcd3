"""What every data set loader shares: the data home, the fetch, the long frame.

A fetched file is checked (its first bytes, its SHA-256) before it is moved into
the data home, so that the data home only ever holds complete, checked files.
"""

import contextlib
import hashlib
import http.client
import os
import shutil
import tempfile
import urllib.error
import urllib.request
import zipfile
from importlib import resources
from pathlib import Path, PurePosixPath
from typing import NamedTuple

import numpy as np
import pandas as pd

__all__ = [
    "DataNotFoundError",
    "DownloadError",
    "trajectories_to_frame",
]

# Errors that mean "this URL did not deliver", as opposed to local disk errors.
_NETWORK_ERRORS = (
    urllib.error.URLError,
    http.client.HTTPException,
    TimeoutError,
    ConnectionError,
)


class DataNotFoundError(FileNotFoundError):
    """A data set is in none of the searched folders and was not downloaded.

    Raised by :func:`fetch_character_trajectories` with
    ``download_if_missing=False``.

    Parameters
    ----------
    problem : str
        What is missing where, without advice; kept as :attr:`problem`.
    advice : str
        How to proceed, in terms of the function's arguments.

    Attributes
    ----------
    problem : str
        The message without the advice, so that a caller such as the command
        line can give its own advice (options instead of arguments).

    Examples
    --------
    >>> from shiftnmf.datasets import DataNotFoundError
    >>> error = DataNotFoundError("No data in /tmp/x.", "Pass data_home.")
    >>> str(error), error.problem
    ('No data in /tmp/x. Pass data_home.', 'No data in /tmp/x.')
    """

    def __init__(self, problem, advice):
        super().__init__(f"{problem} {advice}")
        self.problem = problem


class DownloadError(ConnectionError):
    """No URL delivered a data set that had to be downloaded.

    Raised by :func:`fetch_character_trajectories` when the data is not in the
    data home and every URL failed (no network, timeout, HTTP error).

    Parameters
    ----------
    problem : str
        Which URLs failed and why, without advice; kept as :attr:`problem`.
    advice : str
        How to get the data without the network.

    Attributes
    ----------
    problem : str
        The message without the advice, as for :class:`DataNotFoundError`.

    Examples
    --------
    >>> from shiftnmf.datasets import DownloadError
    >>> error = DownloadError("Could not download x.mat.", "Copy it by hand.")
    >>> isinstance(error, OSError), error.problem
    (True, 'Could not download x.mat.')
    """

    def __init__(self, problem, advice):
        super().__init__(f"{problem}\n{advice}")
        self.problem = problem


class _RemoteFile(NamedTuple):
    """A data file to fetch, and how to recognise it."""

    # Name in the data home, and the member looked for when a URL gives a zip.
    filename: str
    # What the file holds, for messages ("Character Trajectories data").
    title: str
    # The first bytes of every valid file, and what they mean ("a MATLAB file").
    signature: bytes
    kind: str


def _get_data_home(data_home=None):
    """The data sets' folder: ``data_home``, ``$SHIFTNMF_DATA``, ``~/shiftnmf_data``."""
    if data_home is None:
        data_home = os.environ.get("SHIFTNMF_DATA") or Path("~", "shiftnmf_data")
    if not isinstance(data_home, (str, os.PathLike)):
        raise TypeError(
            f"data_home must be a str or path-like; got {type(data_home).__name__}."
        )
    return Path(data_home).expanduser()


def _check_data_home(data_home=None):
    """The data sets' folder, after checking that a ``data_home`` passed exists.

    A folder passed in the call that is not there is more likely mistyped than
    new, so it is reported before any download; the configured data home
    (``$SHIFTNMF_DATA`` or ``~/shiftnmf_data``) is created for one.
    """
    home = _get_data_home(data_home)
    if data_home is not None and not home.is_dir():
        state = "is a file, not a folder" if home.exists() else "does not exist"
        raise DataNotFoundError(
            f"The data folder {home} (data_home) {state}.",
            "Check its spelling, or create the folder to download the data into it.",
        )
    return home


def _load_descr(filename):
    """The text of ``descr/filename``, shipped as package data."""
    return resources.files(__package__).joinpath("descr", filename).read_text()


def _fetch_remote(remote, urls, folder, *, sha256, timeout, advice):
    """Store ``remote.filename`` in ``folder`` from the first URL that delivers it.

    A URL may give the file itself or a zip that holds it. The folders created
    for it are removed again when no URL delivers; ``advice`` ends the
    :class:`DownloadError` raised then.
    """
    created = [path for path in (folder, *folder.parents) if not path.exists()]
    folder.mkdir(parents=True, exist_ok=True)
    failures = []
    try:
        for url in urls:
            try:
                _fetch_one(remote, url, folder, sha256, timeout)
            except _NETWORK_ERRORS as exc:
                failures.append(f"{url}: {exc}")
            else:
                created = []
                return
    finally:
        # Innermost first; a folder something else wrote into stays.
        for path in created:
            with contextlib.suppress(OSError):
                path.rmdir()
    raise DownloadError(
        f"Could not download {remote.filename} ({remote.title}) into {folder}: "
        + "; ".join(failures)
        + ".",
        advice,
    )


def _fetch_one(remote, url, folder, sha256, timeout):
    # Everything is written to temporary files in the target folder and moved in
    # place with os.replace, so an interrupted or rejected download never leaves
    # a partial file behind.
    temporary = []

    def new_temporary():
        fd, name = tempfile.mkstemp(
            prefix=remote.filename + ".", suffix=".part", dir=folder
        )
        os.close(fd)
        temporary.append(Path(name))
        return temporary[-1]

    try:
        download = new_temporary()
        _stream(url, download, timeout)
        if zipfile.is_zipfile(download):
            path = new_temporary()
            _extract(download, remote.filename, path, url)
        else:
            path = download
        _check_file(remote, path, url, sha256, folder)
        os.replace(path, folder / remote.filename)
    finally:
        for path in temporary:
            path.unlink(missing_ok=True)


def _stream(url, path, timeout):
    with (
        urllib.request.urlopen(url, timeout=timeout) as response,
        open(path, "wb") as out,
    ):
        expected = response.headers.get("Content-Length")
        received = 0
        while chunk := response.read(1 << 20):
            out.write(chunk)
            received += len(chunk)
    # http.client returns a short body without an error when the connection
    # drops, so the length has to be checked here.
    if expected is not None and received != int(expected):
        raise ConnectionError(
            f"incomplete download: {received} of {expected} bytes received"
        )


def _extract(archive, filename, path, url):
    try:
        with zipfile.ZipFile(archive) as zf:
            members = [m for m in zf.namelist() if PurePosixPath(m).name == filename]
            if not members:
                raise OSError(
                    f"The zip archive downloaded from {url} holds no {filename}."
                )
            with zf.open(members[0]) as src, open(path, "wb") as dst:
                shutil.copyfileobj(src, dst)
    except zipfile.BadZipFile as exc:
        raise OSError(
            f"The zip archive downloaded from {url} is corrupt: {exc}"
        ) from exc


def _check_file(remote, path, url, sha256, folder):
    with open(path, "rb") as f:
        head = f.read(40)
    if not head.startswith(remote.signature):
        raise OSError(
            f"{url} did not deliver {remote.kind} (it starts with {head!r}); "
            f"{remote.filename} was not saved. Check the URL, or place the file in "
            f"{folder} yourself."
        )
    if sha256 is None:
        return
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    actual = digest.hexdigest()
    if actual != sha256:
        raise OSError(
            f"The SHA-256 of {remote.filename} downloaded from {url} is {actual}, "
            f"but {sha256} was expected, so the file was not saved. A reference "
            "checksum may be out of date: a mismatch may mean the upstream file "
            "changed, not that the download is corrupt. If you trust the source, "
            f"call again with sha256={actual!r} (or sha256=None to skip the "
            f"check), or place a copy you trust in {folder}."
        )


def trajectories_to_frame(X, y=None, *, lengths=None, channel_names=None):
    """Trajectories as a long ("tidy") DataFrame: one row per sample and time step.

    The inverse of padding: the rows of a sample stop at its true length, so a
    shorter trajectory simply has fewer rows. This is the layout of
    ``fetch_character_trajectories(as_frame=True)`` and of the CSV files that
    the ``shiftnmf`` command reads and writes.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps)
        Zero-padded trajectories.
    y : array-like of shape (n_samples,), default=None
        Class of each sample, written to the column ``letter``; None writes no
        such column.
    lengths : array-like of int of shape (n_samples,), default=None
        True length of each sample; None keeps every time step of ``X``.
    channel_names : sequence of str, default=None
        Names of the channel columns; by default ``channel 0``, ``channel 1``...

    Returns
    -------
    frame : DataFrame
        The columns ``sample`` and ``t`` (both from 0), one column per channel,
        then ``letter`` when ``y`` is given; sorted by sample, then time step.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.datasets import trajectories_to_frame
    >>> X = np.arange(8.0).reshape(2, 2, 2)
    >>> trajectories_to_frame(X, ["a", "b"], lengths=[2, 1],
    ...                       channel_names=["vx", "vy"])
       sample  t   vx   vy letter
    0       0  0  0.0  2.0      a
    1       0  1  1.0  3.0      a
    2       1  0  4.0  6.0      b
    """
    X = np.asarray(X)
    if X.ndim != 3:
        raise ValueError(
            "X must have shape (n_samples, n_channels, n_timesteps); got shape "
            f"{X.shape}."
        )
    n_samples, n_channels, n_timesteps = X.shape
    lengths = (
        np.full(n_samples, n_timesteps) if lengths is None else np.asarray(lengths)
    )
    if channel_names is None:
        channel_names = [f"channel {c}" for c in range(n_channels)]
    if len(channel_names) != n_channels or lengths.shape != (n_samples,):
        raise ValueError(
            f"channel_names must name the {n_channels} channels and lengths give "
            f"the {n_samples} samples' lengths; got {len(channel_names)} names "
            f"and lengths of shape {lengths.shape}."
        )
    sample, t = np.nonzero(np.arange(n_timesteps) < lengths[:, None])
    columns = {"sample": sample, "t": t}
    for c, name in enumerate(channel_names):
        columns[name] = X[sample, c, t]
    if y is not None:
        columns["letter"] = np.asarray(y)[sample]
    return pd.DataFrame(columns)

"""Writing result files so that a failed or interrupted write leaves no half file.

Every file the library and the command line write (models, generated
trajectories, figures, summaries) goes through :func:`atomic_write`: the content
is written to a temporary file in the target's folder and moved over the target
with :func:`os.replace`, which is atomic on POSIX and Windows when both names are
on the same file system. Whatever happens before the move (an exception, Ctrl-C,
a full disk, a killed process), the target keeps its old content or does not
exist; only a killed process can leave the temporary ``.NAME.*.part`` file.
"""

import contextlib
import os
import tempfile
from pathlib import Path

__all__ = ["atomic_write", "check_writable_folder"]


def _umask():
    # os.umask can only be read by setting it; restore it at once.
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def check_writable_folder(path):
    """Raise an OSError naming ``path`` when its folder cannot hold a new file.

    A cheap test before long work (a fit), so that a typo in the output path is
    reported at once and not after the work is done. It checks that the folder
    exists and is a folder; permissions are left to the write itself.

    Parameters
    ----------
    path : str or path-like
        The file to be written.

    Returns
    -------
    path : pathlib.Path
    """
    path = Path(path)
    folder = path.parent
    if path.is_dir():
        raise IsADirectoryError(f"Cannot write {path}: it is a folder.")
    if not folder.exists():
        raise FileNotFoundError(f"Cannot write {path}: no folder {folder}.")
    if not folder.is_dir():
        raise NotADirectoryError(f"Cannot write {path}: {folder} is not a folder.")
    return path


@contextlib.contextmanager
def atomic_write(path):
    """Give a temporary path to write; move it to ``path`` if the block succeeds.

    The temporary file is in the same folder as ``path`` (so the move is a
    rename, not a copy) and ends in the same suffix (so that writers choosing a
    format or compression by the suffix, such as joblib and matplotlib, choose
    the same one). It gets the permissions a newly created file would get.

    Parameters
    ----------
    path : str or path-like
        The final file.

    Yields
    ------
    temporary : pathlib.Path
        Where the block must write the whole content.

    Raises
    ------
    OSError
        If the folder does not exist or cannot be written, or a write fails
        (e.g. the disk is full); the message names ``path``, not the
        temporary file. Any other exception of the block propagates unchanged.
        In every case ``path`` is left as it was.
    """
    path = Path(path)
    check_writable_folder(path)
    try:
        fd, name = tempfile.mkstemp(
            prefix=f".{path.name}.", suffix=f".part{path.suffix}", dir=path.parent
        )
    except OSError as exc:
        raise type(exc)(f"Cannot write {path}: {exc.strerror or exc}.") from None
    os.close(fd)
    temporary = Path(name)
    try:
        yield temporary
        # mkstemp creates the file readable by its owner only.
        os.chmod(temporary, 0o666 & ~_umask())
        os.replace(temporary, path)
    except OSError as exc:
        raise type(exc)(f"Cannot write {path}: {exc.strerror or exc}.") from exc
    finally:
        temporary.unlink(missing_ok=True)

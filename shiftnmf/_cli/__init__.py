"""The ``shiftnmf`` command line: demo, fit, select-k and generate.

Results go to stdout and files; progress (what runs, fit iterations, fits of a
search) goes to stderr unless ``--quiet`` is given. User
errors (bad arguments, missing or unreadable files) end with a one-line message
and a non-zero exit status, never a traceback. Every output file is written to a
temporary file beside it and renamed into place, so a failed or interrupted run
leaves the previous file or the complete new one.

One module per command (``_demo``, ``_fit``, ``_select_k``, ``_generate``) adds
its sub-parser and runs it; ``_files_io`` reads and writes data files,
``_common`` holds what the commands share, and ``_main`` the parser and entry
point.
"""

from ._main import main

__all__ = ["main"]

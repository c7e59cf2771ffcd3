"""Threads over the samples: the compiled kernels release the GIL.

The samples (or blocks of them) of a step are independent, and the kernels
that handle them, compiled by numba with ``nogil``, and NumPy's loops and
matrix products release the GIL, so threads share the work without copies.
"""

import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from joblib import effective_n_jobs


def n_threads(n_jobs):
    """Thread count for ``n_jobs`` (joblib's convention: -1 is all cores).

    joblib counts the cores this process may use (cgroup and affinity limits)
    and honours ``joblib.parallel_config``.
    """
    return 1 if n_jobs is None else effective_n_jobs(n_jobs)


# The pools of this process by size: starting threads for every call cost
# more than a late iteration's residual takes. Keyed by the process too, since
# a forked child inherits the pool but not its threads.
_POOLS = {}


def _pool(n_threads):
    key = (os.getpid(), n_threads)
    if key not in _POOLS:
        _POOLS[key] = ThreadPoolExecutor(n_threads, thread_name_prefix="shiftnmf")
    return _POOLS[key]


def for_each(function, items, n_threads):
    """``function(item)`` for every item of the list ``items``, on
    ``n_threads`` threads (the calling one among them)."""
    if n_threads <= 1 or len(items) <= 1:
        for item in items:
            function(item)
        return
    # The calling thread takes the first item itself rather than wait idle:
    # one hand-over fewer, which late steps, a fraction of a millisecond
    # each, feel.
    pool = _pool(n_threads)
    pending = [pool.submit(function, item) for item in items[1:]]
    function(items[0])
    for future in pending:
        future.result()


def for_each_chunk(function, n_items, chunk, n_threads):
    """``function(start, stop)`` for the consecutive ranges of ``chunk`` of
    ``n_items`` items, each handed to the next of ``n_threads`` threads that
    is free.

    Unlike one contiguous share per thread, this keeps the threads busy
    where the items' costs drift along them, as in data sorted by class.
    """
    starts = range(0, n_items, chunk)
    if n_threads <= 1 or len(starts) <= 1:
        for start in starts:
            function(start, min(start + chunk, n_items))
        return
    queue, lock = iter(starts), threading.Lock()

    def work(_):
        while True:
            with lock:
                start = next(queue, None)
            if start is None:
                return
            function(start, min(start + chunk, n_items))

    workers = min(n_threads, len(starts))
    for_each(work, list(range(workers)), workers)


def shares(n_samples, n_jobs):
    """Contiguous ranges ``(start, stop)`` of samples, one per thread of ``n_jobs``."""
    bounds = np.linspace(0, n_samples, min(n_threads(n_jobs), n_samples) + 1)
    bounds = bounds.astype(np.int64)
    return list(zip(bounds[:-1], bounds[1:], strict=True))

"""The threads' hand-out of work (``shiftnmf.primitives._threads``)."""

import threading

import pytest

from shiftnmf.primitives._threads import for_each_chunk


@pytest.mark.parametrize("n_threads", [1, 2, 3])
@pytest.mark.parametrize(
    ("n_items", "chunk"), [(10, 3), (9, 3), (2, 5), (0, 4), (7, 1)]
)
def test_every_item_is_handed_out_once_in_consecutive_chunks(n_items, chunk, n_threads):
    seen, lock = [], threading.Lock()

    def record(start, stop):
        with lock:
            seen.append((start, stop))

    for_each_chunk(record, n_items, chunk, n_threads)
    ranges = sorted(seen)
    assert ranges == [(a, min(a + chunk, n_items)) for a in range(0, n_items, chunk)]


def test_an_error_in_a_chunk_reaches_the_caller():
    def fail_on_the_last(start, stop):
        if stop == 10:
            raise RuntimeError("chunk failed")

    with pytest.raises(RuntimeError, match="chunk failed"):
        for_each_chunk(fail_on_the_last, 10, 2, 2)

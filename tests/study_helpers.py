"""Shared by the parameter-study tests: kill something while a study is running; count the
variants an executor is given."""

import threading
import time
from concurrent.futures import ThreadPoolExecutor


def kill_during_study(out, study, kill, timeout=120):
    """Run ``study()`` in a thread, call ``kill()`` once its first chunk is in ``out``; returns
    what the study returned, once it has finished."""
    result = {}
    thread = threading.Thread(target=lambda: result.update(table=study()))
    thread.start()
    deadline = time.monotonic() + timeout
    while not list((out / "chunks").glob("chunk-*")):
        assert thread.is_alive() and time.monotonic() < deadline
        time.sleep(0.01)
    kill()
    thread.join(timeout + 60)
    assert not thread.is_alive() and "table" in result
    return result["table"]


class Counting(ThreadPoolExecutor):
    """An in-process executor that counts the variants it is given."""

    def __init__(self):
        super().__init__(1)
        self.variants = 0

    def submit(self, function, *args, **kwargs):
        self.variants += len(args[3])  # _run_chunk(vehicle, columns, start, values, ...)
        return super().submit(function, *args, **kwargs)

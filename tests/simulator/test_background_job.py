"""A function call in a child process (simulator/background_job.py): the result comes back, and a call
that raises, a child that dies, hangs or is cancelled gives an error that says so. Real child
processes."""

from __future__ import annotations

import math
import os
import time

import pytest

from simulator.background_job import BackgroundJob, BackgroundJobError
from tests.helpers import wait_until


def test_the_result_comes_back_and_done_never_blocks() -> None:
    started = time.perf_counter()
    job = BackgroundJob(math.hypot, 3.0, 4.0)
    assert time.perf_counter() - started < 1.0  # started, not waited for
    assert wait_until(job.done, timeout_s=30)
    assert job.result() == 5.0
    assert 0 < job.elapsed_s < 30


def test_a_call_that_raises_names_its_exception() -> None:
    job = BackgroundJob(math.sqrt, -1.0)
    with pytest.raises(BackgroundJobError, match="ValueError: math domain error"):
        job.result(timeout_s=30)


def test_a_child_that_dies_gives_its_exit_code() -> None:
    job = BackgroundJob(os._exit, 3)
    with pytest.raises(BackgroundJobError, match=r"the process died \(exit code 3\)"):
        job.result(timeout_s=30)


def test_a_job_that_does_not_finish_in_time_is_killed_and_a_cancelled_one_fails() -> None:
    slow = BackgroundJob(time.sleep, 60.0)
    with pytest.raises(BackgroundJobError, match=r"not finished within 0\.5 s"):
        slow.result(timeout_s=0.5)
    assert slow._process.poll() is not None  # killed, not left running
    cancelled = BackgroundJob(time.sleep, 60.0)
    cancelled.cancel()
    assert cancelled.done()
    with pytest.raises(BackgroundJobError, match="cancelled"):
        cancelled.result()

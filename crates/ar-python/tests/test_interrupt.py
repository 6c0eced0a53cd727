"""Ctrl-C stops a long run: KeyboardInterrupt, the run left unfinished, the next run intact."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest

import arsim
from conftest import same_bits


@pytest.fixture(autouse=True)
def sigint_raises():
    """These tests send SIGINT to their own process. Python leaves SIGINT ignored when it
    starts ignored (a background job of a non-interactive shell), so make it raise
    KeyboardInterrupt here, as in an interactive session, and restore it afterwards."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def test_sigint_stops_a_long_run(diffusion):
    # Far longer than any test run: 3 replicas of 10^12 steps each.
    diffusion["time"]["steps"] = 10**12
    seen = []
    sent = []

    def progress(done, total):
        seen.append((done, total))

    def interrupt():
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(1.0, interrupt)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            arsim.run(diffusion, threads=2, progress=progress)
        stopped = time.perf_counter()
    finally:
        timer.cancel()
    assert sent, "the timer did not fire"
    done, total = seen[-1]
    # Stopped early: steps were made and the run was left unfinished (how far it got in the
    # second before the signal depends on the machine, so no finer bound is asserted).
    assert 0 < done < total
    print(f"KeyboardInterrupt {stopped - sent[0]:.3f} s after SIGINT")

    # The flag was that run's own: a later run completes and is unchanged.
    diffusion["time"]["steps"] = 2000
    a = arsim.run(diffusion)
    b = arsim.run(diffusion, threads=1)
    assert same_bits(a["cov"], b["cov"])


class StopBackground(Exception):
    pass


def test_sigint_stops_only_the_run_it_interrupts(diffusion):
    # Two runs of 10^12 steps per replica: one in a background thread, one in the main
    # thread, which SIGINT interrupts. The background run must go on stepping afterwards;
    # its own progress callback then stops it.
    diffusion["time"]["steps"] = 10**12
    main_stopped = threading.Event()
    after = []
    outcome = {}

    def background_progress(done, total):
        if main_stopped.is_set():
            after.append(done)
            if len(after) >= 2 and after[-1] > after[0]:
                raise StopBackground()

    def background():
        try:
            arsim.run(diffusion, threads=1, progress=background_progress)
        except BaseException as e:  # noqa: BLE001 - the test inspects what was raised
            outcome["raised"] = e

    started = []
    worker = threading.Thread(target=background, daemon=True)
    worker.start()
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            arsim.run(diffusion, threads=1, progress=lambda d, t: started.append(d))
    finally:
        timer.cancel()
        main_stopped.set()
        worker.join(timeout=60)
    assert not worker.is_alive(), "the background run did not stop"
    assert started and started[-1] > 0
    # Stopped by its own callback, after stepping on past the main run's KeyboardInterrupt.
    assert isinstance(outcome.get("raised"), StopBackground), outcome
    assert after[-1] > after[0]

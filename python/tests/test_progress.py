"""Long calls: progress reaches the callback, the GIL is released, Ctrl-C and an exception
in the callback stop the work."""

import io
import os
import subprocess
import sys
import threading
import time

import pytest
from conftest import SAMPLING

import sparse_btf as sb


def test_progress_reports_each_task_to_its_end():
    reports = []
    sb.synth("cloth", 2, 16, sampling=SAMPLING, progress=lambda *r: reports.append(r))
    assert reports[0] == ("rendering texels", 0, 256)
    assert reports[-1] == ("rendering texels", 256, 256)
    done = [d for _, d, _ in reports]
    assert done == sorted(done)


def test_tqdm_progress_draws_a_bar_per_task(abrdf_model):
    out = io.StringIO()
    model = sb.Model.load(abrdf_model)
    sb.sample(model, "alg1", budget=60, steps=300, progress=sb.tqdm_progress(file=out))
    assert "Algorithm 1" in out.getvalue() and "300/300" in out.getvalue()


def test_an_exception_in_the_callback_stops_the_work(abrdf_model):
    model = sb.Model.load(abrdf_model)
    calls = []

    def stop(task, done, total):
        calls.append(done)
        if done > 0:
            raise RuntimeError("enough")

    start = time.monotonic()
    with pytest.raises(RuntimeError, match="enough"):
        sb.sample(model, "alg1-naive", budget=60, steps=10**7, progress=stop)
    # 10⁷ naive steps take hours; the work stops at the step after the next poll.
    assert time.monotonic() - start < 30
    assert len(calls) >= 2


def test_the_gil_is_released_during_a_long_call():
    ticks = []
    running = threading.Event()

    def count():
        running.set()
        while running.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.001)

    counter = threading.Thread(target=count)
    counter.start()
    running.wait()
    start = time.monotonic()
    sb.synth("wood", 5, 32, sampling="ubo81")
    end = time.monotonic()
    running.clear()
    counter.join()
    inside = [t for t in ticks if start < t < end]
    # With the GIL held the other thread could not tick until the call returned.
    assert end - start > 0.05 and len(inside) >= 10


CTRL_C = r"""
import os, signal, sys, threading, time
import sparse_btf as sb
# Python leaves SIGINT ignored if it started so (a background job of a shell): as at a prompt.
signal.signal(signal.SIGINT, signal.default_int_handler)
model = sb.fit("stone", "abrdf", components=8, keep=16, size=4, sampling="hemi3x8", members=[1, 2])
started = threading.Event()
def progress(task, done, total):
    started.set()
def interrupt():
    started.wait()
    time.sleep(0.3)
    global sent
    sent = time.monotonic()
    os.kill(os.getpid(), signal.SIGINT)
threading.Thread(target=interrupt, daemon=True).start()
try:
    sb.sample(model, "alg1-naive", budget=20, steps=10**7, progress=progress)
except KeyboardInterrupt:
    print(f"interrupted {time.monotonic() - sent:.3f}")
"""


def test_ctrl_c_stops_a_long_call_with_keyboard_interrupt():
    # In a child process, so the signal cannot reach the test runner.
    run = subprocess.run(
        [sys.executable, "-c", CTRL_C], capture_output=True, text=True, timeout=120,
        env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"},
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("interrupted "), run.stdout + run.stderr
    assert float(run.stdout.split()[1]) < 5.0

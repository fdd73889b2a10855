"""The GIL is released while the model runs: another Python thread keeps running during a
run or a sweep (a held GIL would stop it for the whole call: tested by building the module
without the release once), and runs in threads give the same results as one after another."""

import threading
import time

import numpy as np

import handwheel


def test_python_keeps_running_while_a_run_computes():
    # A run of 120 s of simulated time: long enough (hundreds of ms) that a held GIL would
    # stop the ticker below for the whole run.
    done = threading.Event()
    result = {}

    def work():
        result["r"] = handwheel.run(duration_s=120.0)
        done.set()

    ticks = []
    t = threading.Thread(target=work)
    t.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
        time.sleep(0.002)
    t.join()
    wall = result["r"].summary["wall_s"]
    assert wall > 0.05, f"the run took {wall} s: too short to tell"
    # With the GIL held, the ticker stops for the whole run: a tick or two, and one gap
    # spanning the run.
    assert len(ticks) >= 10, f"{len(ticks)} ticks during a {wall:.3f} s run"
    gaps = np.diff(ticks)
    assert gaps.max() < 0.5 * wall, f"largest gap {gaps.max():.3f} s of a {wall:.3f} s run"


def test_runs_in_threads_equal_the_sequential_ones():
    grips = [30, 45, 60, 75]
    sequential = [handwheel.run(grip_deg=g, duration_s=20.0) for g in grips]
    out = [None] * len(grips)

    def work(i):
        out[i] = handwheel.run(grip_deg=grips[i], duration_s=20.0)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(grips))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(sequential, out):
        for c in a.columns:
            np.testing.assert_array_equal(a.timeseries[c], b.timeseries[c], err_msg=c)


def test_sweeps_in_two_threads_run_at_once():
    # Each sweep on one worker thread; with the GIL released both proceed together, so the
    # ticker of the main thread keeps running as well.
    done = []
    ticks = []

    def work():
        done.append(handwheel.sweep(vary={"grip_deg": [40, 50, 60, 70]}, jobs=1))

    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    while any(t.is_alive() for t in threads):
        ticks.append(time.perf_counter())
        time.sleep(0.002)
    for t in threads:
        t.join()
    assert len(done) == 2
    np.testing.assert_array_equal(done[0]["peak_tau_elbow_nm"], done[1]["peak_tau_elbow_nm"])
    wall = sum(done[0]["wall_s"])
    assert len(ticks) >= 10 and np.diff(ticks).max() < 0.5 * wall

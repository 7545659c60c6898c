"""Ctrl-C in a long in-process call (issue 17): SIGINT, sent from a timer thread while the command
runs, stops it at its next check of the stop flag, raises KeyboardInterrupt within 2 s, leaves no
output file, and the module works afterwards."""
import os
import signal
import threading
import time

import numpy as np
import pytest

import teletune

SYSTEM = dict(bm=4, ms=1, bs=10, ks=20, kp=1, kf=0.3, delay=0.1)
SENT_AFTER = 0.3  # s
LATENCY = 2.0     # s: the bound on the KeyboardInterrupt after the signal


def interrupted(call, sig_at=SENT_AFTER):
    """Runs call() with SIGINT sent to the process after sig_at s; returns (seconds from the signal
    to the KeyboardInterrupt, seconds of the whole call). Fails if the call returned."""
    sent = []
    timer = threading.Timer(sig_at, lambda: (sent.append(time.monotonic()), os.kill(os.getpid(), signal.SIGINT)))
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
    finally:
        timer.cancel()
        timer.join()
    end = time.monotonic()
    assert sent, "the signal was not sent"
    return end - sent[0], end - t0


def test_sweep_to_file_stops_without_output(tmp_path):
    out = tmp_path / "sweep.csv"
    # 4e6 points on one thread: seconds (an uninterrupted sweep would leave the file)
    args = ["sweep", "--bm", "4", "--ms", "1", "--ks", "20", "--kp", "1", "--kf", "0.3",
            "--vary", "bs=1:100:2000:log", "--vary", "delay=0.01:1:2000", "--threads", "1", "-q", "-o", str(out)]
    latency, _ = interrupted(lambda: teletune.run(*args))
    assert latency < LATENCY
    assert list(tmp_path.iterdir()) == []  # neither the file nor its temporary
    # the stop flag is cleared: the same sweep, smaller, runs to its end
    small = args[:args.index("bs=1:100:2000:log")] + ["bs=1:100:20:log", "--vary", "delay=0.01:1:10",
                                                      "--threads", "1", "-q", "-o", str(out)]
    rc, _, err = teletune.run(*small)
    assert rc == 0, err
    assert len(out.read_text().splitlines()) == 1 + 20 * 10


def test_sweep_in_memory():
    # 4e6 rows kept in memory if not stopped: stopped within the first 16384-point blocks
    latency, _ = interrupted(lambda: teletune.sweep(vary={"bs": (1, 100, 2000, "log"), "delay": (0.01, 1, 2000)},
                                                    fixed=dict(bm=4, ms=1, ks=20, kp=1, kf=0.3), threads=1))
    assert latency < LATENCY
    r = teletune.sweep(vary={"bs": (1, 100, 5)}, fixed=dict(bm=4, ms=1, ks=20, kp=1, kf=0.3, delay=0.1))
    assert len(r["w2"]) == 5


def test_vectorised_stops_between_elements():
    # one in-process command per element: far longer than the bound if every element ran
    bs = np.geomspace(1, 100, 200_000)
    latency, total = interrupted(lambda: teletune.stability(**dict(SYSTEM, bs=bs)))
    assert latency < LATENCY
    r = teletune.stability(**dict(SYSTEM, bs=bs[:3]))
    assert r["w2"].shape == (3,)
    assert r["w2"][0] == teletune.stability(**dict(SYSTEM, bs=float(bs[0])))["w2"]


def test_plugin_command_stops(tmp_path):
    # tune over many delays (teletune._commands): the workers stop between delays
    out = tmp_path / "tune.csv"
    call = lambda: teletune.run("tune", "--kp", "1", "--kf", "0.3", "--global-evals", "200", "--global-evals-min", "100",
                                "--delays", "0.01:1:2000", "--threads", "1", "-q", "-o", str(out))
    latency, _ = interrupted(call)
    assert latency < LATENCY
    assert list(tmp_path.iterdir()) == []
    r = teletune.tune(kp=1, kf=0.3, delay=0.1, global_evals=200, global_evals_min=100, quiet=True)
    assert r["w2"] > 0


def test_other_handlers_run_during_a_call(tmp_path):
    # A handler that does not raise runs while the command runs (not when it ends), and the
    # command goes on to its end.
    seen = []
    old = signal.signal(signal.SIGUSR1, lambda *_: seen.append(time.monotonic()))
    try:
        timer = threading.Timer(0.1, os.kill, (os.getpid(), signal.SIGUSR1))
        bs = np.geomspace(1, 100, 3000)  # about 0.2 to 0.5 ms an element
        timer.start()
        r = teletune.stability(**dict(SYSTEM, bs=bs))
        end = time.monotonic()
        timer.join()
    finally:
        signal.signal(signal.SIGUSR1, old)
    assert r["w2"].shape == bs.shape
    assert len(seen) == 1
    assert seen[0] < end - 0.05, "the handler ran only when the call returned"

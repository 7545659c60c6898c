#!/usr/bin/python3
"""Peer comparison: `teletune sweep` against a vectorised numpy scan of the Llewellyn crossing.

Runs both on the same 1e5-point cartesian sweep (bm x bs x ks x delay, delays 1 ms to 1 s) in the
same run, checks that w2 agrees, and prints the time ratio. The numpy version is a careful dense
per-set scan: each set gets a grid of NGRID points over [0, W] with W past the first hump beyond
the envelope's upper root, the first sign change is located, then refined by vectorised bisection.

Usage: /usr/bin/python3 tests/peers/sweep_numpy.py BUILD/bin/teletune [--threads N]
"""
import argparse
import csv
import io
import math
import resource
import subprocess
import sys
import time

import numpy as np

NGRID = 1000  # grid points per set: fewer (256) already misses 0.02 % of the first crossings


def numpy_w2(bm, ms, bs, ks, kp, kf, d, ngrid=NGRID, chunk=4000):
    kk = kp * kf
    a = kk * ms**2
    b = kk * bs**2 - 2 * kk * ks * ms - bs * bm
    c = kk * ks**2
    disc = np.maximum(b * b - 4 * a * c, 0.0)
    whi = np.sqrt(np.maximum((-b + np.sqrt(disc)) / (2 * a), 0.0))
    period = np.pi / d
    W = (np.floor(whi / period) + 2.0) * period
    out = np.full(bm.shape, np.nan)
    for s in range(0, bm.size, chunk):
        sl = slice(s, s + chunk)
        t = np.linspace(0.0, 1.0, ngrid)[None, 1:]
        w = W[sl, None] * t
        def lam(w, sl=sl):
            r = 2 * w * w * bs[sl, None] * bm[sl, None] / (w * w * bs[sl, None] ** 2 + (w * w * ms[sl, None] - ks[sl, None]) ** 2)
            return r - 2 * kk[sl, None] * np.sin(w * d[sl, None]) ** 2
        L = lam(w)
        neg = L < 0
        # first index going negative after a non-negative sample (skip an initial negative region)
        pos_seen = np.maximum.accumulate(~neg, axis=1)
        start = neg & pos_seen
        idx = np.argmax(start, axis=1)
        lo = w[np.arange(w.shape[0]), np.maximum(idx - 1, 0)]
        hi = w[np.arange(w.shape[0]), idx]
        for _ in range(45):
            mid = 0.5 * (lo + hi)
            m = lam(mid[:, None])[:, 0] < 0
            hi = np.where(m, mid, hi)
            lo = np.where(m, lo, mid)
        out[sl] = 0.5 * (lo + hi)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("teletune")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    # 10 x 10 x 10 x 100 = 1e5 points
    spec = ["--vary", "bm=1:20:10:log", "--vary", "bs=1:100:10:log", "--vary", "ks=1:100:10:log",
            "--vary", "delay=0.001:1:100:log"]
    cmd = [args.teletune, "sweep", "--ms", "1", "--kp", "1", "--kf", "0.3", "--mm", "1", "--km", "0",
           "--threads", str(args.threads), "-q", *spec]
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = subprocess.run(cmd, check=True, capture_output=True, text=True)
    t_tt = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_tt = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    rows = list(csv.DictReader(io.StringIO(res.stdout)))
    P = {k: np.array([float(r[k]) for r in rows]) for k in ("bm", "ms", "bs", "ks", "kp", "kf", "delay")}
    w2_tt = np.array([float(r["w2"]) if r["w2"] else np.inf for r in rows])
    early = np.array([r["early_crossing"] in ("1", "true") for r in rows])
    t0 = time.perf_counter()
    p0 = time.process_time()
    w2_np = numpy_w2(P["bm"], P["ms"], P["bs"], P["ks"], P["kp"], P["kf"], P["delay"])
    t_np = time.perf_counter() - t0
    cpu_np = time.process_time() - p0
    rel = np.abs(w2_np - w2_tt) / w2_tt
    ok = ~early  # the numpy scan's definition of the first band matches for w1 = 0
    agree = np.mean(rel[ok] < 1e-6)
    n = len(rows)
    print(f"points: {n}")
    print(f"teletune sweep ({args.threads} thread(s), whole CLI incl. CSV output): {t_tt:.3f} s = {n / t_tt:.3g} crossings/s")
    print(f"numpy dense scan + bisection: {t_np:.3f} s = {n / t_np:.3g} crossings/s")
    print(f"speed ratio (wall): {t_np / t_tt:.1f}x; (CPU time: teletune {cpu_tt:.3f} s, numpy {cpu_np:.3f} s): "
          f"{cpu_np / cpu_tt:.1f}x")
    print(f"w2 agreement (rel < 1e-6) on {ok.sum()} sets without early crossing: {100 * agree:.2f} %; "
          f"max rel diff {np.max(rel[ok]):.2e}")
    return 0 if agree > 0.99 else 1


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""Peer of `teletune sweep` as a whole process: a vectorised numpy scan whose grid is graded by the
resonance, then vectorised bisection, then the CSV written (issue 17's "2.7e5 sets/s" peer).

For each parameter set (mm = 1, km = 0, as `sweep --mm 1 --km 0`; Lambda as in sweep_numpy.py) the
grid has 128 points: 64 geometric on [1e-4 W, W], 32 geometric on [w0 / 2, 2 w0] around the
resonance w0 = sqrt(ks / ms) (clipped to W) and 32 uniform on [0, W], W = (floor(w_env / p) + 2) p
past the envelope's upper root w_env (p = pi / d); sorted per set, first sign change to negative
after a non-negative sample, 45 bisections. Writes bm, ms, bs, ks, kp, kf, delay, w2 per set
(np.savetxt, %.10g). The cartesian grid is the sweep's own: --vary NAME=START:STOP:COUNT[:log].

Usage: /usr/bin/python3 tests/peers/sweep_numpy_graded.py --vary bm=1:20:10:log ... -o out.csv
       (fixed: --ms 1 --kp 1 --kf 0.3 unless given). Prints the in-process seconds of the scan and
       of the CSV on stderr.
"""
import argparse
import sys
import time

import numpy as np

NGEO, NRES, NUNI = 64, 32, 32


def graded_w2(bm, ms, bs, ks, kp, kf, d, chunk=8192):
    kk = kp * kf
    a = kk * ms ** 2
    b = kk * bs ** 2 - 2 * kk * ks * ms - bs * bm
    c = kk * ks ** 2
    disc = np.maximum(b * b - 4 * a * c, 0.0)
    whi = np.sqrt(np.maximum((-b + np.sqrt(disc)) / (2 * a), 0.0))
    period = np.pi / d
    W = (np.floor(whi / period) + 2.0) * period
    w0 = np.sqrt(ks / ms)
    tg = np.geomspace(1e-4, 1.0, NGEO)[None, :]
    tr = np.geomspace(0.5, 2.0, NRES)[None, :]
    tu = np.linspace(0.0, 1.0, NUNI + 1)[None, 1:]
    out = np.full(bm.shape, np.nan)
    for s in range(0, bm.size, chunk):
        sl = slice(s, s + chunk)
        Ws = W[sl, None]
        w = np.sort(np.concatenate([Ws * tg, np.minimum(w0[sl, None] * tr, Ws), Ws * tu], axis=1), axis=1)
        B, M, S, K, KK, D = (x[sl, None] for x in (bm, ms, bs, ks, kk, d))

        def lam(w):
            w2 = w * w
            return 2 * w2 * S * B / (w2 * S * S + (w2 * M - K) ** 2) - 2 * KK * np.sin(w * D) ** 2
        neg = lam(w) < 0
        start = neg & np.maximum.accumulate(~neg, axis=1)
        idx = np.argmax(start, axis=1)
        rows = np.arange(w.shape[0])
        lo, hi = w[rows, np.maximum(idx - 1, 0)], w[rows, idx]
        B, M, S, K, KK, D = (x[:, 0] for x in (B, M, S, K, KK, D))
        for _ in range(45):
            mid = 0.5 * (lo + hi)
            m = lam(mid) < 0
            hi = np.where(m, mid, hi)
            lo = np.where(m, lo, mid)
        out[sl] = 0.5 * (lo + hi)
    return out


def axis(spec):
    name, rng = spec.split("=", 1)
    p = rng.split(":")
    lo, hi, n = float(p[0]), float(p[1]), int(p[2])
    log = len(p) > 3 and p[3] == "log"
    return name, (np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--vary", action="append", required=True)
    ap.add_argument("-o", "--out", required=True)
    for k, v in (("bm", 4.0), ("ms", 1.0), ("bs", 10.0), ("ks", 20.0), ("kp", 1.0), ("kf", 0.3), ("delay", 0.1)):
        ap.add_argument("--" + k, type=float, default=v)
    a = ap.parse_args()
    axes = [axis(v) for v in a.vary]
    mesh = np.meshgrid(*[v for _, v in axes], indexing="ij")  # first --vary slowest, as teletune
    n = mesh[0].size
    P = {k: np.full(n, getattr(a, k)) for k in ("bm", "ms", "bs", "ks", "kp", "kf", "delay")}
    for (name, _), m in zip(axes, mesh):
        P[name] = m.ravel()
    t0 = time.perf_counter()
    w2 = graded_w2(P["bm"], P["ms"], P["bs"], P["ks"], P["kp"], P["kf"], P["delay"])
    t1 = time.perf_counter()
    cols = ("bm", "ms", "bs", "ks", "kp", "kf", "delay")
    np.savetxt(a.out, np.column_stack([P[k] for k in cols] + [w2]), fmt="%.10g", delimiter=",",
               header=",".join(cols + ("w2",)), comments="")
    t2 = time.perf_counter()
    print(f"scan {t1 - t0:.3f} s, csv {t2 - t1:.3f} s, {n} sets", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

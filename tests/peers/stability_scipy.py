#!/usr/bin/python3
"""Peer of `teletune stability --json` for one PF-F parameter set, as a user would script it in scipy.

The first stable band's upper end w2 of the Llewellyn analysis (thesis 4.2.1, mm = km = 0):

    Lambda(w) = 2 w^2 bs bm / (w^2 bs^2 + (w^2 ms - ks)^2) - 2 kp kf sin^2(w d)

w2 = the first w > 0 where Lambda turns negative. The scan: a grid graded by the resonance
w0 = sqrt(ks / ms) (geometric on [w0 / 100, W], W past the envelope's upper root plus two periods
pi / d of the delay term, and uniform at 64 points a period), the first sign change bracketed and
refined with scipy.optimize.brentq to 1e-12 relative. Prints {"w2": ..., "band": ...} like
`teletune stability --json` (band "bounded", or "empty" when Lambda < 0 at the first grid point).

Usage: /usr/bin/python3 tests/peers/stability_scipy.py --bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0.3 --delay 0.1
"""
import argparse
import json
import math

import numpy as np
from scipy.optimize import brentq


def lam(w, bm, ms, bs, ks, kk, d):
    return 2 * w * w * bs * bm / (w * w * bs * bs + (w * w * ms - ks) ** 2) - 2 * kk * np.sin(w * d) ** 2


def w2_first_crossing(bm, ms, bs, ks, kp, kf, d):
    kk = kp * kf
    a, b, c = kk * ms ** 2, kk * bs ** 2 - 2 * kk * ks * ms - bs * bm, kk * ks ** 2
    disc = max(b * b - 4 * a * c, 0.0)
    whi = math.sqrt(max((-b + math.sqrt(disc)) / (2 * a), 0.0))
    w0 = math.sqrt(ks / ms)
    period = math.pi / d
    W = (math.floor(whi / period) + 2.0) * period
    grid = np.unique(np.concatenate([np.geomspace(min(w0, W) / 100, W, 512),
                                     np.linspace(0.0, W, int(64 * W / period) + 2)[1:]]))
    L = lam(grid, bm, ms, bs, ks, kk, d)
    if L[0] < 0:
        return 0.0, "empty"
    neg = np.nonzero(L < 0)[0]
    if neg.size == 0:
        return math.inf, "unbounded"
    i = neg[0]
    w2 = brentq(lam, grid[i - 1], grid[i], args=(bm, ms, bs, ks, kk, d), xtol=1e-300, rtol=1e-12)
    return w2, "bounded"


def main():
    ap = argparse.ArgumentParser()
    for k in ("bm", "ms", "bs", "ks", "kp", "kf", "delay"):
        ap.add_argument("--" + k, type=float, required=True)
    a = ap.parse_args()
    w2, band = w2_first_crossing(a.bm, a.ms, a.bs, a.ks, a.kp, a.kf, a.delay)
    print(json.dumps({"w2": w2 if math.isfinite(w2) else None, "band": band}))


if __name__ == "__main__":
    main()

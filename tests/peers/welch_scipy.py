#!/usr/bin/python3
"""Peer check of `teletune identify actuator --curve`: the Welch estimate F = Pxy/Pxx, the
coherence and the densities Pxx, Pyy against scipy.signal.csd / welch / coherence computed on the
same CSV with the same window, segment length and overlap (scaling='density', detrend='constant',
one-sided), to 1e-6 relative; and the time each takes.

Usage:
  /usr/bin/python3 tests/peers/welch_scipy.py --teletune BUILD/bin/teletune \
      [--csv LOG.csv --input tau_fw --output tau] [--segment 256] [--overlap 0.5] [--window hann] \
      [--report reports/actuator_peer.md] [--timing-samples 1000000]

Without --csv a log is made with `teletune synth actuator` (60 s at 4 ms, seed 1). Timing runs
on a second, long log (--timing-samples samples) with `--spectrum-only` (Welch only, like
scipy) and reports the best of --repeat runs of each, CSV reading included on both sides, plus
scipy's computation alone.

If numpy/scipy are not importable, the comparison falls back to a pure-Python implementation of
scipy's documented algorithm (periodic window, per-segment mean removal, density scaling,
doubling of the inner one-sided bins, mean over segments); the report then says so and gives
no speed ratio. Exit 0 when everything agrees to the tolerance, 1 otherwise, 77 on setup errors.
"""
import argparse
import cmath
import csv
import math
import os
import subprocess
import sys
import tempfile
import time

try:
    import numpy as np
    from scipy import signal
    HAVE_SCIPY = True
except ImportError:  # pragma: no cover - depends on the machine
    HAVE_SCIPY = False


def read_columns(path, names):
    with open(path, newline="") as f:
        rows = (line for line in f if not line.startswith("#") and line.strip())
        r = csv.reader(rows)
        header = next(r)
        idx = [header.index(n) for n in names]
        cols = [[] for _ in names]
        for row in r:
            for c, i in zip(cols, idx):
                c.append(float(row[i]))
    return cols


# ---- pure-Python reference of scipy.signal.csd (used only without scipy) ----
def _fft(a):
    n = len(a)
    if n == 1:
        return list(a)
    if n % 2:
        return [sum(a[k] * cmath.exp(-2j * math.pi * k * m / n) for k in range(n)) for m in range(n)]
    even, odd = _fft(a[0::2]), _fft(a[1::2])
    out = [0j] * n
    for k in range(n // 2):
        t = cmath.exp(-2j * math.pi * k / n) * odd[k]
        out[k], out[k + n // 2] = even[k] + t, even[k] - t
    return out


def _window(name, n):
    if name == "hann":
        return [0.5 - 0.5 * math.cos(2 * math.pi * k / n) for k in range(n)]
    if name == "hamming":
        return [0.54 - 0.46 * math.cos(2 * math.pi * k / n) for k in range(n)]
    return [1.0] * n


def py_csd(x, y, fs, win_name, nperseg, noverlap):
    w = _window(win_name, nperseg)
    scale = 1.0 / (fs * sum(v * v for v in w))
    step = nperseg - noverlap
    nseg = (len(x) - nperseg) // step + 1
    nb = nperseg // 2 + 1
    pxy, pxx, pyy = [0j] * nb, [0.0] * nb, [0.0] * nb
    for s in range(nseg):
        xs, ys = x[s * step:s * step + nperseg], y[s * step:s * step + nperseg]
        mx, my = sum(xs) / nperseg, sum(ys) / nperseg
        X = _fft([(v - mx) * wv for v, wv in zip(xs, w)])[:nb]
        Y = _fft([(v - my) * wv for v, wv in zip(ys, w)])[:nb]
        for k in range(nb):
            pxy[k] += X[k].conjugate() * Y[k]
            pxx[k] += abs(X[k]) ** 2
            pyy[k] += abs(Y[k]) ** 2
    for k in range(nb):
        c = scale / nseg * (1.0 if k == 0 or (nperseg % 2 == 0 and k == nb - 1) else 2.0)
        pxy[k] *= c
        pxx[k] *= c
        pyy[k] *= c
    return pxy, pxx, pyy


def reference(x, y, fs, args):
    noverlap = int(math.floor(args.overlap * args.segment))
    if HAVE_SCIPY:
        win = {"boxcar": "boxcar"}.get(args.window, args.window)
        kw = dict(fs=fs, window=win, nperseg=args.segment, noverlap=noverlap, detrend="constant",
                  scaling="density", return_onesided=True)
        _, pxy = signal.csd(x, y, **kw)
        _, pxx = signal.welch(x, **kw)
        _, pyy = signal.welch(y, **kw)
        return list(pxy), list(pxx), list(pyy)
    return py_csd(x, y, fs, args.window, args.segment, noverlap)


def teletune_curve(args, log, curve):
    cmd = [args.teletune, "identify", "actuator", "--log", log, "--input", args.input,
           "--output", args.output, "--segment", str(args.segment), "--overlap", str(args.overlap),
           "--window", args.window, "--spectrum-only", "--curve", curve]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def compare(args, log, tmp):
    curve = os.path.join(tmp, "curve.csv")
    teletune_curve(args, log, curve)
    w, mag, ph, coh, pxx_t, pyy_t = read_columns(curve, ["w", "mag", "phase_deg", "coherence", "pxx", "pyy"])
    t, x, y = read_columns(log, ["time", args.input, args.output])
    fs = (len(t) - 1) / (t[-1] - t[0])
    pxy, pxx, pyy = reference(x, y, fs, args)
    worst = {"F": 0.0, "coherence": 0.0, "pxx": 0.0, "pyy": 0.0, "w": 0.0}
    for k in range(len(w)):
        F_ref = pxy[k] / pxx[k]
        F_tt = cmath.rect(mag[k], math.radians(ph[k]))
        c_ref = abs(pxy[k]) ** 2 / (pxx[k] * pyy[k])
        worst["F"] = max(worst["F"], abs(F_tt - F_ref) / abs(F_ref))
        worst["coherence"] = max(worst["coherence"], abs(coh[k] - c_ref) / c_ref)
        worst["pxx"] = max(worst["pxx"], abs(pxx_t[k] - pxx[k]) / pxx[k])
        worst["pyy"] = max(worst["pyy"], abs(pyy_t[k] - pyy[k]) / pyy[k])
        w_ref = 2 * math.pi * k * fs / args.segment
        worst["w"] = max(worst["w"], abs(w[k] - w_ref) / max(w_ref, 1e-300))
    return len(w), worst


def timing(args, tmp):
    n = args.timing_samples
    log = os.path.join(tmp, "long.csv")
    subprocess.run([args.teletune, "synth", "actuator", "--seed", "7", "--duration", str((n - 1) * 0.004),
                    "--digits", "7", "-o", log], check=True)
    tt = min(teletune_curve(args, log, os.path.join(tmp, "c.csv")) for _ in range(args.repeat))
    if not HAVE_SCIPY:
        return n, tt, None, None
    best_total, best_compute = float("inf"), float("inf")
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        data = np.loadtxt(log, delimiter=",", comments="#", skiprows=4)
        t1 = time.perf_counter()
        x, y = data[:, 1], data[:, 2]
        fs = (len(data) - 1) / (data[-1, 0] - data[0, 0])
        noverlap = int(math.floor(args.overlap * args.segment))
        kw = dict(fs=fs, window=args.window, nperseg=args.segment, noverlap=noverlap)
        _, pxy = signal.csd(x, y, **kw)
        _, pxx = signal.welch(x, **kw)
        _, pyy = signal.welch(y, **kw)
        _ = np.abs(pxy) ** 2 / (pxx * pyy)
        t2 = time.perf_counter()
        best_total = min(best_total, t2 - t0)
        best_compute = min(best_compute, t2 - t1)
    return n, tt, best_total, best_compute


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--teletune", required=True)
    ap.add_argument("--csv")
    ap.add_argument("--input", default="tau_fw")
    ap.add_argument("--output", default="tau")
    ap.add_argument("--segment", type=int, default=256)
    ap.add_argument("--overlap", type=float, default=0.5)
    ap.add_argument("--window", default="hann", choices=["hann", "hamming", "boxcar"])
    ap.add_argument("--tolerance", type=float, default=1e-6)
    ap.add_argument("--timing-samples", type=int, default=1000000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--report")
    ap.add_argument("--bench", help="bench_ident_actuator binary: also compare the Welch computation alone")
    args = ap.parse_args()
    if not os.access(args.teletune, os.X_OK):
        print(f"welch_scipy: {args.teletune} is not executable", file=sys.stderr)
        return 77
    with tempfile.TemporaryDirectory() as tmp:
        log = args.csv
        if not log:
            log = os.path.join(tmp, "f2.csv")
            subprocess.run([args.teletune, "synth", "actuator", "--seed", "1", "--duration", "60", "-o", log],
                           check=True)
        bins, worst = compare(args, log, tmp)
        n, tt, sp_total, sp_compute = timing(args, tmp)
    ref = (f"scipy {__import__('scipy').__version__}, numpy {np.__version__}"
           if HAVE_SCIPY else "pure-Python re-implementation of scipy.signal.csd (scipy NOT available)")
    ok = all(v <= args.tolerance for v in worst.values())
    lines = [
        "# Peer check: Welch frequency response against scipy.signal (recovery of planted models)",
        "",
        "The log is synthetic: data/actuator/f2_joint1.csv is the thesis's F2 (6.11) planted by",
        "`teletune synth actuator --filter f2 --seed 1` (data/actuator/README.md). This page checks the",
        "estimator against scipy on that log: a recovery of planted models, not a result on robot logs",
        "(those are in reports/real_logs.md).",
        "",
        f"Command: `/usr/bin/python3 tests/peers/welch_scipy.py --teletune <build>/bin/teletune"
        f"{' --csv ' + args.csv if args.csv else ''}{' --bench <build>/bin/bench_ident_actuator' if args.bench else ''}"
        f" --report reports/actuator_peer.md`",
        "",
        f"Reference: {ref}.",
        f"Settings: {args.window} window, {args.segment}-sample segments, overlap "
        f"{int(math.floor(args.overlap * args.segment))} samples, density scaling, mean detrend.",
        "",
        f"## Agreement ({bins} frequency bins, tolerance {args.tolerance:g} relative)",
        "",
        "| quantity | max relative difference |",
        "|---|---|",
    ] + [f"| {k} | {v:.3g} |" for k, v in worst.items()] + [
        "",
        f"Result: {'PASS' if ok else 'FAIL'}.",
        "",
        f"## Speed (Welch only, {n} samples, best of {args.repeat})",
        "",
        f"- teletune `identify actuator --spectrum-only --curve` (CSV read + Welch + curve write): {tt:.3f} s",
    ]
    if sp_total is not None:
        lines += [
            f"- scipy (np.loadtxt + csd + 2 x welch + coherence): {sp_total:.3f} s; computation alone {sp_compute:.3f} s",
            f"- ratio scipy / teletune, end to end: {sp_total / tt:.2f}",
        ]
        if args.bench:
            import json
            out = subprocess.run([args.bench, "--benchmark_filter=BM_Welch_1e6", "--benchmark_format=json",
                                  "--benchmark_repetitions=3", "--benchmark_report_aggregates_only=true"],
                                 check=True, capture_output=True, text=True).stdout
            runs = [b for b in json.loads(out)["benchmarks"] if b.get("aggregate_name") == "median"]
            cpu = runs[0]["cpu_time"] / 1e3  # ms -> s
            real = runs[0]["real_time"] / 1e3
            lines += [
                f"- teletune library `welch_cross_spectrum` alone (Google Benchmark BM_Welch_1e6, median): "
                f"{real:.4f} s wall, {cpu:.4f} s CPU",
                f"- ratio scipy / teletune, computation alone (wall): {sp_compute / real:.1f}",
            ]
        lines += [
            "",
            "End to end both sides are dominated by reading the 1e6-row CSV text; scipy's computation",
            "includes the csd and two welch calls (three passes of FFTs), teletune computes Sxx, Syy and",
            "Sxy in one pass with one FFTW plan.",
        ]
    else:
        lines += ["- scipy: not measured (scipy is not installed on this machine): no speed ratio."]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.report:
        tmp_path = args.report + ".tmp"
        with open(tmp_path, "w") as f:
            f.write(text)
        os.replace(tmp_path, args.report)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

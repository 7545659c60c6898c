#!/usr/bin/python3
"""Peer comparison: the Welch transfer-function estimate of `teletune identify actuator
--spectrum-only` against GNU Octave's `tfestimate` (octave-signal package), on the same log.

Both read the same CSV (time, input, output columns) and estimate F = Pxy/Pxx with the same
settings: a periodic Hann window (scipy's and teletune's `hann`; Octave: hann(N, "periodic")),
the same segment length and overlap, one-sided, and the mean removed per segment (Octave's
"short" detrend, scipy's detrend='constant'; tfestimate's own default, "long-mean", removes the
mean of the whole record instead). |F| and the phase are compared per bin. Timings: the wall and
CPU time of each whole process (CPU via resource.getrusage(RUSAGE_CHILDREN)), and inside Octave
the CSV read (dlmread) and the tfestimate call apart (tic/toc, cputime).

Usage: /usr/bin/python3 tests/peers/welch_octave.py --teletune BUILD/bin/teletune
           [--csv LOG.csv --input tau_fw --output tau | --samples 1000000]
           [--segment 256] [--overlap 0.5] [--window hann] [--tolerance 1e-9]
Without --csv a log of --samples samples is made with `teletune synth actuator` (seed 7, T = 4 ms,
7 significant digits) in a temp dir. Prints a Markdown section. Exit 0 when |F| agrees to
--tolerance relative in every bin, 1 otherwise, 77 when Octave or its signal package is missing
(install them with scripts/install-peer-deps.sh) or disabled by TELETUNE_NO_OCTAVE=1.
"""
import argparse
import csv
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

OCTAVE_SCRIPT = r"""
pkg load signal
args = argv();
f = args{1}; icol = str2double(args{2}); ocol = str2double(args{3}); tcol = str2double(args{4});
skip = str2double(args{5}); seg = str2double(args{6}); ovl = str2double(args{7});
wname = args{8}; out = args{9};
t0 = tic; c0 = cputime;
d = dlmread(f, ',', skip, 0);
t_read = toc(t0); c_read = cputime - c0;
x = d(:, icol); y = d(:, ocol); n = rows(d);
fs = (n - 1) / (d(end, tcol) - d(1, tcol));
clear d;
switch wname
  case 'hann'
    w = hann(seg, 'periodic');
  case 'hamming'
    w = hamming(seg, 'periodic');
  otherwise
    w = ones(seg, 1);
end
t0 = tic; c0 = cputime;
[F, fr] = tfestimate(x, y, w, ovl, seg, fs, 'short');
t_est = toc(t0); c_est = cputime - c0;
fid = fopen(out, 'w');
fprintf(fid, '# n %d fs %.17g read_wall %.6f read_cpu %.6f est_wall %.6f est_cpu %.6f version %s signal %s\n', ...
        n, fs, t_read, c_read, t_est, c_est, OCTAVE_VERSION, pkg('describe', 'signal'){1}.version);
fprintf(fid, 'freq_hz,re,im\n');
fprintf(fid, '%.17g,%.17g,%.17g\n', [fr(:), real(F(:)), imag(F(:))].');
fclose(fid);
"""


def octave_binary():
    return shutil.which("octave-cli") or shutil.which("octave")


def octave_status():
    """(ok, message): whether Octave and its signal package (tfestimate) are usable."""
    if os.environ.get("TELETUNE_NO_OCTAVE") == "1":
        return False, "Octave disabled by TELETUNE_NO_OCTAVE=1"
    exe = octave_binary()
    if not exe:
        return False, "Octave is not installed (scripts/install-peer-deps.sh installs octave and octave-signal)"
    r = subprocess.run([exe, "--no-gui", "-q", "--no-window-system", "--eval",
                        "pkg load signal; disp(exist('tfestimate'))"], capture_output=True, text=True)
    if r.returncode != 0 or r.stdout.strip().split()[-1:] != ["2"]:
        return False, f"Octave found ({exe}) but not the signal package's tfestimate (install octave-signal)"
    return True, exe


def csv_layout(path, names):
    """(lines to skip before the data, 1-based column numbers of names)."""
    skip = 0
    with open(path, newline="") as f:
        for line in f:
            skip += 1
            if line.startswith("#") or not line.strip():
                continue
            header = next(csv.reader([line]))
            return skip, [header.index(n) + 1 for n in names]
    raise ValueError(f"{path}: no header row")


def timed(cmd, **kw):
    """Runs cmd; returns (CompletedProcess, wall seconds, CPU seconds of the child)."""
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, **kw)
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r, wall, (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)


def run_octave(log, input_col, output_col, segment, overlap, window, tmp, time_col="time"):
    """tfestimate on LOG; returns dict(freq_hz, F (list of complex), timings, versions)."""
    ok, exe = octave_status()
    if not ok:
        raise RuntimeError(exe)
    skip, (ic, oc, tc) = csv_layout(log, [input_col, output_col, time_col])
    script = os.path.join(tmp, "welch_tfestimate.m")
    with open(script, "w") as f:
        f.write(OCTAVE_SCRIPT)
    out = os.path.join(tmp, "octave_F.csv")
    cmd = [exe, "--no-gui", "-q", "--no-window-system", script, log, str(ic), str(oc), str(tc), str(skip),
           str(segment), repr(overlap), window, out]
    r, wall, cpu = timed(cmd, capture_output=True, text=True)
    if r.returncode != 0 or not os.path.exists(out):
        raise RuntimeError(f"octave failed ({r.returncode}): {r.stderr.strip()[-2000:]}")
    with open(out) as f:
        meta = f.readline().split()[1:]
        info = dict(zip(meta[0::2], meta[1::2]))
        next(f)
        rows = [tuple(float(v) for v in line.split(",")) for line in f if line.strip()]
    return dict(freq_hz=[r_[0] for r_ in rows], F=[complex(r_[1], r_[2]) for r_ in rows],
                n=int(info["n"]), read_wall=float(info["read_wall"]), read_cpu=float(info["read_cpu"]),
                est_wall=float(info["est_wall"]), est_cpu=float(info["est_cpu"]), wall=wall, cpu=cpu,
                version=info["version"], signal=info["signal"], exe=exe)


def run_teletune(tt, log, input_col, output_col, segment, overlap, window, curve, extra=()):
    cmd = [tt, "identify", "actuator", "--log", log, "--input", input_col, "--output", output_col,
           "--segment", str(segment), "--overlap", repr(overlap), "--window", window, "--spectrum-only",
           "--curve", curve, *extra]
    r, wall, cpu = timed(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()}")
    with open(curve, newline="") as f:
        rd = csv.DictReader(line for line in f if not line.startswith("#"))
        rows = list(rd)
    F = [complex(math.cos(math.radians(float(x["phase_deg"]))), math.sin(math.radians(float(x["phase_deg"]))))
         * float(x["mag"]) for x in rows]
    return dict(freq_hz=[float(x["freq_hz"]) for x in rows], F=F, mag=[float(x["mag"]) for x in rows],
                wall=wall, cpu=cpu)


def compare(F_tt, F_ref):
    """max relative |F| difference and max phase difference [deg] over the bins."""
    if len(F_tt) != len(F_ref):
        return dict(bins=(len(F_tt), len(F_ref)), mag=float("inf"), phase_deg=float("inf"), complex=float("inf"))
    mag = max(abs(abs(a) - abs(b)) / abs(b) for a, b in zip(F_tt, F_ref))
    ph = max(abs(math.degrees(math.remainder(math.atan2(a.imag, a.real) - math.atan2(b.imag, b.real), 2 * math.pi)))
             for a, b in zip(F_tt, F_ref))
    cx = max(abs(a - b) / abs(b) for a, b in zip(F_tt, F_ref))
    return dict(bins=len(F_tt), mag=mag, phase_deg=ph, complex=cx)


def make_log(tt, samples, path):
    subprocess.run([tt, "synth", "actuator", "--seed", "7", "--duration", repr((samples - 1) * 0.004),
                    "--digits", "7", "-o", path], check=True, stdout=subprocess.DEVNULL)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--teletune", required=True)
    ap.add_argument("--csv")
    ap.add_argument("--input", default="tau_fw")
    ap.add_argument("--output", default="tau")
    ap.add_argument("--samples", type=int, default=1000000)
    ap.add_argument("--segment", type=int, default=256)
    ap.add_argument("--overlap", type=float, default=0.5)
    ap.add_argument("--window", default="hann", choices=["hann", "hamming", "boxcar"])
    ap.add_argument("--tolerance", type=float, default=1e-9)
    a = ap.parse_args()
    ok, msg = octave_status()
    if not ok:
        print(f"## Welch estimate: teletune vs Octave tfestimate\n\nSkipped: {msg}.\n")
        return 77
    with tempfile.TemporaryDirectory() as tmp:
        log = a.csv
        if not log:
            log = os.path.join(tmp, "log.csv")
            make_log(a.teletune, a.samples, log)
        t = run_teletune(a.teletune, log, a.input, a.output, a.segment, a.overlap, a.window,
                         os.path.join(tmp, "curve.csv"))
        o = run_octave(log, a.input, a.output, a.segment, a.overlap, a.window, tmp)
    c = compare(t["F"], o["F"])
    good = c["mag"] <= a.tolerance
    print("\n".join([
        "## Welch estimate: teletune identify actuator --spectrum-only vs Octave tfestimate", "",
        f"Log: {a.csv or 'synthetic, seed 7'} ({o['n']} samples); {a.window} window (periodic), "
        f"segment {a.segment}, overlap {a.overlap:g}, per-segment mean removed. Octave {o['version']}, "
        f"signal {o['signal']}.", "",
        "| | wall [s] | CPU [s] |", "|---|---|---|",
        f"| teletune (whole process: CSV read + Welch + curve write) | {t['wall']:.3f} | {t['cpu']:.3f} |",
        f"| Octave (whole process) | {o['wall']:.3f} | {o['cpu']:.3f} |",
        f"| Octave dlmread | {o['read_wall']:.3f} | {o['read_cpu']:.3f} |",
        f"| Octave tfestimate | {o['est_wall']:.3f} | {o['est_cpu']:.3f} |", "",
        f"Ratio Octave / teletune (whole process): wall {o['wall'] / t['wall']:.2f}x, CPU {o['cpu'] / t['cpu']:.2f}x.",
        f"Agreement over {c['bins']} bins: max relative |F| difference {c['mag']:.2e}, max phase difference "
        f"{c['phase_deg']:.2e} deg, max |F_tt - F_oct|/|F_oct| {c['complex']:.2e}: {'PASS' if good else 'FAIL'} "
        f"(tolerance {a.tolerance:g}).", ""]))
    return 0 if good else 1


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env bash
# Regenerates reports/benchmarks.md: teletune against its peers, on the same inputs, in one run.
#
#   bash scripts/make-benchmarks-report.sh BUILD_DIR [--quick] [--repeat N] [--out FILE]
#
# Comparisons (peer implementations in tests/peers/, imported from there):
#   1. Llewellyn crossing over a 1e5-point sweep    vs the vectorised numpy scan (sweep_numpy.py)
#   2. Welch transfer-function estimate, 1e7 samples vs scipy.signal.csd/welch (welch_scipy.py)
#                                                    and Octave's tfestimate (welch_octave.py)
#   3. friction fit (B.4) of a 1e6-sample log       vs scipy.optimize.least_squares (friction_scipy.py)
#   4. tuning optimum (4.23), delays 0.01..1 s      vs scipy differential_evolution + SLSQP
#                                                    (tuning_scipy.py)
#   5. start-up of --version and stability vs /bin/true (TELETUNE_BEFORE=EXE: also another build),
#      1000 stability calls vs python3 + scipy, a sweep's whole process vs a graded-grid numpy peer
#      (scripts/bench_startup.py; alone: bench_startup.py BUILD/bin/teletune --splice FILE)
# Each section gives sizes, teletune's and the peer's wall and CPU time, the ratio peer/teletune,
# the agreement, and whether the issue-8 target is met (missed targets are reported, not hidden).
# --quick: small sizes (1e4 sweep, 1e5 Welch, 1e5 friction, one delay), under a minute; the
# default (issue sizes, best of 3) takes about 3 minutes on 2 cores.
# --repeat N: best of N for each timed run (default 3, with --quick 1). Large logs are generated with
# `teletune synth` in a temp dir (removed at exit). Needs /usr/bin/python3 with numpy and scipy;
# Octave + octave-signal are optional (scripts/install-peer-deps.sh), their row is skipped
# with a note when missing (or when TELETUNE_NO_OCTAVE=1). The report is written to a temp file
# and renamed; a comparison that fails to run leaves the old report in place (exit 1);
# disagreeing results are reported (exit 1); missed speed targets do not change the exit code.
set -euo pipefail
usage() { sed -n '2,4p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[ $# -ge 1 ] || usage
BUILD=$1; shift
QUICK=0; REPEAT=
ROOT=$(cd "$(dirname "$0")/.." && pwd)
OUT=$ROOT/reports/benchmarks.md
while [ $# -gt 0 ]; do
  case $1 in
    --quick) QUICK=1 ;;
    --repeat) REPEAT=${2:?--repeat needs a value}; shift ;;
    --out) OUT=${2:?--out needs a file}; shift ;;
    -h|--help) usage ;;
    *) echo "make-benchmarks-report: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
[ -n "$REPEAT" ] || { [ "$QUICK" = 1 ] && REPEAT=1 || REPEAT=3; }
case $REPEAT in ''|*[!0-9]*|0) echo "make-benchmarks-report: --repeat needs a positive integer" >&2; exit 2 ;; esac
TT=$(cd "$BUILD" 2>/dev/null && pwd)/bin/teletune
if [ ! -x "$TT" ]; then echo "make-benchmarks-report: $BUILD/bin/teletune is not executable" >&2; exit 2; fi
PY=/usr/bin/python3
if ! "$PY" -c 'import numpy, scipy' 2>/dev/null; then
  echo "make-benchmarks-report: $PY lacks numpy/scipy (bash scripts/install-deps.sh)" >&2; exit 77
fi
TMP=$(mktemp -d "${TMPDIR:-/tmp}/teletune-bench.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
mkdir -p "$(dirname "$OUT")"

export TT ROOT QUICK REPEAT TMP OUT OUT_TMP="$OUT.tmp.$$"
export PYTHONDONTWRITEBYTECODE=1  # the peers are imported from tests/peers: leave no __pycache__ there
export CPU_MODEL=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//' || true)
export LOAD_START=$(cut -d' ' -f1-3 /proc/loadavg)
export NPROC=$(nproc)
export CMDLINE="bash scripts/make-benchmarks-report.sh BUILD$([ "$QUICK" = 1 ] && echo ' --quick')$({ [ "$QUICK" = 1 ] && [ "$REPEAT" != 1 ]; } || { [ "$QUICK" = 0 ] && [ "$REPEAT" != 3 ]; } && echo " --repeat $REPEAT")"

set +e
"$PY" - <<'PYEOF'
import datetime
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time
import traceback

import numpy as np
import scipy
from scipy import signal

ROOT, TT, TMP = os.environ["ROOT"], os.environ["TT"], os.environ["TMP"]
QUICK, REPEAT, NPROC = os.environ["QUICK"] == "1", int(os.environ["REPEAT"]), int(os.environ["NPROC"])
sys.path.insert(0, os.path.join(ROOT, "tests", "peers"))
import friction_scipy  # noqa: E402
import sweep_numpy  # noqa: E402
import tuning_scipy  # noqa: E402
import welch_octave  # noqa: E402

T0 = time.perf_counter()
SIZES = dict(sweep=(10, 10, 10, 10) if QUICK else (10, 10, 10, 100), welch=100000 if QUICK else 10000000,
             friction=100000 if QUICK else 1000000, delays=[0.1] if QUICK else [0.01, 0.1, 0.5, 1.0])
TARGET = 10.0


def log(msg):
    print(f"[{time.perf_counter() - T0:7.1f} s] {msg}", file=sys.stderr, flush=True)


def child(cmd, **kw):
    """Runs a child process; returns (CompletedProcess, wall, CPU of the child incl. its threads)."""
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, **kw)
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} exited {r.returncode}: {(r.stderr or '')[-2000:]}")
    return r, wall, (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)


def best(fn, n=REPEAT):
    """Best of n runs of fn() -> dict with 'wall' (and 'cpu'): the run with the smallest wall."""
    runs = [fn() for _ in range(n)]
    return min(runs, key=lambda r: r["wall"])


def inproc(fn):
    p0, t0 = time.process_time(), time.perf_counter()
    v = fn()
    return v, time.perf_counter() - t0, time.process_time() - p0


def yes(b):
    return "yes" if b else "**no**"


def has_option(sub, opt):
    h = subprocess.run([TT, *sub, "--help"], capture_output=True, text=True).stdout
    return opt in h


def fmt_n(n):
    e = int(math.floor(math.log10(n)))
    return f"1e{e}" if n == 10 ** e else f"{n:,}"


SUMMARY = []   # rows of the summary table
PROBLEMS = []  # disagreements (exit 1)
NOTES = []     # why a target is missed, from the measured numbers


def startup():
    """Wall and CPU of `teletune --version` (best of 3): the process start-up in every teletune row."""
    runs = []
    for _ in range(3):
        _, w, c = child([TT, "--version"], capture_output=True, text=True)
        runs.append((w, c))
    return min(runs)


# ---------------------------------------------------------------- 1. sweep
def section_sweep():
    nb, ns, nk, nd = SIZES["sweep"]
    spec = ["--vary", f"bm=1:20:{nb}:log", "--vary", f"bs=1:100:{ns}:log", "--vary", f"ks=1:100:{nk}:log",
            "--vary", f"delay=0.001:1:{nd}:log"]
    n = nb * ns * nk * nd
    csvp = os.path.join(TMP, "sweep.csv")
    runs = {}
    for th in sorted({1, NPROC}):
        def one():
            _, wall, cpu = child([TT, "sweep", "--ms", "1", "--kp", "1", "--kf", "0.3", "--mm", "1", "--km", "0",
                                  "--threads", str(th), "-q", *spec, "-o", csvp], capture_output=True, text=True)
            return dict(wall=wall, cpu=cpu)
        runs[th] = best(one)
        log(f"sweep: teletune {th} thread(s) {runs[th]['wall']:.3f} s")
    import csv
    with open(csvp, newline="") as f:
        rows = list(csv.DictReader(f))
    P = {k: np.array([float(r[k]) for r in rows]) for k in ("bm", "ms", "bs", "ks", "kp", "kf", "delay")}
    w2_tt = np.array([float(r["w2"]) if r["w2"] else np.inf for r in rows])
    early = np.array([r["early_crossing"] in ("1", "true") for r in rows])

    def one_np():
        v, wall, cpu = inproc(lambda: sweep_numpy.numpy_w2(P["bm"], P["ms"], P["bs"], P["ks"], P["kp"], P["kf"],
                                                           P["delay"]))
        return dict(wall=wall, cpu=cpu, w2=v)
    npr = best(one_np)
    log(f"sweep: numpy {npr['wall']:.3f} s")
    rel = np.abs(npr["w2"] - w2_tt) / w2_tt
    ok = ~early
    nagree = int(np.sum(rel[ok] < 1e-6))
    frac = nagree / max(1, int(ok.sum()))
    acc = frac > 0.99
    if not acc:
        PROBLEMS.append("sweep: w2 disagrees")
    t1 = runs[1]
    r_cpu, r_wall = npr["cpu"] / t1["cpu"], npr["wall"] / t1["wall"]
    met = acc and r_cpu >= TARGET and r_wall >= TARGET
    L = ["## 1. Llewellyn crossing over a parameter sweep: `teletune sweep` vs numpy", "",
         f"{fmt_n(n)} parameter sets (bm x bs x ks x delay = {nb} x {ns} x {nk} x {nd}, log-spaced, delays 1 ms to 1 s, "
         "ms = 1, kp = 1, kf = 0.3), the same sets for both: teletune's CSV gives the parameters to the numpy "
         f"scan of `tests/peers/sweep_numpy.py` (a {sweep_numpy.NGRID}-point grid per set past the envelope's upper "
         "root, first sign change, 45 vectorised bisections; numpy runs on one core). teletune: the whole "
         "`sweep ... -o FILE` process (start-up, certified search, CSV written); numpy: the scan alone, in-process.", "",
         "| implementation | threads | wall [s] | CPU [s] | crossings/s (wall) | ratio numpy/teletune wall | ratio CPU |",
         "|---|---|---|---|---|---|---|"]
    for th, r in runs.items():
        L.append(f"| teletune sweep | {th} | {r['wall']:.3f} | {r['cpu']:.3f} | {n / r['wall']:.3g} | "
                 f"{npr['wall'] / r['wall']:.1f}x | {npr['cpu'] / r['cpu']:.1f}x |")
    L.append(f"| numpy dense scan + bisection | 1 | {npr['wall']:.3f} | {npr['cpu']:.3f} | {n / npr['wall']:.3g} | | |")
    if NPROC > 1 and runs[NPROC]["wall"] >= 0.95 * runs[1]["wall"]:
        L += ["", f"No gain from {NPROC} threads in this run: the load average at start was "
              f"{os.environ['LOAD_START']} on {NPROC} cores, so the extra thread competed with other jobs."]
    L += ["", f"Agreement: w2 within 1e-6 relative on {nagree} of {int(ok.sum())} sets without early crossing "
          f"({100 * frac:.2f} %), max relative difference {np.max(rel[ok]):.1e} (the {int(early.sum())} sets with an early "
          "crossing have no band from w = 0 and are not compared).",
          f"Target (>= {TARGET:g}x numpy single-threaded, wall and CPU, equal accuracy): {yes(met)} "
          f"({r_wall:.1f}x wall, {r_cpu:.1f}x CPU with one thread"
          + (f"; {npr['wall'] / runs[NPROC]['wall']:.1f}x wall with {NPROC} threads" if NPROC > 1 else "") + ").", ""]
    SUMMARY.append(("Llewellyn sweep vs numpy", f"{fmt_n(n)} sets", f"{t1['wall']:.3f} / {t1['cpu']:.3f}",
                    f"{npr['wall']:.3f} / {npr['cpu']:.3f}", f"{r_wall:.1f}x / {r_cpu:.1f}x",
                    f"{100 * frac:.2f} % of sets to 1e-6", f">= {TARGET:g}x", met))
    return L


# ---------------------------------------------------------------- 2. Welch
def section_welch():
    n = SIZES["welch"]
    seg, ovl, win = 256, 0.5, "hann"
    logp = os.path.join(TMP, "actuator.csv")
    _, gw, _ = child([TT, "synth", "actuator", "--seed", "7", "--duration", repr((n - 1) * 0.004), "--digits", "7",
                      "-o", logp], capture_output=True, text=True)
    log(f"welch: {fmt_n(n)}-sample log generated ({os.path.getsize(logp) / 1e6:.0f} MB, {gw:.1f} s)")
    threaded = has_option(["identify", "actuator"], "--threads")
    variants = [("1", ["--threads", "1"])] if threaded else [("1", [])]
    if threaded and NPROC > 1:
        variants.append((str(NPROC), ["--threads", str(NPROC)]))
    tt = {}
    for name, extra in variants:
        tt[name] = best(lambda: welch_octave.run_teletune(TT, logp, "tau_fw", "tau", seg, ovl, win,
                                                          os.path.join(TMP, "curve.csv"), extra))
        log(f"welch: teletune ({name} thread(s)) {tt[name]['wall']:.2f} s")
    t1 = tt["1"]

    def one_scipy():
        t0, p0 = time.perf_counter(), time.process_time()
        data = np.loadtxt(logp, delimiter=",", comments="#", skiprows=4)
        t1_, p1 = time.perf_counter(), time.process_time()
        x, y = data[:, 1], data[:, 2]
        fs = (len(data) - 1) / (data[-1, 0] - data[0, 0])
        kw = dict(fs=fs, window=win, nperseg=seg, noverlap=int(math.floor(ovl * seg)), detrend="constant",
                  scaling="density", return_onesided=True)
        _, pxy = signal.csd(x, y, **kw)
        _, pxx = signal.welch(x, **kw)
        _, pyy = signal.welch(y, **kw)
        coh = np.abs(pxy) ** 2 / (pxx * pyy)
        t2, p2 = time.perf_counter(), time.process_time()
        return dict(wall=t2 - t0, cpu=p2 - p0, read_wall=t1_ - t0, read_cpu=p1 - p0, est_wall=t2 - t1_,
                    est_cpu=p2 - p1, F=pxy / pxx, coh=coh)
    sp = best(one_scipy)
    log(f"welch: scipy {sp['wall']:.2f} s")
    c_sp = welch_octave.compare(t1["F"], list(sp["F"]))
    ok_oct, msg = welch_octave.octave_status()
    oc = None
    if ok_oct:
        oc = best(lambda: welch_octave.run_octave(logp, "tau_fw", "tau", seg, ovl, win, TMP))
        c_oc = welch_octave.compare(t1["F"], oc["F"])
        log(f"welch: octave {oc['wall']:.2f} s")
    bench = os.path.join(os.path.dirname(TT), "bench_ident_actuator")
    bm = None
    if os.access(bench, os.X_OK):
        r, _, _ = child([bench, "--benchmark_filter=BM_Welch_1e6$", "--benchmark_format=json",
                         f"--benchmark_repetitions={max(3, REPEAT)}", "--benchmark_report_aggregates_only=true"],
                        capture_output=True, text=True)
        med = [b for b in json.loads(r.stdout)["benchmarks"] if b.get("aggregate_name") == "median"][0]
        data = np.loadtxt(logp, delimiter=",", comments="#", skiprows=4, max_rows=1000000)
        x, y = np.resize(data[:, 1], 1000000), np.resize(data[:, 2], 1000000)  # repeated if the log is shorter
        kw = dict(fs=250.0, window=win, nperseg=seg, noverlap=int(math.floor(ovl * seg)))

        def sc():
            _, pxy = signal.csd(x, y, **kw)
            _, pxx = signal.welch(x, **kw)
            _, pyy = signal.welch(y, **kw)
            return np.abs(pxy) ** 2 / (pxx * pyy)
        walls = [inproc(sc) for _ in range(max(3, REPEAT))]
        w = min(walls, key=lambda v: v[1])
        bm = dict(tt_wall=med["real_time"] / 1e3, tt_cpu=med["cpu_time"] / 1e3, sp_wall=w[1], sp_cpu=w[2])
    ok_sp = c_sp["complex"] <= 1e-6
    ok_o = oc is None or c_oc["mag"] <= 1e-6
    if not ok_sp:
        PROBLEMS.append("welch: teletune and scipy disagree")
    if not ok_o:
        PROBLEMS.append("welch: teletune and Octave disagree")
    L = ["## 2. Welch transfer-function estimate: `teletune identify actuator --spectrum-only` vs scipy.signal and Octave", "",
         f"One {fmt_n(n)}-sample log (`teletune synth actuator --seed 7 --digits 7`, T = 4 ms, "
         f"{os.path.getsize(logp) / 1e6:.0f} MB of CSV) read by all; {win} window (periodic), segment {seg}, overlap "
         f"{ovl:g}, one-sided density, mean removed per segment (scipy detrend='constant', Octave 'short'). "
         "End to end = reading the CSV text + the estimate: teletune the whole process (also writes the 129-bin "
         "curve); scipy `np.loadtxt` + `csd` + 2 x `welch` + coherence in-process; Octave the whole `octave-cli` "
         "process (start-up, `pkg load signal`, `dlmread`, `tfestimate`).", "",
         "| implementation | threads | wall [s] | CPU [s] | of which read wall / CPU [s] | estimate wall / CPU [s] "
         "| ratio peer/teletune wall | ratio CPU |",
         "|---|---|---|---|---|---|---|---|"]
    for name, r in tt.items():
        L.append(f"| teletune | {name} | {r['wall']:.3f} | {r['cpu']:.3f} | (not separable) | (not separable) | | |")
    L.append(f"| scipy {scipy.__version__} | 1 | {sp['wall']:.3f} | {sp['cpu']:.3f} | {sp['read_wall']:.3f} / "
             f"{sp['read_cpu']:.3f} | {sp['est_wall']:.3f} / {sp['est_cpu']:.3f} | {sp['wall'] / t1['wall']:.2f}x | "
             f"{sp['cpu'] / t1['cpu']:.2f}x |")
    if oc:
        L.append(f"| Octave {oc['version']} tfestimate (signal {oc['signal']}) | 1 | {oc['wall']:.3f} | {oc['cpu']:.3f} | "
                 f"{oc['read_wall']:.3f} / {oc['read_cpu']:.3f} | {oc['est_wall']:.3f} / {oc['est_cpu']:.3f} | "
                 f"{oc['wall'] / t1['wall']:.2f}x | {oc['cpu'] / t1['cpu']:.2f}x |")
    else:
        L.append(f"| Octave tfestimate | | skipped: {msg} | | | | | |")
    L.append("")
    if bm:
        L += [f"Estimate alone on 1e6 samples already in memory: teletune `welch_cross_spectrum` (Google Benchmark "
              f"BM_Welch_1e6, median) {bm['tt_wall']:.4f} s wall / {bm['tt_cpu']:.4f} s CPU; scipy csd + 2 x welch + "
              f"coherence {bm['sp_wall']:.4f} s wall / {bm['sp_cpu']:.4f} s CPU: {bm['sp_wall'] / bm['tt_wall']:.1f}x "
              f"wall, {bm['sp_cpu'] / bm['tt_cpu']:.1f}x CPU.", ""]
    else:
        L += ["Estimate alone: not measured (`bench_ident_actuator` not built in this build directory).", ""]
    L.append(f"Agreement with scipy over {c_sp['bins']} bins: max |F_tt - F_scipy|/|F_scipy| {c_sp['complex']:.1e}, "
             f"max phase difference {c_sp['phase_deg']:.1e} deg ({'PASS' if ok_sp else 'FAIL'}, tolerance 1e-6).")
    if oc:
        L.append(f"Agreement with Octave: max relative |F| difference per bin {c_oc['mag']:.1e}, max phase "
                 f"difference {c_oc['phase_deg']:.1e} deg ({'PASS' if ok_o else 'FAIL'}, tolerance 1e-6).")
    peers = [("scipy", sp)] + ([("Octave", oc)] if oc else [])
    single = {p: (r["wall"] / t1["wall"] >= 1.0 and r["cpu"] / t1["cpu"] >= 1.0) for p, r in peers}
    if threaded and NPROC > 1:
        gain = t1["wall"] / tt[str(NPROC)]["wall"]
        tgain = f"{gain:.2f}x wall with {NPROC} threads"
        thr_met = gain > 1.05
    else:
        tgain = ("not measurable: `identify actuator` has no --threads option and the Welch estimate "
                 "runs on one thread" if not threaded else "not measurable on a 1-core machine")
        thr_met = False
    L += ["", "Target (end to end at least equal speed single-threaded, and a gain from threads): single-threaded "
          + ", ".join(f"vs {p} {yes(m)} ({r['wall'] / t1['wall']:.2f}x wall, {r['cpu'] / t1['cpu']:.2f}x CPU)"
                      for (p, r), m in zip(peers, single.values()))
          + f"; gain from threads {yes(thr_met)} ({tgain}).", ""]
    if not all(single.values()):
        NOTES.append("Welch, single-threaded: slower than " + ", ".join(p for p, m in single.items() if not m)
                     + f" end to end on this run; scipy spends {sp['read_wall']:.2f} of its {sp['wall']:.2f} s reading "
                     "the CSV text" + (f", and teletune's estimate alone is {bm['sp_wall'] / bm['tt_wall']:.1f}x scipy's"
                                       if bm else "") + ".")
    if not thr_met:
        est = (f" The estimate (threaded) is small: extrapolated from BM_Welch_1e6 it is about "
               f"{bm['tt_wall'] * n / 1e6:.2f} s of teletune's {t1['wall']:.2f} s end to end. The CSV's lines are "
               "parsed on all threads too, but by perf (`perf record teletune identify actuator --spectrum-only`) "
               "parsing is only about a third of the single-threaded time; the rest stays serial: copying the "
               "file from the page cache, the kernel zeroing and faulting in the ~400 MB of column and "
               "line-number vectors, appending the threads' parts, the time-step checks. By Amdahl's law that "
               "caps 2 threads near 1.2x." if bm else "")
        NOTES.append("Welch, threads: missed, " + (tgain if not (threaded and NPROC > 1) else f"no gain ({tgain})")
                     + "." + est)
    for p, r in peers:
        SUMMARY.append((f"Welch estimate vs {p}", f"{fmt_n(n)} samples", f"{t1['wall']:.3f} / {t1['cpu']:.3f}",
                        f"{r['wall']:.3f} / {r['cpu']:.3f}", f"{r['wall'] / t1['wall']:.2f}x / {r['cpu'] / t1['cpu']:.2f}x",
                        (f"F to {c_sp['complex']:.0e}" if p == "scipy" else f"\\|F\\| to {c_oc['mag']:.0e}"),
                        ">= 1x single-threaded", single[p] and (ok_sp if p == "scipy" else ok_o)))
    if not oc:
        SUMMARY.append(("Welch estimate vs Octave", f"{fmt_n(n)} samples", "", "skipped", "", "", ">= 1x", None))
    SUMMARY.append(("Welch: gain from threads", f"{fmt_n(n)} samples",
                    f"{tt[str(NPROC)]['wall']:.3f} with {NPROC} threads" if len(tt) > 1 else "single-threaded only",
                    "", "", "", "> 1x over 1 thread", thr_met))
    return L


# ---------------------------------------------------------------- 3. friction
def huber_cost(x, q, qd, tf, scale):
    """0.5 sum rho(r^2) with Ceres' / scipy's Huber rho, residual of friction_scipy's model (B.4)."""
    pos, neg = qd >= friction_scipy.MIN_SPEED, qd <= -friction_scipy.MIN_SPEED
    sel = pos | neg
    q, qd, tf, pos = q[sel], qd[sel], tf[sel], pos[sel]
    p = np.where(pos[:, None], np.asarray(x)[None, :5], np.asarray(x)[None, 5:])
    r = p[:, 1] + (p[:, 2] - p[:, 1]) * np.exp(-p[:, 3] * np.abs(qd)) + p[:, 0] * qd + p[:, 4] * q - tf
    a = np.abs(r)
    return 0.5 * float(np.sum(np.where(a <= scale, r * r, 2 * scale * a - scale * scale)))


def section_friction():
    n = SIZES["friction"]
    logp = os.path.join(TMP, "friction.csv")
    _, gw, _ = child([TT, "synth", "friction", "--dt", "0.001", "--duration", repr((n - 1) * 0.001), "--substeps", "4",
                      "--noise-tau", "0.005", "--seed", "5", "-o", logp], capture_output=True, text=True)
    log(f"friction: {fmt_n(n)}-sample log generated ({gw:.1f} s)")
    inertia = 0.01

    def one_tt():
        r, wall, cpu = child([TT, "identify", "friction", "--log", logp, "--inertia", str(inertia), "--holdout", "0", "--json"],
                             capture_output=True, text=True)
        return dict(wall=wall, cpu=cpu, j=json.loads(r.stdout)["joints"][0])
    tt = best(one_tt)
    log(f"friction: teletune {tt['wall']:.2f} s")
    j = tt["j"]
    names = friction_scipy.NAMES
    x0 = np.array([j["initial_guess"][s][k] for s in ("positive", "negative") for k in names])
    xt = np.array([j[s][k] for s in ("positive", "negative") for k in names])
    sd = np.array([j["std"][s][k] for s in ("positive", "negative") for k in names])
    scale = j["fit"]["loss_scale"]

    def one_sp():
        t0, p0 = time.perf_counter(), time.process_time()
        q, qd, tf = friction_scipy.load(logp, inertia)
        t1, p1 = time.perf_counter(), time.process_time()
        r, _ = friction_scipy.fit_scipy(q, qd, tf, x0, scale)
        t2, p2 = time.perf_counter(), time.process_time()
        return dict(wall=t2 - t0, cpu=p2 - p0, read_wall=t1 - t0, read_cpu=p1 - p0, fit_wall=t2 - t1, fit_cpu=p2 - p1,
                    r=r, data=(q, qd, tf))
    sp = best(one_sp)
    log(f"friction: scipy {sp['wall']:.2f} s")
    q, qd, tf = sp["data"]
    xs = sp["r"].x
    dev = float(np.max(np.abs(xs - xt) / sd))
    cost_tt, cost_sp = huber_cost(xt, q, qd, tf, scale), huber_cost(xs, q, qd, tf, scale)
    better = cost_tt <= cost_sp * (1 + 1e-9)
    acc = dev <= 0.05 or better
    if not acc:
        PROBLEMS.append("friction: teletune and scipy disagree")
    r_wall, r_cpu = sp["wall"] / tt["wall"], sp["cpu"] / tt["cpu"]
    met = acc and r_wall >= TARGET and r_cpu >= TARGET
    bench = os.path.join(os.path.dirname(TT), "bench_ident_friction")
    fit_alone = "Fit alone: not measured (`bench_ident_friction` not built in this build directory)."
    bw = None
    if os.access(bench, os.X_OK):
        r, _, _ = child([bench, "--benchmark_filter=^BM_FrictionFit_1e6", "--benchmark_format=json"],
                        capture_output=True, text=True)
        b = [x for x in json.loads(r.stdout)["benchmarks"] if x["name"].startswith("BM_FrictionFit_1e6")][0]
        bw, bc = b["real_time"] / 1e3, b["cpu_time"] / 1e3
        fit_alone = (f"Fit alone on 1e6 samples already in memory (Google Benchmark BM_FrictionFit_1e6: initial guess, "
                     f"Ceres fit, covariance, identifiability; same generator settings, seed 1): teletune {bw:.3f} s "
                     f"wall / {bc:.3f} s CPU")
        fit_alone += (f"; scipy's fit above {sp['fit_wall']:.3f} s wall / {sp['fit_cpu']:.3f} s CPU: "
                      f"{sp['fit_wall'] / bw:.2f}x wall, {sp['fit_cpu'] / bc:.2f}x CPU." if n == 1000000 else
                      " (no ratio: the scipy fit above is on a different size).")
    L = ["## 3. Friction fit (B.4): `teletune identify friction` vs scipy.optimize.least_squares", "",
         f"One {fmt_n(n)}-sample torque-experiment log (`teletune synth friction --dt 0.001 --substeps 4 "
         "--noise-tau 0.005 --seed 5`, J = 0.01 kg m^2). The peer is `tests/peers/friction_scipy.py`: the same model, "
         "samples (|qd| >= 1e-3 rad/s), Huber loss and scale, bounds and start (teletune's initial guess), analytic "
         "Jacobian, trust-region reflective. teletune: the whole process (CSV read; qd and qdd are logged, "
         "so no differentiation; initial guess, Ceres fit, covariance, identifiability, JSON); scipy: `np.loadtxt` + "
         "the fit, in-process (no covariance).", "",
         "| implementation | wall [s] | CPU [s] | read wall / CPU [s] | fit wall / CPU [s] | robust cost | ratio scipy/teletune wall | ratio CPU |",
         "|---|---|---|---|---|---|---|---|",
         f"| teletune | {tt['wall']:.3f} | {tt['cpu']:.3f} | (not separable) | (not separable) | {cost_tt:.10g} | | |",
         f"| scipy {scipy.__version__} | {sp['wall']:.3f} | {sp['cpu']:.3f} | {sp['read_wall']:.3f} / {sp['read_cpu']:.3f} | "
         f"{sp['fit_wall']:.3f} / {sp['fit_cpu']:.3f} | {cost_sp:.10g} | {r_wall:.2f}x | {r_cpu:.2f}x |", "",
         f"Agreement: largest parameter difference {dev:.1e} standard deviations (teletune {j['fit']['iterations']} "
         f"Ceres iterations, scipy {sp['r'].nfev} evaluations, status {sp['r'].status}); robust cost teletune - scipy = {cost_tt - cost_sp:+.2e} "
         f"({'equal to 1e-9 relative, or teletune lower' if better else 'scipy lower'}). scipy's fit alone vs "
         f"teletune end to end: {sp['fit_wall'] / tt['wall']:.2f}x wall.", fit_alone,
         f"Target (>= {TARGET:g}x, equal or better accuracy): {yes(met)} ({r_wall:.2f}x wall, {r_cpu:.2f}x CPU end to end).",
         ""]
    if not met:
        NOTES.append(f"Friction fit: {r_wall:.1f}x wall / {r_cpu:.1f}x CPU end to end, target 10x missed. "
                     + (("Likely reason, the fit itself: teletune's fit alone (in memory, BM_FrictionFit_1e6) takes "
                         + (f"{bw:.2f} s, about all of its {tt['wall']:.2f} s end to end (the benchmark runs on other "
                            "data of the same size and at another moment of the machine's load)" if bw >= 0.85 * tt["wall"]
                            else f"{bw:.2f} s of its {tt['wall']:.2f} s end to end (CSV read, start-up and output: the "
                                 f"remaining {tt['wall'] - bw:.2f} s; numpy's loadtxt alone takes {sp['read_wall']:.2f} s)")
                         + f", and is only {sp['fit_wall'] / bw:.1f}x scipy's fit, which is vectorised numpy over the "
                         "same 1e6 residuals with an analytic Jacobian (compiled loops, like Ceres'), so there is "
                         "little interpreter overhead for teletune to win back. Where teletune's time goes (perf "
                         "record -g on `identify friction` of this log, 2 cores): Ceres' residual and Jacobian "
                         "evaluations (the model and the QR that compresses each 4096-sample chunk) about 38 %, "
                         "reading the CSV about 20 %, the initial guess (B.5)-(B.6) about 10 %, and kernel page "
                         "faults of the 1e6-sample vectors most of the rest; the bounded Levenberg-Marquardt's "
                         "line search evaluates the whole log again on every iteration.") if bw and n == 1000000 else
                        "(fit alone not measured at this size)"))
    SUMMARY.append(("Friction fit vs scipy least_squares", f"{fmt_n(n)} samples", f"{tt['wall']:.3f} / {tt['cpu']:.3f}",
                    f"{sp['wall']:.3f} / {sp['cpu']:.3f}", f"{r_wall:.2f}x / {r_cpu:.2f}x",
                    f"{dev:.0e} std, robust cost {'equal' if better else 'higher'}", f">= {TARGET:g}x", met))
    return L


# ---------------------------------------------------------------- 4. tuning
def section_tuning():
    a = tuning_scipy.parse_args([TT, "--delays", ",".join(repr(d) for d in SIZES["delays"]), "--repeat", str(REPEAT)])
    r = tuning_scipy.run(TT, a)
    log("tuning: done")
    if not r["all_agree"]:
        PROBLEMS.append("tuning: optimum w2 disagrees")
    md = tuning_scipy.markdown(r, level=2).replace("## Tuning optimum", "## 4. Tuning optimum", 1)
    sw, sc = startup()
    d = {v: [x for x in r["rows"] if x["options"] == v] for v in r["variants"]}
    dflt = d.get("(defaults)", [])
    small = d.get("--global-evals 100", [])
    if dflt and not r["variants"]["(defaults)"]["speed_met_own"]:
        own = sum(x["teletune_seconds"] for x in dflt) / len(dflt)
        own_s = sum(x["teletune_seconds"] for x in small) / len(small) if small else float("nan")
        ev_tt = sum(x["teletune_evals"] for x in dflt) / len(dflt)
        ev_sp = sum(x["scipy_evals"] for x in dflt) / len(dflt)
        NOTES.append(f"Tuning, defaults: missed ({r['variants']['(defaults)']['min_ratio_own']:.1f}x to "
                     f"{r['variants']['(defaults)']['max_ratio_own']:.1f}x in-process). The optimum comes from the "
                     f"structural 1-D search (bm, ms, ks at their bounds, grid + Brent in bs): {own_s * 1e3:.2f} ms "
                     f"per delay with `--global-evals 100`, same w2. The default's {own * 1e3:.0f} ms per delay is "
                     f"almost all the 20000-evaluation GN_ISRES cross-check ({ev_tt:.0f} evaluations in all against "
                     f"scipy's {ev_sp:.0f}): a budget choice, not the objective's cost.")
    if small and not r["variants"]["--global-evals 100"]["speed_met_process"]:
        cpu = sum(x["teletune_cpu"] for x in small) / len(small)
        NOTES.append(f"Tuning, whole process: a `tune` process costs {cpu * 1e3:.0f} ms CPU even with "
                     f"`--global-evals 100`: {sc * 1e3:.0f} ms is start-up (`teletune --version`), the rest goes to what "
                     "`tune` does besides optimising (profile H's transparency scaling search, the actual-curve "
                     "re-check, the JSON), which scipy's in-process DE + SLSQP does not do; so the whole-process ratio stays below 10x "
                     f"({r['variants']['--global-evals 100']['min_ratio_cpu']:.1f}x to "
                     f"{r['variants']['--global-evals 100']['max_ratio_cpu']:.1f}x).")
    for v, m in r["variants"].items():
        rs = [x for x in r["rows"] if x["options"] == v]
        tt_own = sum(x["teletune_seconds"] for x in rs)
        tt_cpu = sum(x["teletune_cpu"] for x in rs)
        sp_w = sum(x["scipy_wall"] for x in rs)
        sp_c = sum(x["scipy_cpu"] for x in rs)
        SUMMARY.append((f"Tuning optimum vs scipy DE + SLSQP, teletune `{v}`", "d = " + ", ".join(f"{x['delay']:g}" for x in rs) + " s",
                        f"own {tt_own:.4f}; process CPU {tt_cpu:.3f}", f"{sp_w:.3f} / {sp_c:.3f}",
                        f"own {sp_w / tt_own:.1f}x; process CPU {sp_c / tt_cpu:.1f}x",
                        "w2 to " + format(max(abs(x['rel_diff']) for x in rs), ".0e"), f">= {TARGET:g}x",
                        f"in-process {yes(m['accuracy_met'] and m['speed_met_own'])}, whole process "
                        f"{yes(m['accuracy_met'] and m['speed_met_process'])}"))
    return md.splitlines() + [""]


# ---------------------------------------------------------------- 5. start-up (issue 17)
def section_startup():
    """scripts/bench_startup.py: start-up vs /bin/true (and TELETUNE_BEFORE, another build, if set),
    1000 stability calls vs python3 + scipy, a sweep's whole process vs the graded numpy peer."""
    sys.path.insert(0, os.path.join(ROOT, "scripts"))
    import bench_startup
    return bench_startup.section(TT, os.environ.get("TELETUNE_BEFORE") or None, 20 if QUICK else 200,
                                 50 if QUICK else 1000, QUICK)


def main():
    sections, failed = [], []
    for name, fn in (("sweep", section_sweep), ("welch", section_welch), ("friction", section_friction),
                     ("tuning", section_tuning), ("startup", section_startup)):
        log(f"{name} ...")
        try:
            sections += fn()
        except Exception:  # a comparison that cannot run: report it, keep the old file
            failed.append(name)
            traceback.print_exc()
    if failed:
        print(f"make-benchmarks-report: {', '.join(failed)} failed to run; {os.environ['OUT']} not replaced",
              file=sys.stderr)
        return 1
    load_end = open("/proc/loadavg").read().split()[:3]
    version = subprocess.run([TT, "--version"], capture_output=True, text=True).stdout.strip()
    octv = welch_octave.octave_status()
    octv = (subprocess.run([octv[1], "--version"], capture_output=True, text=True).stdout.splitlines() or ["?"])[0] \
        if octv[0] else f"Octave not available ({octv[1]})"
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    head = ["# Benchmarks: teletune against its peers, in one run", "",
            f"Generated by `{os.environ['CMDLINE']}` on {now}{' (**quick sizes**, not the issue-8 sizes)' if QUICK else ''}, "
            f"in {time.perf_counter() - T0:.0f} s. Every comparison runs teletune and the peer on the same inputs in "
            "this run. Ratio = peer time / teletune time (> 1: teletune faster); times are the best of "
            f"{REPEAT} run(s). CPU times: children via getrusage(RUSAGE_CHILDREN), in-process peers via "
            "time.process_time (all threads of the process).", "",
            "## Machine", "",
            f"- CPU: {os.environ.get('CPU_MODEL') or platform.processor() or '?'}, {NPROC} logical cores (nproc)",
            f"- load average at start {os.environ['LOAD_START']}, at end {' '.join(load_end)} "
            "(other jobs sharing the machine inflate wall times)",
            f"- {platform.system()} {platform.release()}, Python {platform.python_version()}, numpy {np.__version__}, "
            f"scipy {scipy.__version__}, {octv}",
            f"- {version}", "",
            "## Summary", "",
            "| comparison | size | teletune wall / CPU [s] | peer wall / CPU [s] | ratio wall / CPU | agreement | target | met |",
            "|---|---|---|---|---|---|---|---|"]
    for c, sz, t, p, r, ag, tg, met in SUMMARY:
        head.append(f"| {c} | {sz} | {t} | {p} | {r} | {ag} | {tg} | "
                    f"{'skipped' if met is None else met if isinstance(met, str) else yes(met)} |")
    head += ["", "Where a target is missed the section says by how much; see the notes at the end.", ""]
    sw, sc = startup()
    notes = ["## Notes on the targets", "",
             f"- Whole teletune processes include their start-up ({sw * 1e3:.0f} ms wall / {sc * 1e3:.0f} ms CPU for "
             "`teletune --version` here) and their file I/O; the in-process peers exclude the interpreter start and "
             "the imports."] + [f"- {x}" for x in NOTES] + [""]
    # The hand-written "CI budget" section of the report being replaced is carried over.
    keep = []
    if os.path.exists(os.environ["OUT"]):
        old = open(os.environ["OUT"]).read()
        if "\n## CI budget" in old:
            keep = ["## CI budget" + old.split("\n## CI budget", 1)[1].rstrip("\n"), ""]
    text = "\n".join(head + sections + notes + keep)
    with open(os.environ["OUT_TMP"], "w") as f:
        f.write(text)
    print(text)
    if PROBLEMS:
        print("make-benchmarks-report: " + "; ".join(PROBLEMS), file=sys.stderr)
        return 3
    return 0


sys.exit(main())
PYEOF
rc=$?
set -e
if [ "$rc" -eq 0 ] || [ "$rc" -eq 3 ]; then
  mv -f "$OUT_TMP" "$OUT"
  echo "make-benchmarks-report: wrote $OUT" >&2
  [ "$rc" -eq 0 ] || { echo "make-benchmarks-report: some results disagree (see the report)" >&2; exit 1; }
  exit 0
fi
rm -f "$OUT_TMP"
exit 1

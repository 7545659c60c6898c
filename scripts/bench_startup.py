#!/usr/bin/python3
"""Issue 17, fast start: start-up and batch figures of the teletune CLI (reports/benchmarks.md,
section 5; scripts/make-benchmarks-report.sh runs it, or alone with --splice).

1. Start-up: `teletune --version` and `teletune stability ...` (one PF-F set) against /bin/true,
   N runs of each in turn (true, version, stability, true, ...); per run the wall time of
   posix_spawn + wait and the child's CPU time (wait4's rusage); the median of the per-round
   differences to /bin/true is the start-up cost. With --before EXE the same for another build
   (the one-piece executable that linked every library).
2. 1000 calls of `teletune stability ... --json` in a bash loop against the same loop calling
   /usr/bin/python3 tests/peers/stability_scipy.py (numpy + scipy.optimize.brentq, the same w2),
   whole loops (bash's and its children's CPU via RUSAGE_CHILDREN).
3. A sweep as a whole process (start-up, analysis, CSV written) against the whole process of the
   vectorised numpy peer tests/peers/sweep_numpy_graded.py (grid graded by the resonance, bisection,
   CSV written), on the same 1e5 sets as section 1; w2 agreement to 1e-6.

Usage: /usr/bin/python3 scripts/bench_startup.py BUILD/bin/teletune [--before EXE] [--runs N]
           [--calls N] [--quick] [--splice reports/benchmarks.md]
Prints the Markdown section; --splice replaces (or inserts, before "## Notes on the targets") the
section "## 5. ..." of that file in place.
"""
import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = "/usr/bin/python3"
SYSTEM = ["--bm", "4", "--ms", "1", "--bs", "10", "--ks", "20", "--kp", "1", "--kf", "0.3", "--delay", "0.1"]
SWEEP = ["--vary", "bm=1:20:10:log", "--vary", "bs=1:100:10:log", "--vary", "ks=1:100:10:log",
         "--vary", "delay=0.001:1:100:log"]
TITLE = "## 5. Start-up and batches of small calls: the lean executable (issue 17)"


def spawn(cmd):
    """(wall, cpu) of one run of cmd, output to /dev/null."""
    with open(os.devnull, "wb") as null:
        t0 = time.perf_counter()
        pid = os.posix_spawn(cmd[0], cmd, os.environ, file_actions=[(os.POSIX_SPAWN_DUP2, null.fileno(), 1),
                                                                    (os.POSIX_SPAWN_DUP2, null.fileno(), 2)])
        _, status, ru = os.wait4(pid, 0)
        wall = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {os.waitstatus_to_exitcode(status)}")
    return wall, ru.ru_utime + ru.ru_stime


def startup(cmds, runs):
    """cmds: {label: argv}; returns {label: dict(wall=[...], cpu=[...])}, interleaved rounds."""
    res = {k: dict(wall=[], cpu=[]) for k in cmds}
    for k, c in cmds.items():  # warm-up (page cache)
        spawn(c)
    for _ in range(runs):
        for k, c in cmds.items():
            w, u = spawn(c)
            res[k]["wall"].append(w)
            res[k]["cpu"].append(u)
    return res


def child(cmd, **kw):
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, **kw)
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} exited {r.returncode}: {(r.stderr or '')[-2000:]}")
    return r, wall, (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)


def shell_loop(argv, calls):
    q = " ".join(f"'{a}'" for a in argv)
    _, wall, cpu = child(["bash", "-c", f"for ((i = 0; i < {calls}; i++)); do {q} > /dev/null; done"],
                         capture_output=True, text=True)
    return wall, cpu


def ms(x):
    return f"{1e3 * x:.2f}"


def nlibs(exe):
    out = subprocess.run(["ldd", exe], capture_output=True, text=True).stdout
    return len([l for l in out.splitlines() if "=>" in l or l.strip().startswith("/")])


def section(tt, before, runs, calls, quick, peer_calls=None, repeat=None):
    peer_calls = peer_calls or calls
    import numpy as np
    sys.path.insert(0, os.path.join(ROOT, "tests", "peers"))
    import stability_scipy  # noqa: F401  (the peer must import: numpy + scipy present)

    L = [TITLE, ""]
    load0 = " ".join(open("/proc/loadavg").read().split()[:3])
    # 1. start-up
    cmds = {"/bin/true": ["/bin/true"], "after --version": [tt, "--version"],
            "after stability": [tt, "stability", *SYSTEM]}
    if before:
        cmds["before --version"] = [before, "--version"]
        cmds["before stability"] = [before, "stability", *SYSTEM]
    r = startup(cmds, runs)
    base_w, base_c = r["/bin/true"]["wall"], r["/bin/true"]["cpu"]
    L += [f"Start-up, {runs} rounds (each command once a round, in turn, after one warm-up run each; load average "
          f"{load0} on {os.cpu_count()} cores at the start). `stability` is `teletune stability "
          f"{' '.join(SYSTEM)}` (text output). Excess = the median over rounds of (command - /bin/true) in the same "
          "round. Libraries: `ldd` lines of the executable.", "",
          "| command | libraries | wall median [ms] | wall min [ms] | CPU median [ms] | excess over /bin/true, wall [ms] | "
          "excess CPU [ms] | under 5 ms more |", "|---|---|---|---|---|---|---|---|"]
    rows = {}
    for k, v in r.items():
        dw = statistics.median(a - b for a, b in zip(v["wall"], base_w))
        dc = statistics.median(a - b for a, b in zip(v["cpu"], base_c))
        rows[k] = (dw, dc)
        exe = cmds[k][0]
        libs = nlibs(exe) if exe != "/bin/true" else nlibs("/bin/true")
        ok = "" if k == "/bin/true" else ("yes" if dw < 5e-3 else "**no**")
        L.append(f"| `{k}` | {libs} | {ms(statistics.median(v['wall']))} | {ms(min(v['wall']))} | "
                 f"{ms(statistics.median(v['cpu']))} | {'' if k == '/bin/true' else ms(dw)} | "
                 f"{'' if k == '/bin/true' else ms(dc)} | {ok} |")
    if before:
        L += ["", f"Before/after (median excess wall): `--version` {ms(rows['before --version'][0])} -> "
              f"{ms(rows['after --version'][0])} ms, `stability` {ms(rows['before stability'][0])} -> "
              f"{ms(rows['after stability'][0])} ms. Before: the one-piece executable of the same sources "
              "(every library linked: Ceres, glog, gflags, SuiteSparse, BLAS, NLopt, PLplot, cairo, matio, HDF5, curl, "
              "Kerberos, FFTW, OpenSSL, KDL, ...)."]
    # 2. 1000 calls
    t_tt = shell_loop([tt, "stability", *SYSTEM, "--json"], calls)
    t_py = shell_loop([PY, os.path.join(ROOT, "tests", "peers", "stability_scipy.py"), *SYSTEM], peer_calls)
    # per call, so that a shorter peer loop (--peer-calls) compares the same thing
    t_py = (t_py[0] * calls / peer_calls, t_py[1] * calls / peer_calls)
    t_true = shell_loop(["/bin/true"], calls)
    w2_tt = float(re.search(r'"w2": ([0-9.eE+-]+)', subprocess.run([tt, "stability", *SYSTEM, "--json"],
                                                                    capture_output=True, text=True).stdout).group(1))
    w2_py = float(re.search(r'"w2": ([0-9.eE+-]+)', subprocess.run(
        [PY, os.path.join(ROOT, "tests", "peers", "stability_scipy.py"), *SYSTEM], capture_output=True,
        text=True).stdout).group(1))
    L += ["", f"{calls} calls in a bash loop (`for ((i = 0; i < {calls}; i++)); do CMD > /dev/null; done`, the whole "
          "loop: bash and its children)" + (f"; the python loop ran {peer_calls} calls, scaled to {calls}" if peer_calls != calls else "")
          + ":", "",
          "| loop body | wall [s] | CPU [s] | per call wall [ms] | ratio python/teletune wall | ratio CPU |",
          "|---|---|---|---|---|---|",
          f"| `teletune stability ... --json` | {t_tt[0]:.2f} | {t_tt[1]:.2f} | {ms(t_tt[0] / calls)} | "
          f"{t_py[0] / t_tt[0]:.1f}x | {t_py[1] / t_tt[1]:.1f}x |",
          f"| `python3 tests/peers/stability_scipy.py ...` (numpy, scipy brentq) | {t_py[0]:.2f} | {t_py[1]:.2f} | "
          f"{ms(t_py[0] / calls)} | | |",
          f"| `/bin/true` (the loop's own cost) | {t_true[0]:.2f} | {t_true[1]:.2f} | {ms(t_true[0] / calls)} | | |",
          "", f"Same answer: w2 = {w2_tt:.12g} (teletune) and {w2_py:.12g} rad/s (scipy), relative difference "
          f"{abs(w2_tt - w2_py) / w2_tt:.1e}."]
    # 3. sweep, whole processes
    sweep = SWEEP if not quick else ["--vary", "bm=1:20:10:log", "--vary", "bs=1:100:10:log",
                                     "--vary", "ks=1:100:10:log", "--vary", "delay=0.001:1:10:log"]
    n = 1
    for s in sweep[1::2]:
        n *= int(s.split(":")[2])
    tmp = tempfile.mkdtemp(prefix="teletune-startup.")
    tcsv, pcsv = os.path.join(tmp, "t.csv"), os.path.join(tmp, "p.csv")
    fixed = ["--ms", "1", "--kp", "1", "--kf", "0.3"]
    rep = repeat or (3 if not quick else 1)
    tt_runs = {}
    for th in sorted({1, os.cpu_count() or 1}):
        tt_runs[th] = min((child([tt, "sweep", *fixed, "--mm", "1", "--km", "0", "--threads", str(th), "-q", *sweep,
                                  "-o", tcsv], capture_output=True, text=True)[1:] for _ in range(rep)))
    peer = min((child([PY, os.path.join(ROOT, "tests", "peers", "sweep_numpy_graded.py"), *fixed, *sweep, "-o", pcsv],
                      capture_output=True, text=True)[1:] for _ in range(rep)))
    import csv
    with open(tcsv, newline="") as f:
        rows_t = list(csv.DictReader(f))
    w2t = np.array([float(x["w2"]) if x["w2"] else np.inf for x in rows_t])
    early = np.array([x["early_crossing"] == "true" for x in rows_t])
    w2p = np.loadtxt(pcsv, delimiter=",", skiprows=1)[:, 7]
    ok = ~early
    rel = np.abs(w2p - w2t) / w2t
    agree = float(np.mean(rel[ok] < 1e-6))
    t1 = tt_runs[1]
    met_w, met_c = peer[0] / t1[0] >= 10, peer[1] / t1[1] >= 10
    L += ["", f"Sweep, whole processes (best of {rep}): `teletune sweep` on the {n:,} sets of section 1 (start-up, "
          "certified search, CSV of 17 columns written) against `python3 tests/peers/sweep_numpy_graded.py` on the "
          "same grid (interpreter start, numpy import, a 128-point grid per set graded by the resonance, 45 "
          "vectorised bisections, CSV of 8 columns written with np.savetxt; one core).", "",
          "| implementation | threads | wall [s] | CPU [s] | sets/s (wall) | ratio peer/teletune wall | ratio CPU |",
          "|---|---|---|---|---|---|---|"]
    for th, (w, c) in tt_runs.items():
        L.append(f"| teletune sweep | {th} | {w:.3f} | {c:.3f} | {n / w:.3g} | {peer[0] / w:.1f}x | {peer[1] / c:.1f}x |")
    L.append(f"| numpy graded grid + bisection | 1 | {peer[0]:.3f} | {peer[1]:.3f} | {n / peer[0]:.3g} | | |")
    L += ["", f"Agreement: w2 within 1e-6 relative on {100 * agree:.2f} % of the {int(ok.sum())} sets without early "
          f"crossing (the graded grid misses some first crossings that teletune's certified search finds; max "
          f"relative difference {np.max(rel[ok]):.1e}).",
          f"Target (>= 10x whole process, one thread): wall {'yes' if met_w else '**no**'} ({peer[0] / t1[0]:.1f}x), "
          f"CPU {'yes' if met_c else '**no**'} ({peer[1] / t1[1]:.1f}x).", ""]
    for p in (tcsv, pcsv):
        os.remove(p)
    os.rmdir(tmp)
    return L


def splice(path, lines):
    text = open(path).read()
    block = "\n".join(lines).rstrip("\n") + "\n\n"
    m = re.search(r"^## 5\. .*?(?=^## )", text, flags=re.S | re.M)
    if m:
        text = text[:m.start()] + block + text[m.end():]
    else:
        i = text.index("## Notes on the targets")
        text = text[:i] + block + text[i:]
    tmp = path + ".tmp"
    open(tmp, "w").write(text)
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("teletune")
    ap.add_argument("--before")
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--calls", type=int, default=1000)
    ap.add_argument("--peer-calls", type=int, help="calls in the python loop (default --calls), scaled to --calls")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeat", type=int, help="sweep runs of each, best taken (default 3, --quick 1)")
    ap.add_argument("--splice")
    a = ap.parse_args()
    if a.quick:
        a.runs, a.calls = min(a.runs, 20), min(a.calls, 50)
    lines = section(os.path.abspath(a.teletune), a.before and os.path.abspath(a.before), a.runs, a.calls, a.quick, a.peer_calls, a.repeat)
    if a.splice:
        splice(a.splice, lines)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())

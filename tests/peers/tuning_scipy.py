#!/usr/bin/python3
"""Peer comparison: `teletune tune` (the stable-band optimum, thesis 4.23) against scipy.optimize.

Solves the same problem as `teletune tune --kp KP --kf KF --delay D --bm-max BM --ms-min MS --json`
(objective "envelope", method "constrained", the defaults):

    maximise  w2_env(bm, bs, ks, ms)   upper root of the lower envelope (4.20)-(4.22):
              a u^2 + b u + c = 0, u = w^2, a = kk ms^2, b = kk bs^2 - 2 kk ks ms - bs bm,
              c = kk ks^2 (kk = kp kf); w2_env = sqrt(u_high), 0 when there is no real root
    s.t.      0 < bm <= bm_max, ms >= ms_min, 0 < bs <= bs_max,
              ks <= A sqrt(bm bs / (d^2 kp kf))          (4.19, A = --ks-margin, default 1)

with scipy.optimize.differential_evolution (the constraint as a NonlinearConstraint) followed by
scipy.optimize.minimize(method='SLSQP') from the DE point. Variables and box are teletune's
(lib/tuning/src/tuner.cpp): the logarithms of (bm, bs, ks, ms) over
    bm in [1e-4 bm_max, bm_max], bs in [1e-7 bs_max, bs_max], ks in [1e-10 ks_hi, ks_hi],
    ms in [ms_min, 1e4 ms_min],  ks_hi = A sqrt(bm_max bs_max / (d^2 kp kf)).
Both run on each delay in the same run; reported: the optimum w2 of each, their relative
difference, the constraint slack of each point, and the times: teletune's own "seconds"
(optimisation alone), the wall and CPU time of the whole teletune process (CPU via
resource.getrusage(RUSAGE_CHILDREN), i.e. also the profile-H search, re-check and JSON), scipy's
wall (time.perf_counter) and CPU time (time.process_time) of DE + SLSQP. The speed target (>= 10x)
is judged twice: in-process (scipy DE + SLSQP wall / teletune's own "seconds") and conservatively
(scipy CPU / CPU of the whole teletune process, start-up and profile H included).

Usage: /usr/bin/python3 tests/peers/tuning_scipy.py BUILD/bin/teletune
           [--delays 0.01,0.1,0.5,1] [--kp 1] [--kf 0.3] [--bm-max 4] [--ms-min 1] [--bs-max 1e4]
           [--ks-margin 1] [--seed 1] [--repeat 1] [--json]
Prints a Markdown section (or, with --json, one JSON object). Exit 0 when every delay agrees
to --tolerance (default 1e-6 relative), 1 otherwise.
"""
import argparse
import json
import math
import resource
import subprocess
import sys
import time

import numpy as np
import scipy
from scipy.optimize import NonlinearConstraint, differential_evolution, minimize

TARGET = 10.0  # speed target of issue 8: >= 10x the scipy version, equal or better accuracy


def w2_envelope(bm, bs, ks, ms, kk):
    """(4.22): upper root of a u^2 + b u + c (u = w^2), as lib/network/src/pff.cpp computes it;
    0 when the envelope never reaches zero (teletune's objective value then)."""
    a = kk * ms * ms
    b = kk * bs * bs - 2.0 * kk * ks * ms - bs * bm
    c = kk * ks * ks
    disc = b * b - 4.0 * a * c
    if disc < 0.0 and disc >= -1e-14 * b * b:
        disc = 0.0
    if not (b < 0.0) or not (disc >= 0.0):
        return 0.0
    q = 0.5 * (-b + math.sqrt(disc))
    w = math.sqrt(q / a)
    return w if math.isfinite(w) else 0.0


class Problem:
    def __init__(self, kp, kf, d, bm_max, ms_min, bs_max, ks_margin):
        self.kk = kp * kf
        self.d, self.A = d, ks_margin
        self.bm_max, self.ms_min, self.bs_max = bm_max, ms_min, bs_max
        ks_hi = ks_margin * math.sqrt(bm_max * bs_max / (d * d * self.kk))
        self.lb = [math.log(bm_max * 1e-4), math.log(bs_max * 1e-7), math.log(ks_hi * 1e-10), math.log(ms_min)]
        self.ub = [math.log(bm_max), math.log(bs_max), math.log(ks_hi), math.log(ms_min * 1e4)]
        self.c0 = math.log(ks_margin) - math.log(d * math.sqrt(self.kk))
        self.evals = 0

    def neg_w2(self, x):
        self.evals += 1
        return -w2_envelope(math.exp(x[0]), math.exp(x[1]), math.exp(x[2]), math.exp(x[3]), self.kk)

    def slack_log(self, x):
        """ln(A bound) - ln ks >= 0, i.e. (4.19) in the logarithmic coordinates."""
        return self.c0 + 0.5 * (x[0] + x[1]) - x[2]

    def ks_bound(self, bm, bs):
        return math.sqrt(bm * bs / (self.d * self.d * self.kk))


def solve_scipy(pr, seed, popsize, maxiter, tol):
    nlc = NonlinearConstraint(pr.slack_log, 0.0, np.inf)
    bounds = list(zip(pr.lb, pr.ub))
    de = differential_evolution(pr.neg_w2, bounds, constraints=(nlc,), seed=seed, popsize=popsize,
                                maxiter=maxiter, tol=tol, polish=False, init="latinhypercube")
    de_evals = pr.evals
    sl = minimize(pr.neg_w2, de.x, method="SLSQP", bounds=bounds,
                  constraints=[{"type": "ineq", "fun": pr.slack_log, "jac": lambda x: np.array([0.5, 0.5, -1.0, 0.0])}],
                  options={"ftol": 1e-15, "maxiter": 500})
    x = sl.x if (sl.fun <= de.fun and pr.slack_log(sl.x) >= -1e-12) else de.x
    return dict(x=np.exp(x), de_w2=-de.fun, de_evals=de_evals, de_nit=de.nit, slsqp_w2=-sl.fun,
                slsqp_status=sl.message, slsqp_evals=pr.evals - de_evals, evals=pr.evals)


def run_teletune(tt, a, d, extra):
    cmd = [tt, "tune", "--kp", repr(a.kp), "--kf", repr(a.kf), "--delay", repr(d), "--bm-max", repr(a.bm_max),
           "--ms-min", repr(a.ms_min), "--bs-max", repr(a.bs_max), "--ks-margin", repr(a.ks_margin),
           "--seed", str(a.seed), "--json", "-q", *extra.split()]
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if res.returncode not in (0, 4):  # 4: negative verdict, the optimum is still printed
        raise RuntimeError(f"{' '.join(cmd)} failed ({res.returncode}): {res.stderr.strip()}")
    j = json.loads(res.stdout)
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    return dict(j=j, wall=wall, cpu=cpu, cmd=" ".join(["teletune"] + cmd[1:]))


def run(teletune, a):
    """Runs both on every delay; returns a dict of results (used by make-benchmarks-report.sh)."""
    rows = []
    for d in a.delays:
        pr = Problem(a.kp, a.kf, d, a.bm_max, a.ms_min, a.bs_max, a.ks_margin)
        best = None
        for _ in range(a.repeat):  # best (smallest wall) of --repeat runs; the result is deterministic
            pr.evals = 0
            p0, t0 = time.process_time(), time.perf_counter()
            s = solve_scipy(pr, a.seed, a.popsize, a.maxiter, a.de_tol)
            wall_sp, cpu_sp = time.perf_counter() - t0, time.process_time() - p0
            if best is None or wall_sp < best[1]:
                best = (s, wall_sp, cpu_sp)
        s, wall_sp, cpu_sp = best
        bm, bs, ks, ms = s["x"]
        w_sp = w2_envelope(bm, bs, ks, ms, pr.kk)
        slack_sp = a.ks_margin * pr.ks_bound(bm, bs) - ks
        for extra in a.variants:
            t = min((run_teletune(teletune, a, d, extra) for _ in range(a.repeat)), key=lambda v: v["wall"])
            j = t["j"]
            w_tt = j.get("w2_objective", j["w2"])  # the objective (4.22) scipy solves; "w2" is the actual band end
            slack_tt = a.ks_margin * pr.ks_bound(j["bm"], j["bs"]) - j["ks"]
            rel = (w_tt - w_sp) / w_tt
            x = dict(
                delay=d, options=extra or "(defaults)", w2_teletune=w_tt, w2_scipy=w_sp, w2_de=s["de_w2"],
                # the same objective evaluated here at teletune's optimum: both implement (4.22) alike
                w2_teletune_recomputed=w2_envelope(j["bm"], j["bs"], j["ks"], j["ms"], pr.kk),
                rel_diff=rel, agree=abs(rel) <= a.tolerance,
                # better or equal: not below scipy by more than rounding (scipy's SLSQP point may
                # sit 1e-12 relative outside the constraint, which buys it that much w2)
                teletune_at_least_as_good=w_tt >= w_sp * (1 - 1e-11) and slack_tt >= -1e-9 * max(1.0, abs(j["ks"])),
                scipy_feasible=bool(slack_sp >= -1e-9 * max(1.0, abs(ks))),
                teletune_point=dict(bm=j["bm"], bs=j["bs"], ks=j["ks"], ms=j["ms"], slack=slack_tt),
                scipy_point=dict(bm=bm, bs=bs, ks=ks, ms=ms, slack=slack_sp),
                teletune_seconds=j["optimisation"]["seconds"], teletune_evals=j["optimisation"]["evaluations"],
                teletune_wall=t["wall"], teletune_cpu=t["cpu"], scipy_wall=wall_sp, scipy_cpu=cpu_sp,
                scipy_evals=s["evals"], de_evals=s["de_evals"], de_nit=s["de_nit"], slsqp_status=s["slsqp_status"],
                ratio_cpu=cpu_sp / t["cpu"] if t["cpu"] > 0 else float("inf"),
                ratio_wall=wall_sp / t["wall"], ratio_own=wall_sp / j["optimisation"]["seconds"])
            acc = x["agree"] or x["teletune_at_least_as_good"]
            x["target_met_own"] = x["ratio_own"] >= TARGET and acc
            x["target_met_process"] = x["ratio_cpu"] >= TARGET and acc
            rows.append(x)
    variants = {}
    for v in a.variants:
        rs = [x for x in rows if x["options"] == (v or "(defaults)")]
        variants[v or "(defaults)"] = dict(
            accuracy_met=all(x["agree"] or x["teletune_at_least_as_good"] for x in rs),
            speed_met_own=all(x["ratio_own"] >= TARGET for x in rs),
            speed_met_process=all(x["ratio_cpu"] >= TARGET for x in rs),
            min_ratio_own=min(x["ratio_own"] for x in rs), max_ratio_own=max(x["ratio_own"] for x in rs),
            min_ratio_cpu=min(x["ratio_cpu"] for x in rs), max_ratio_cpu=max(x["ratio_cpu"] for x in rs))
    return dict(rows=rows, target=TARGET, variants=variants, all_agree=all(x["agree"] for x in rows),
                scipy=scipy.__version__, numpy=np.__version__,
                settings=dict(kp=a.kp, kf=a.kf, bm_max=a.bm_max, ms_min=a.ms_min, bs_max=a.bs_max,
                              ks_margin=a.ks_margin, seed=a.seed, popsize=a.popsize, maxiter=a.maxiter,
                              de_tol=a.de_tol, tolerance=a.tolerance))


def yes(b):
    return "yes" if b else "**no**"


def markdown(r, level=2):
    s = r["settings"]
    h = "#" * level
    L = [f"{h} Tuning optimum (4.23): teletune tune vs scipy.optimize (differential evolution + SLSQP)", "",
         f"Problem: `teletune tune --kp {s['kp']:g} --kf {s['kf']:g} --delay D --bm-max {s['bm_max']:g} "
         f"--ms-min {s['ms_min']:g} --json` (objective envelope (4.22), constraint (4.19) with A = "
         f"{s['ks_margin']:g}, bs <= {s['bs_max']:g}). scipy {r['scipy']}: `differential_evolution` "
         f"(seed {s['seed']}, popsize {s['popsize']}, maxiter {s['maxiter']}, tol {s['de_tol']:g}, "
         "constraint as `NonlinearConstraint`, no polish) then `minimize(method='SLSQP')` from the DE point, "
         "on teletune's variables (logarithms of bm, bs, ks, ms) and box, objective in plain Python floats. "
         "teletune CPU/wall: the whole process (start-up, also profile H, the actual-curve re-check, JSON); "
         "\"own\": the optimisation time it reports itself (in-process, like scipy's, which excludes the "
         "interpreter start and `import scipy`). Ratios = scipy / teletune: \"own\" = scipy wall / teletune own "
         "(like for like), \"CPU\" = scipy CPU / whole teletune process CPU (conservative). Target: ratio >= "
         f"{r['target']:g} with equal or better w2, judged both ways. `--global-evals 100` (the smallest budget allowed) "
         "keeps teletune's structural 1-D search and COBYLA polish and shrinks the GN_ISRES cross-check "
         "from 20000 evaluations.", "",
         "| d [s] | teletune options | w2 teletune [rad/s] | w2 scipy [rad/s] | (tt - scipy)/tt "
         "| teletune own / wall / CPU [s] | scipy wall / CPU [s] | evaluations tt / scipy | ratio CPU "
         "| ratio own | target met own / CPU |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]
    for x in r["rows"]:
        L.append(f"| {x['delay']:g} | `{x['options']}` | {x['w2_teletune']:.12g} | {x['w2_scipy']:.12g} | "
                 f"{x['rel_diff']:+.1e} | {x['teletune_seconds']:.4f} / {x['teletune_wall']:.3f} / "
                 f"{x['teletune_cpu']:.3f} | {x['scipy_wall']:.3f} / {x['scipy_cpu']:.3f} | "
                 f"{x['teletune_evals']} / {x['scipy_evals']} | {x['ratio_cpu']:.1f}x | {x['ratio_own']:.1f}x | "
                 f"{yes(x['target_met_own'])} / {yes(x['target_met_process'])} |")
    L.append("")
    seen = set()
    for x in r["rows"]:
        if x["delay"] in seen:
            continue
        seen.add(x["delay"])
        p, q = x["teletune_point"], x["scipy_point"]
        L.append(f"- d = {x['delay']:g} s: teletune bm = {p['bm']:.6g}, bs = {p['bs']:.10g}, ks = {p['ks']:.10g}, "
                 f"ms = {p['ms']:.6g} (slack {p['slack']:.1e} N/m); scipy bm = {q['bm']:.6g}, bs = {q['bs']:.10g}, "
                 f"ks = {q['ks']:.10g}, ms = {q['ms']:.6g} (slack {q['slack']:.1e} N/m"
                 f"{'' if x['scipy_feasible'] else ', INFEASIBLE'}); DE alone w2 = {x['w2_de']:.10g} "
                 f"({x['de_evals']} evaluations, {x['de_nit']} generations)")
    L.append("")
    for v, m in r["variants"].items():
        L.append(f"- teletune `{v}`: accuracy equal or better at every delay: {yes(m['accuracy_met'])}; "
                 f"speed target (>= {r['target']:g}x at every delay) in-process: {yes(m['speed_met_own'])} "
                 f"({m['min_ratio_own']:.1f}x to {m['max_ratio_own']:.1f}x), whole-process CPU: "
                 f"{yes(m['speed_met_process'])} ({m['min_ratio_cpu']:.1f}x to {m['max_ratio_cpu']:.1f}x)")
    L.append("")
    return "\n".join(L)


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("teletune")
    ap.add_argument("--delays", default="0.01,0.1,0.5,1", type=lambda s: [float(v) for v in s.split(",")])
    ap.add_argument("--kp", type=float, default=1.0)
    ap.add_argument("--kf", type=float, default=0.3)
    ap.add_argument("--bm-max", type=float, default=4.0)
    ap.add_argument("--ms-min", type=float, default=1.0)
    ap.add_argument("--bs-max", type=float, default=1e4)
    ap.add_argument("--ks-margin", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=1, help="seed of both teletune's GN_ISRES and scipy's DE")
    ap.add_argument("--popsize", type=int, default=15, help="DE population multiplier (scipy default 15)")
    ap.add_argument("--maxiter", type=int, default=1000, help="DE generations at most (scipy default 1000)")
    ap.add_argument("--de-tol", type=float, default=0.01, help="DE relative convergence tolerance (scipy default 0.01)")
    ap.add_argument("--tolerance", type=float, default=1e-6, help="agreement of the optimum w2, relative")
    ap.add_argument("--repeat", type=int, default=1, help="time the best (smallest wall) of N runs of each")
    # teletune's default objective is "robust" (a 1 % gain margin, another problem than scipy's);
    # the like-for-like comparison is the envelope objective with the default (adaptive) budgets.
    ap.add_argument("--variants", default=["--objective envelope", "--objective envelope --global-evals 100"],
                    type=lambda v: v.split(";"),
                    help="';'-separated teletune option sets to time, '' = defaults "
                         "(default: '--objective envelope;--objective envelope --global-evals 100')")
    ap.add_argument("--json", action="store_true")
    return ap.parse_args(argv)


def main():
    a = parse_args()
    r = run(a.teletune, a)
    print(json.dumps(r, indent=1, default=str) if a.json else markdown(r))
    return 0 if r["all_agree"] else 1


if __name__ == "__main__":
    sys.exit(main())

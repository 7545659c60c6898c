#!/usr/bin/python3
"""Compare teletune's friction models with the published fits of the NNFM data set (issue 15).

The data set (Long et al., NNFM, https://github.com/longshike/NNFM-A-Novel-Neural-Network-Modeling-
Approach-for-Robot-Flexible-Joints-Friction) has no license, so teletune does not ship it: this script
reads it from a git directory (bare or not) or clones the public repository. For the Franka Panda logs
case3_* (joint 2) and case4_* (joint 7), slow / middle / high speed, it runs

    teletune identify friction --log LOG --q qJ --qd dqJ --qdd ddqJ --tau qJ_tau_J_compensate \
        --inertia 0 --validate LOG --dynamic [--position-model TERM] --json

(in-sample: every sample of the log, stiction included) and computes, from the log's own columns of
the published models' predictions, their RMS over the same samples. Held out: fitted on slow,
validated on middle. Writes a markdown table (stdout, or --out FILE).

Exit codes: 0 ok, 1 a teletune run failed (or, with --require-pinn, a log's best model is above the
PINN's RMS over all samples; the table is written first), 2 bad command line, 77 the data set is absent and could
not be cloned (ctest SKIP_RETURN_CODE).
"""
import argparse
import csv
import io
import json
import math
import os
import subprocess
import sys
import tempfile

REPO_URL = "https://github.com/longshike/NNFM-A-Novel-Neural-Network-Modeling-Approach-for-Robot-Flexible-Joints-Friction"
COMMIT = "a343d3a"
CASES = [("case3", 2), ("case4", 7)]
SPEEDS = ["slow", "middle", "high"]
PUBLISHED = ["PINN", "Stribeck", "LuGre", "Dahl"]
TABLE = "Comparative data/friction_model_comparison_all_results_filtered.csv"
SKIP = 77


def git_show(gitdir, path):
    return subprocess.run(["git", "--git-dir", gitdir, "show", f"{COMMIT}:{path}"], check=True,
                          capture_output=True).stdout


def find_gitdir(arg, cache):
    """The git directory holding commit COMMIT, or None."""
    cands = []
    if arg:
        cands += [arg, os.path.join(arg, ".git"), os.path.join(arg, "repo")]
    cands.append(os.path.join(cache, "nnfm.git"))
    for c in cands:
        if os.path.isdir(c) and subprocess.run(["git", "--git-dir", c, "cat-file", "-e", f"{COMMIT}^{{commit}}"],
                                               capture_output=True).returncode == 0:
            return c
    return None


def clone(cache):
    dst = os.path.join(cache, "nnfm.git")
    os.makedirs(cache, exist_ok=True)
    print(f"compare-nnfm: cloning {REPO_URL} into {dst} ...", file=sys.stderr)
    r = subprocess.run(["git", "clone", "--bare", "--quiet", REPO_URL, dst], capture_output=True, text=True)
    if r.returncode != 0:
        print(f"compare-nnfm: the NNFM data set is not here and cannot be cloned (offline?): {r.stderr.strip()}\n"
              f"  give its git directory with --nnfm DIR (commit {COMMIT}); skipping", file=sys.stderr)
        return None
    return dst


def rms(e):
    if not e:
        return float("nan")
    s = sum(x * x for x in e)
    return math.sqrt(s / len(e)) if math.isfinite(s) else float("inf")


def read_log(raw):
    rows = list(csv.reader(io.StringIO(raw.decode())))
    head = [h.strip() for h in rows[0]]
    cols = {h: [] for h in head}
    for r in rows[1:]:
        if not r:
            continue
        for h, v in zip(head, r):
            try:
                cols[h].append(float(v))
            except ValueError:
                cols[h].append(float("nan"))
    return cols


def run_teletune(exe, log, val, j, term):
    cmd = [exe, "identify", "friction", "--log", log, "--q", f"q{j}", "--qd", f"dq{j}", "--qdd", f"ddq{j}",
           "--tau", f"q{j}_tau_J_compensate", "--inertia", "0", "--validate", val, "--dynamic", "--json"]
    if term:
        cmd += ["--position-model", term]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {r.returncode}: {r.stderr.strip()[-2000:]}")
    v = json.loads(r.stdout)["joints"][0]["validation"]
    return {m["name"]: m["rms"] for m in v["models"]}, v["best"], v["samples"]


def best_of(models, with_term):
    """The lowest RMS among the models without (or also with) a position term."""
    c = {k: x for k, x in models.items() if with_term or "+" not in k}
    k = min(c, key=c.get)
    return k, c[k]


def f4(x):
    return "inf" if x == float("inf") else ("-" if x is None or x != x else f"{x:.4f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--teletune", required=True, help="teletune executable")
    ap.add_argument("--nnfm", help="git directory of the NNFM repository (bare or a checkout; default $NNFM_GITDIR); "
                    "cloned when absent")
    ap.add_argument("--cache", default=os.path.join(tempfile.gettempdir(), "teletune-nnfm"),
                    help="where to clone and extract (default: $TMPDIR/teletune-nnfm)")
    ap.add_argument("--no-clone", action="store_true", help="never clone: skip (77) when the data set is absent")
    ap.add_argument("--position-model", default="poly:3",
                    help="also fit with this term (teletune --position-model; default poly:3, 'off' = not)")
    ap.add_argument("--require-pinn", action="store_true",
                    help="exit 1 unless, on every log, the best model (with the term when one is given) has an "
                    "RMS over all samples at most the PINN's over the same samples (issue 15's goal)")
    ap.add_argument("--out", help="write the markdown table here (default stdout)")
    a = ap.parse_args()
    if not os.access(a.teletune, os.X_OK):
        print(f"compare-nnfm: --teletune {a.teletune}: not an executable", file=sys.stderr)
        return 2
    gitdir = find_gitdir(a.nnfm or os.environ.get("NNFM_GITDIR"), a.cache)
    if gitdir is None:
        if a.no_clone:
            print(f"compare-nnfm: the NNFM data set (commit {COMMIT}) is not at {a.nnfm or a.cache}; skipping",
                  file=sys.stderr)
            return SKIP
        gitdir = clone(a.cache)
        if gitdir is None:
            return SKIP
    term = None if a.position_model in ("", "off", "none") else a.position_model
    os.makedirs(a.cache, exist_ok=True)
    table = {}
    for r in csv.DictReader(io.StringIO(git_show(gitdir, TABLE).decode())):
        table[(r["Case"], r["Speed"], r["Model"])] = float(r["RMS"])
    results = []
    logs = {}
    for case, j in CASES:
        for sp in SPEEDS:
            name = f"{case}_{sp}"
            raw = git_show(gitdir, f"Comparative data/Franka Robot/{name}.csv")
            path = os.path.join(a.cache, f"{name}.csv")
            with open(path, "wb") as f:
                f.write(raw)
            logs[name] = path
            cols = read_log(raw)
            y = cols[f"q{j}_tau_J_compensate"]
            pub = {m: rms([yi - pi for yi, pi in zip(y, cols[m])]) for m in PUBLISHED}
            models, best, n = run_teletune(a.teletune, path, path, j, term)
            if n != len(y):
                raise RuntimeError(f"{name}: teletune scored {n} samples, the file has {len(y)}")
            results.append(dict(name=name, joint=j, n=n, models=models, best=best, pub=pub,
                                table=table.get((case, sp, "PINN"), float("nan"))))
            print(f"compare-nnfm: {name}: best {best} {models[best]:.4f}, PINN all samples {pub['PINN']:.4f}",
                  file=sys.stderr)
    held = []
    for case, j in CASES:
        models, best, n = run_teletune(a.teletune, logs[f"{case}_slow"], logs[f"{case}_middle"], j, term)
        held.append((case, j, models, best))
        # validation.best must never recommend a position term that hurts held out.
        if "+" in best and models[best] > models[best.split("+")[0]]:
            raise RuntimeError(f"{case}: validation.best is {best}, worse held out than {best.split('+')[0]}")

    out = io.StringIO()
    w = out.write
    cmd = ("teletune identify friction --log LOG --q qJ --qd dqJ --qdd ddqJ --tau qJ_tau_J_compensate "
           f"--inertia 0 --validate LOG --dynamic{' --position-model ' + term if term else ''}")
    w(f"Generated by `scripts/compare-nnfm.py --teletune TELETUNE --nnfm GITDIR{' --position-model ' + term if term else ' --position-model off'}` "
      f"(NNFM commit {COMMIT}); teletune: `{cmd}`. RMS [N m] over every sample of the log (stiction "
      "included; in-sample), the published models' from their prediction columns in the same file, "
      "the PINN table value from `friction_model_comparison_all_results_filtered.csv`.\n\n")
    hdr = ["log", "samples", "ours best (no term)", "RMS"]
    if term:
        hdr += [f"ours best (+{term})", "RMS"]
    hdr += ["PINN all samples", "ours / PINN"]
    if term:
        hdr += [f"ours +{term} / PINN"]
    hdr += ["PINN table", "best / PINN table", "Stribeck / LuGre / Dahl (all samples)"]
    w("| " + " | ".join(hdr) + " |\n|" + "---|" * len(hdr) + "\n")
    for r in results:
        k0, v0 = best_of(r["models"], False)
        p = r["pub"]["PINN"]
        row = [f"{r['name']} (j{r['joint']})", str(r["n"]), k0, f4(v0)]
        if term:
            k1, v1 = best_of(r["models"], True)
            row += [k1, f4(v1)]
        row += [f4(p), f"{v0 / p:.2f}"]
        if term:
            row += [f"{v1 / p:.2f}"]
        row += [f4(r["table"]), f"{(v1 if term else v0) / r['table']:.2f}",
                " / ".join(f4(r["pub"][m]) for m in ("Stribeck", "LuGre", "Dahl"))]
        w("| " + " | ".join(row) + " |\n")
    def tally(with_term):
        r = [best_of(x["models"], with_term)[1] / x["pub"]["PINN"] for x in results]
        return sum(v <= 1 for v in r), min(r), max(r)
    n0, lo0, hi0 = tally(False)
    w(f"\nAt or below the PINN's RMS over all samples: without a term on {n0} of {len(results)} logs "
      f"({lo0:.3f}-{hi0:.3f}x)")
    if term:
        n1, lo1, hi1 = tally(True)
        w(f", with +{term} on {n1} of {len(results)} ({lo1:.3f}-{hi1:.3f}x)")
    w(".\n")
    w("\nHeld out (fitted on the slow log, validated on the middle one), RMS [N m] over all samples:\n\n")
    hh = ["joint", "best without term", "RMS"] + ([f"best with +{term}", "RMS", "term helps held out", "validation.best"] if term else [])
    w("| " + " | ".join(hh) + " |\n|" + "---|" * len(hh) + "\n")
    for case, j, models, best in held:
        k0, v0 = best_of(models, False)
        row = [f"{case} (j{j})", k0, f4(v0)]
        if term:
            k1, v1 = min(((k, x) for k, x in models.items() if "+" in k), key=lambda kv: kv[1])
            base = k1.split("+")[0]
            row += [k1, f4(v1), "yes" if v1 < models[base] else f"no ({f4(models[base])} without)", best]
        w("| " + " | ".join(row) + " |\n")
    text = out.getvalue()
    if a.out:
        tmp = a.out + ".tmp"
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, a.out)
    else:
        sys.stdout.write(text)
    if a.require_pinn:
        above = [(r["name"], best_of(r["models"], bool(term)), r["pub"]["PINN"]) for r in results]
        above = [(n, k, v, p) for n, (k, v), p in above if not v <= p]
        for n, k, v, p in above:
            print(f"compare-nnfm: {n}: best model {k} {v:.4f} N m is above the PINN's {p:.4f} N m over all samples",
                  file=sys.stderr)
        if above:
            return 1
        print(f"compare-nnfm: on all {len(results)} logs the best model is at or below the PINN's RMS over all samples",
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except (RuntimeError, subprocess.CalledProcessError) as e:
        print(f"compare-nnfm: {e}", file=sys.stderr)
        sys.exit(1)

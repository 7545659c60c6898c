# Identification on public real-robot logs (issue 15; data/real/README.md: sources, Apache-2.0).
# No model is planted in these logs, so every bound is derived here from the data themselves:
# trivial predictors (zero torque, position = goal, the best static gain), a brute-force
# least-squares fit of the same model structure, the torque spread at rest, and physics
# (a stiffer servo gain gives a faster closed loop).
R=$SRC/data/real

# --- friction: TIAGo arm_1 (vertical axis: no gravity), fit on 0-37 s, validate on 37-80 s.
# The log has jittered time stamps (7.7-12.3 ms) and no qdd column: qdd is estimated from q.
expect_exit 0 $TT identify friction --log $R/tiago_arm1/arm1_fit.csv --inertia 0 \
  --validate $R/tiago_arm1/arm1_validation.csv --json
expect_grep "qdd estimated from q" err.txt
/usr/bin/python3 - out.txt $R/tiago_arm1/arm1_fit.csv $R/tiago_arm1/arm1_validation.csv <<'PY'
import csv, json, math, sys
j = json.load(open(sys.argv[1]))["joints"][0]
def load(p):
    return [(float(r["qd"]), float(r["tau"])) for r in csv.DictReader(l for l in open(p) if not l.startswith("#"))]
fit, val = load(sys.argv[2]), load(sys.argv[3])
assert j["fit"]["status"] == "converged", j["fit"]["status"]
v = j["validation"]
assert v["held_out"] and v["samples"] == len(val), (v["held_out"], v["samples"], len(val))
# Brute force: Coulomb + viscous per direction by ordinary least squares on the moving samples
# (|qd| > 1e-3 rad/s, the fit's stuck threshold), the structure of the simplified model (6.13).
def line(pts):
    n = len(pts); sx = sum(p[0] for p in pts); sy = sum(p[1] for p in pts)
    sxx = sum(p[0] ** 2 for p in pts); sxy = sum(p[0] * p[1] for p in pts)
    b = (n * sxy - sx * sy) / (n * sxx - sx * sx)
    return (sy - b * sx) / n, b
pos, neg = line([p for p in fit if p[0] > 1e-3]), line([p for p in fit if p[0] < -1e-3])
s = j["simplified"]
for got, want in ((s["positive"]["tau_c"], pos[0]), (s["negative"]["tau_c"], neg[0]),
                  (s["positive"]["kappa"], pos[1]), (s["negative"]["kappa"], neg[1])):
    assert abs(got - want) <= 1e-3 * max(abs(want), 0.1), ("simplified vs least squares", got, want)
pred = lambda qd: pos[0] + pos[1] * qd if qd > 1e-3 else (neg[0] + neg[1] * qd if qd < -1e-3 else 0.0)
bf_rms = math.sqrt(sum((t - pred(q)) ** 2 for q, t in val) / len(val))
assert abs(v["rms_simplified"] - bf_rms) <= 0.05 * bf_rms, (v["rms_simplified"], bf_rms)
# Bounds from the held-out log: the best model explains >= 75 % of the torque's mean square
# (RMS below half the RMS of tau, the zero-torque predictor); it cannot beat the spread of the
# torque at rest (|qd| <= 1e-3: stiction there is undetermined by qd), weighted by its share.
rms_tau = math.sqrt(sum(t * t for _, t in val) / len(val))
rest = [t for q, t in val if abs(q) <= 1e-3]
floor = math.sqrt(sum(t * t for t in rest) / len(val)) * 0.5
models = {m["name"]: m for m in v["models"]}
best = models[v["best"]]
assert best["rms"] == min(m["rms"] for m in v["models"]), "validation.best is not the lowest RMS"
assert floor < best["rms"] < 0.5 * rms_tau, (floor, best["rms"], rms_tau)
assert models["static_b4"]["rms"] < 0.5 * rms_tau, (models["static_b4"]["rms"], rms_tau)
# No spring loads a vertical-axis joint: a position term fitted here absorbs a model error and
# must be flagged as such.
assert j["consistency"]["position_term_suspect"], j["consistency"]
PY

# What the tuning file carries on this real joint (--dynamic, held out on the other log): the
# runtime model with the lowest held-out RMS among those the feed-forward runs, recomputed here
# from validation.models; a frictional memory whose lag ended on a bound is not one of them; the
# stated validation_rms is that model's.
expect_exit 0 $TT identify friction --log $R/tiago_arm1/arm1_fit.csv --inertia 0 \
  --validate $R/tiago_arm1/arm1_validation.csv --dynamic --json --tuning $SRC/data/replay/tuning.json -o tiago_ff.json
/usr/bin/python3 - out.txt tiago_ff.json <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))["joints"][0]
f = json.load(open(sys.argv[2]))["friction"]["joints"][0]
rms = {m["name"]: m["rms"] for m in j["validation"]["models"]}
runnable = ["static_b4", "simplified_613"]
if not j["frictional_memory"]["at_bound"]:
    runnable.append("frictional_memory")
if not j["lugre"]["at_bound"]:
    runnable.append("lugre")
if not j["lugre"]["joint"]["at_bound"]:
    runnable.append("lugre_joint")
want = min(runnable, key=lambda n: rms[n])
assert f["runtime_model"] == want == j["feed_forward"]["runtime_model"], (f["runtime_model"], want, rms)
assert f["validation_rms"] == rms[want], (f["validation_rms"], rms[want])
assert ("velocity_lag" in f) == (want == "frictional_memory"), f.keys()
assert ("lugre" in f) == want.startswith("lugre"), f.keys()
sel = f["selection"]
assert sel["best"] == j["validation"]["best"] and sel["best_runs_at_runtime"] == (sel["best"] == want), sel
print("TIAGo runtime model", want, rms[want], "N m held out; best of all", sel["best"], sel["best_rms"])
PY
# In-sample (--validate the fitting log) a LuGre model is the written one here: its sigmas are in
# the file and check-config reads them back as the runtime model.
expect_exit 0 $TT identify friction --log $R/tiago_arm1/arm1_fit.csv --inertia 0 \
  --validate $R/tiago_arm1/arm1_fit.csv --dynamic --json --tuning $SRC/data/replay/tuning.json -o tiago_in.json
/usr/bin/python3 - out.txt tiago_in.json <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))["joints"][0]
f = json.load(open(sys.argv[2]))["friction"]["joints"][0]
assert f["runtime_model"] in ("lugre", "lugre_joint"), f["selection"]
src = j["lugre"]["joint"] if f["runtime_model"] == "lugre_joint" else j["lugre"]
assert f["lugre"]["sigma0"] == src["sigma0"] and f["lugre"]["sigma1"] == src["sigma1"], (f["lugre"], src)
PY
expect_exit 0 $TT check-config tiago_in.json
expect_grep "runtime feed-forward lugre" out.txt
expect_exit 0 $TT check-config tiago_ff.json --json
/usr/bin/python3 -c "
import json; c=json.load(open('out.txt'))['friction_feed_forward'][0]; f=json.load(open('tiago_ff.json'))['friction']['joints'][0]
assert c['runtime_model'] == f['runtime_model'], (c, f['runtime_model'])"

# --- actuator: Dynamixel XL330 on a pendulum, goal_position -> position, time stamps jittered
# (median 5.3 ms): refused without --resample, identified on a 5 ms grid.
B=$R/bam_xl330
expect_exit 3 $TT identify actuator --log $B/kp800_chirp.csv --input-col goal_position --output-col position
expect_grep "irregular sampling" err.txt
expect_grep "\-\-resample" err.txt
for kp in 400 800; do
  for T in 0.005 0.01; do
    expect_exit 0 $TT identify actuator --log $B/kp${kp}_chirp.csv --input-col goal_position --output-col position \
      --validate $B/kp${kp}_sin_sin.csv --resample $T --json
    cp out.txt chirp_${kp}_$T.json
  done
  # Estimated on the sum of sines (three frequencies), validated on the chirp.
  expect_exit 0 $TT identify actuator --log $B/kp${kp}_sin_sin.csv --input-col goal_position --output-col position \
    --validate $B/kp${kp}_chirp.csv --resample 0.005 --json
  cp out.txt sinsin_${kp}.json
done
/usr/bin/python3 - $B <<'PY'
import csv, json, math, sys
B = sys.argv[1]
def fit_pct(y, yh):
    m = sum(y) / len(y)
    return 100 * (1 - math.sqrt(sum((a - b) ** 2 for a, b in zip(y, yh))) / math.sqrt(sum((a - m) ** 2 for a in y)))
poles = {}
for kp in (400, 800):
    rows = list(csv.DictReader(l for l in open(f"{B}/kp{kp}_sin_sin.csv") if not l.startswith("#")))
    u = [float(r["goal_position"]) for r in rows]; y = [float(r["position"]) for r in rows]
    g = sum(a * b for a, b in zip(u, y)) / sum(a * a for a in u)  # best static gain, fitted on the validation log itself
    baseline = max(fit_pct(y, u), fit_pct(y, [g * a for a in u]))
    for T in ("0.005", "0.01"):
        j = json.load(open(f"chirp_{kp}_{T}.json"))["joints"][0]
        s = j["second_order"]
        assert s["accepted"] and s["converged"], (kp, T, s["reason"])
        # The model written is the second order: the third order's AIC may be lower on this
        # nonlinear servo, but it is then rejected (the chirp excites order 4 only) or has a pole
        # beyond the Nyquist frequency, and the selection uses neither.
        assert j["order_selection"]["used"] == {"model": "second_order", "by": "auto"}, (kp, T, j["order_selection"]["used"])
        if j["order_selection"]["best_continuous"]["order"] == 3:
            t3 = j["third_order"]
            assert not t3["accepted"] or t3["pole_beyond_nyquist"], (kp, T, t3["reason"], t3["pole_beyond_nyquist"])
        # The dynamic model must predict the held-out log better than perfect tracking and than
        # the best static gain (an oracle fitted on that log), and better than the first order.
        assert s["validation_fit_percent"] > baseline, (kp, T, s["validation_fit_percent"], baseline)
        assert s["validation_fit_percent"] > j["first_order"]["validation_fit_percent"], (kp, T)
        assert s["fit_percent"] > j["first_order"]["fit_percent"], (kp, T)
        poles[(kp, T)] = (complex(*s["poles"][0]), complex(*s["uncertainty"]["pole_std"][0]))
        # The 5-tap FIR on this slow chirp (to 12 rad/s, sampled at 628 rad/s Nyquist) is ill-conditioned:
        # large alternating taps, sum |h| >> |DC|, a gain far beyond the chirp's band. It must be
        # rejected as "taps explode", and the ratio the rule tests must be what the taps give: the peak
        # of |H| over [0, pi/T] (a dense direct evaluation here) over its maximum on the excited band.
        f = j["fir"]; g = f["gain_check"]
        assert not f["accepted"] and "the taps explode" in f["reason"], (kp, T, f["reason"])
        h = f["taps"]; Ts = j["sample_time"]
        H = lambda w: abs(sum(c * complex(math.cos(w * Ts * i), -math.sin(w * Ts * i)) for i, c in enumerate(h)))
        W = [math.pi / Ts * i / 4000 for i in range(4001)]
        peak = max(H(w) for w in W)
        inband = max(H(w) for w in W if any(lo <= w <= hi for lo, hi in g["excited_band"]))
        assert abs(g["peak_gain"] - peak) <= 0.02 * peak, (kp, T, g["peak_gain"], peak)
        assert abs(g["gain_ratio"] - peak / inband) <= 0.03 * peak / inband, (kp, T, g["gain_ratio"], peak / inband)
        assert g["gain_ratio"] > g["gain_ratio_limit"] == 10, (kp, T, g)
        assert abs(g["l1_norm"] - sum(map(abs, h))) <= 1e-9 * g["l1_norm"] and g["l1_norm"] >= peak * 0.999
        # The excited band is the chirp's: below 30 rad/s (its instantaneous frequency 2t < 12 rad/s).
        assert g["excited_band"][-1][1] < 30, (kp, T, g["excited_band"])
    # The same servo identified on a 5 ms and a 10 ms grid: the poles agree within 3 standard deviations.
    (p1, s1), (p2, s2) = poles[(kp, "0.005")], poles[(kp, "0.01")]
    assert abs(p1.real - p2.real) <= 3 * math.hypot(s1.real, s2.real), (kp, p1, p2, s1, s2)
    assert abs(abs(p1.imag) - abs(p2.imag)) <= 3 * math.hypot(s1.imag, s2.imag), (kp, p1, p2, s1, s2)
    # Three sines cannot identify four parameters: the second order is rejected for the excitation.
    j = json.load(open(f"sinsin_{kp}.json"))["joints"][0]
    assert not j["second_order"]["accepted"] and "persistently exciting" in j["second_order"]["reason"], j["second_order"]["reason"]
    assert j["first_order"]["accepted"], j["first_order"]["reason"]
# Physics: the stiffer position gain gives the faster closed loop (natural frequency |p|).
(p4, s4), (p8, s8) = poles[(400, "0.005")], poles[(800, "0.005")]
assert abs(p8) - abs(p4) > 3 * math.hypot(abs(s4), abs(s8)), (p4, p8)
PY

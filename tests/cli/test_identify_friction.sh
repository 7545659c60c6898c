# CLI tests of `teletune identify friction` and `teletune synth friction` (thesis appendix B).
D=$SRC/data/friction
J=0.01

# Synthesis is seeded and reproducible; the committed examples match their README commands.
expect_exit 0 $TT synth friction --experiment sweep --seed 2 --noise-tau 0.005 --digits 7 -o sweep.csv
cmp -s sweep.csv $D/sweep_j7.csv || { echo "FAIL: data/friction/sweep_j7.csv is not reproduced by its command"; exit 1; }
expect_exit 2 $TT synth friction --experiment bogus -o x.csv
expect_exit 0 $TT synth friction --pure-sine --duration 8 -o pure.csv
expect_grep "cannot be told apart" err.txt

# Identification, human table with Table B.1's layout, validation by speed bin.
expect_exit 0 $TT identify friction --log $D/torque_j7.csv --inertia $J --elastic-log $D/sweep_j7.csv \
  --validate $D/spline_j7.csv
expect_grep "positive speed" out.txt
expect_grep "tau_s" out.txt
expect_grep "validation on" out.txt
expect_grep "qd bin" out.txt
expect_grep "Table 6.1 layout" out.txt

# JSON: thesis signs, std, validation_rms; parameters close to Table B.1.
expect_exit 0 $TT identify friction --log $D/torque_j7.csv --inertia $J --elastic-log $D/sweep_j7.csv \
  --validate $D/spline_j7.csv --json
/usr/bin/python3 - out.txt <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
j = d["joints"][0]
truth = {"positive": dict(kappa=0.0214, tau_c=0.1386, tau_s=0.1714, alpha=4, eta=0.0183),
         "negative": dict(kappa=0.0253, tau_c=-0.1008, tau_s=-0.1870, alpha=4, eta=0.0147)}
for side, t in truth.items():
    for k, v in t.items():
        got, sd = j[side][k], j["std"][side][k]
        assert abs(got - v) <= max(5 * sd, 0.03 * abs(v)), (side, k, got, v, sd)
assert j["negative"]["tau_c"] < 0 and j["negative"]["tau_s"] < 0
assert j["q_o"] == 0 and j["qd_threshold"] == 0.005
assert 0.005 < j["validation_rms"] < 0.0439, j["validation_rms"]
assert j["simplified"]["qd_threshold"] == 0.001
PY

# Outputs: curve, plot, standalone model, tuning-file section; inputs are never overwritten.
expect_exit 0 $TT identify friction --log $D/torque_j7.csv --inertia $J --curve c.csv --plot f.svg -o model.json
test -s c.csv && test -s f.svg && test -s model.json
expect_grep "tau_f_model" c.csv
expect_grep "teletune-friction-model" model.json
cat > tun.json <<'JS'
{"format": "teletune-tuning", "version": 1, "provenance": {"tool": "test"}, "sample_time": 0.004}
JS
expect_exit 0 $TT identify friction --log $D/torque_j7.csv --inertia $J --tuning tun.json -o tun2.json
expect_grep '"friction"' tun2.json
expect_grep '"sample_time"' tun2.json
expect_exit 2 $TT identify friction --log $D/torque_j7.csv --inertia $J --tuning tun.json
expect_exit 2 $TT identify friction --log $D/torque_j7.csv --inertia $J --tuning tun.json -o tun.json
expect_exit 2 $TT identify friction --log $D/torque_j7.csv --inertia $J --curve $D/torque_j7.csv

# Multi-joint log: every joint identified, Table 6.1 layout.
expect_exit 0 $TT identify friction --log $D/torque_arm.csv --joints 1..7 --q 'q_{i}' --qd 'qd_{i}' \
  --qdd 'qdd_{i}' --tau 'tau_{i}' --inertia 0.137085,0.108225,0.02886,0.0396825,0.0165152,0.010202,0.0074531 --json
/usr/bin/python3 -c "import json,sys; d=json.load(open('out.txt')); assert [j['joint'] for j in d['joints']]==list(range(1,8))"
expect_exit 2 $TT identify friction --log $D/torque_arm.csv --joints 1..7 --inertia 0.01,0.02

# Missing velocity/acceleration columns: estimated from position (appendix A).
cut -d, -f1,2,5 $D/torque_j7.csv > qonly.csv
expect_exit 0 $TT identify friction --log qonly.csv --inertia $J --min-speed 0.02
expect_grep "estimated from q by the levant" err.txt
expect_exit 0 $TT identify friction --log qonly.csv --inertia $J --min-speed 0.02 --differentiate linear
expect_exit 2 $TT identify friction --log qonly.csv --inertia $J --differentiate spline

# q_o freed: reported as rank-deficient.
expect_exit 0 $TT identify friction --log $D/torque_j7.csv --inertia $J --free-q-o
expect_grep "q_o not identifiable" err.txt
expect_grep "rank-deficient" err.txt

# No motion in one direction: the negative-side parameters are named as not identifiable, null in JSON.
/usr/bin/python3 - $D/torque_j7.csv <<'PY'
import sys
lines = [l for l in open(sys.argv[1]) if not l.startswith('#')]
with open('posonly.csv', 'w') as f:
    f.write(lines[0])
    for l in lines[1:]:
        if float(l.split(',')[2]) >= 0: f.write(l)
PY
expect_exit 0 $TT identify friction --log posonly.csv --inertia $J --json
expect_grep "no motion in the negative direction" err.txt
/usr/bin/python3 -c "
import json; j=json.load(open('out.txt'))['joints'][0]
assert all(v is None for v in j['negative'].values()), j['negative']
assert j['positive']['kappa'] > 0"

# Bad input: missing column, non-numeric cell, NaN -> exit 3 naming file, line and column.
expect_exit 2 $TT identify friction --log $D/torque_j7.csv
expect_exit 3 $TT identify friction --log $D/torque_j7.csv --inertia $J --tau torque
expect_grep "torque" err.txt
printf 't,q,qd,qdd,tau\n0,0,0.1,0,0.2\n0.004,0.1,abc,0,0.2\n' > bad.csv
expect_exit 3 $TT identify friction --log bad.csv --inertia $J
expect_grep "bad.csv" err.txt
expect_grep "qd" err.txt
printf 't,q,qd,qdd,tau\n0,0,0.1,0,0.2\n0.004,0.1,nan,0,0.2\n' > nan.csv
expect_exit 3 $TT identify friction --log nan.csv --inertia $J
expect_grep "nan.csv" err.txt
expect_grep ":3" err.txt
expect_exit 3 $TT identify friction --log missing.csv --inertia $J
# A log without any motion: a computation failure, not garbage.
/usr/bin/python3 -c "
with open('still.csv','w') as f:
    f.write('t,q,qd,qdd,tau\n')
    for i in range(200): f.write(f'{i*0.004},0,0,0,0.01\n')"
expect_exit 1 $TT identify friction --log still.csv --inertia $J
expect_grep "no motion" err.txt

# LuGre (B.3): dynamic data, sigma0/sigma1 fitted with the static part fixed, Euler bound reported.
expect_exit 0 $TT synth friction --lugre-sigma0 200 --lugre-sigma1 1 --dt 0.001 --duration 10 -o lug.csv
expect_exit 0 $TT identify friction --log lug.csv --inertia 0.01 --lugre
expect_grep "LuGre (B.3)" out.txt
expect_grep "explicit Euler stable for dt <" out.txt
expect_exit 2 $TT identify friction --log lug.csv --inertia 0.01 --lugre --lugre-sigma0 -1

# Dynamic models and model selection (issue 15): position-driven LuGre and Maxwell-slip, scored on
# a held-out log; the existing B.4 validation keys stay where they are; the log's sampling reported.
expect_exit 0 $TT synth friction --lugre-sigma0 200 --lugre-sigma1 1 --dt 0.002 --duration 12 --seed 5 --noise-tau 0.005 -o lugv.csv
expect_exit 0 $TT identify friction --log lug.csv --inertia 0.01 --dynamic --validate lugv.csv --json
/usr/bin/python3 - out.txt <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
j = d["joints"][0]
v = j["validation"]
names = [m["name"] for m in v["models"]]
assert sorted(names) == ["frictional_memory", "lugre", "lugre_joint", "maxwell_slip", "maxwell_slip_joint",
                         "simplified_613", "static_b4"], names
# LuGre is the truth of this log: a lag does not stand in for the bristles.
assert names.index("lugre_joint") < names.index("frictional_memory"), names
for k in ("lugre", "maxwell_slip"):
    jj = j[k]["joint"]
    assert jj["rms"] <= jj["rms_staged"] and not jj["at_bound"], jj
    assert jj["free_static"] >= 1 and jj["parameters"] > jj["free_static"], jj
assert v["best"] == names[0] and v["held_out"] is True
rms = [m["rms"] for m in v["models"]]
assert rms == sorted(rms), rms
for m in v["models"]:
    assert set(["name", "rms", "rms_moving", "aic", "bic", "speed_bins"]) <= set(m), m
st = [m for m in v["models"] if m["name"] == "static_b4"][0]
assert abs(st["rms"] - j["validation_rms"]) < 1e-12 and abs(st["rms"] - v["rms"]) < 1e-12
assert "rms_moving" in v and "speed_bins" in v
# The dynamic models hold on LuGre data: not degenerate, better than the static model.
assert not j["lugre"]["at_bound"] and j["lugre"]["drive"] == "position", j["lugre"]
assert 100 < j["lugre"]["sigma0"] < 400, j["lugre"]["sigma0"]
assert j["lugre"]["rms_lugre"] <= j["lugre"]["rms_static"]
assert j["maxwell_slip"]["rms"] <= j["maxwell_slip"]["rms_static"]
assert v["best"] in ("lugre", "maxwell_slip", "lugre_joint", "maxwell_slip_joint"), v["best"]
s = d["sampling"]
assert s["time_column"] == "t" and abs(s["median_dt"] - 0.001) < 1e-12 and s["max_jitter"] < 1e-9, s
PY
# Without --validate: a held-out tail split at the start of a motion run, fit % and RMS on both parts.
expect_exit 0 $TT identify friction --log $D/torque_j7.csv --inertia $J --json
/usr/bin/python3 - out.txt $D/torque_j7.csv <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))["joints"][0]
rows = sum(1 for l in open(sys.argv[2]) if not l.startswith("#")) - 1
v, e = j["validation"], j["estimation"]
assert v["source"] == "holdout" and v["held_out"] is True, v
sp = v["split"]
assert 0.125 <= sp["fraction"] <= 0.5 and sp["first_sample"] == e["samples"], sp
assert e["samples"] + v["samples"] == rows, (e["samples"], v["samples"], rows)
assert sp["validation_moving"]["positive"] >= 20 and sp["validation_moving"]["negative"] >= 20, sp
assert 0 < v["fit_percent"] <= 100 and 0 < e["fit_percent"] <= 100, (v["fit_percent"], e["fit_percent"])
st = [m for m in v["models"] if m["name"] == "static_b4"][0]
assert abs(st["rms"] - v["rms"]) < 1e-12 and abs(st["fit_percent"] - v["fit_percent"]) < 1e-12
assert "consistency" in j
PY
expect_exit 0 $TT identify friction --log $D/torque_j7.csv --inertia $J --holdout 0 --json
/usr/bin/python3 -c "
import json; j=json.load(open('out.txt'))['joints'][0]
assert 'validation' not in j and 'estimation' not in j and j['validation_rms'] is None, j.keys()"
expect_exit 0 $TT identify friction --log $D/torque_j7.csv --inertia $J
expect_grep "held-out" out.txt
expect_exit 2 $TT identify friction --log $D/torque_j7.csv --inertia $J --holdout 0.95
expect_exit 0 $TT identify friction --log lug.csv --inertia 0.01 --maxwell-slip --validate lugv.csv
expect_grep "Maxwell-slip (4 elements)" out.txt
expect_grep "models on lugv.csv" out.txt
expect_exit 2 $TT identify friction --log lug.csv --inertia 0.01 --maxwell-slip --gms-elements 0

# Jittered time stamps with differentiated qd/qdd: reported, and the derivatives use the stamps.
/usr/bin/python3 - $D/torque_j7.csv <<'PY'
import sys, random
random.seed(1)
lines = [l for l in open(sys.argv[1]) if not l.startswith('#')]
with open('jit.csv', 'w') as f:
    f.write('time,q,tau\n')
    for i, l in enumerate(lines[1:]):
        c = l.strip().split(',')
        f.write(f"{float(c[0]) + (random.uniform(-0.0004, 0.0004) if i else 0):.7f},{c[1]},{c[4]}\n")
PY
expect_exit 0 $TT identify friction --log jit.csv --inertia $J --min-speed 0.02 --json
/usr/bin/python3 -c "
import json; d=json.load(open('out.txt')); s=d['sampling']
assert s['time_column'] == 'time' and s['derivatives_from_stamps'] is True, s
assert 0.0006 < s['max_jitter'] < 0.0008 + 1e-6, s"

# Cross-log consistency: the validation log fitted too; a consistent spring is not flagged.
expect_exit 0 $TT identify friction --log $D/torque_j7.csv --inertia $J --validate $D/spline_j7.csv --json
/usr/bin/python3 -c "
import json; c=json.load(open('out.txt'))['joints'][0]['consistency']
assert set(c['parameters']) >= {'eta+', 'eta-', 'tau_c+'} and 'z' in c['parameters']['eta+'], c
assert c['position_term_suspect'] is False, c['reason']"

# A time column that does not increase is no reason to refuse when qd and qdd are logged (a note);
# it is when the dynamic models need it (exit 3 naming the line).
/usr/bin/python3 - $D/torque_j7.csv <<'PY'
import sys
lines = [l for l in open(sys.argv[1]) if not l.startswith('#')]
with open('backwards.csv', 'w') as f:
    f.write(lines[0])
    for i, l in enumerate(lines[1:]):
        c = l.split(',')
        if i == 100: c[0] = '0'
        f.write(','.join(c))
PY
expect_exit 0 $TT identify friction --log backwards.csv --inertia $J
expect_grep "does not increase" err.txt
expect_exit 3 $TT identify friction --log backwards.csv --inertia $J --lugre
expect_grep "backwards.csv" err.txt

# --time-unit (issue 15): the time column in ns. Without the unit the median step (4e6 "s") is
# implausible and refused where the time is used (here: qd and qdd are differentiated), exit 3
# with the hint; with --time-unit ns the sampling is reported in seconds and the fit runs.
/usr/bin/python3 - $D/spline_j7.csv <<'PY'
import sys
lines = [l for l in open(sys.argv[1]) if not l.startswith('#')]
head = lines[0].strip().split(',')
keep = [i for i, h in enumerate(head) if h in ('t', 'q', 'tau')]
with open('ns.csv', 'w') as f:
    f.write(','.join(head[i] for i in keep) + '\n')
    for l in lines[1:]:
        c = l.strip().split(',')
        c[head.index('t')] = repr(round(float(c[head.index('t')]) * 1e9))
        f.write(','.join(c[i] for i in keep) + '\n')
PY
expect_exit 3 $TT identify friction --log ns.csv --inertia $J
expect_grep "implausible sample time" err.txt
expect_grep "time-unit" err.txt
expect_exit 0 $TT identify friction --log ns.csv --inertia $J --time-unit ns --json
/usr/bin/python3 -c "
import json; s=json.load(open('out.txt'))['sampling']
assert abs(s['median_dt'] - 0.004) < 1e-9, s"
expect_exit 2 $TT identify friction --log ns.csv --inertia $J --time-unit min
expect_exit 2 $TT identify friction --log ns.csv --inertia $J --sample-time 4000
# The time stamps against the logged velocity (sampling.velocity_scale = dq/dt over qd, least
# squares): 1 on a consistent log; a log stamped in ms but read as seconds gives 1e-3, a warning
# for the static fit (it reads no time) and a refusal (exit 3) for the dynamic models that step on
# the stamps; --time-unit ms mends it.
expect_exit 0 $TT identify friction --log $D/spline_j7.csv --inertia $J --json
/usr/bin/python3 -c "
import json; k=json.load(open('out.txt'))['sampling']['velocity_scale']
assert len(k) == 1 and abs(k[0] - 1) < 0.01, k"
if grep -q "disagrees with the time stamps" err.txt; then echo "FAIL: consistent log warned"; cat err.txt; exit 1; fi
/usr/bin/python3 - $D/spline_j7.csv <<'PY'
import sys
lines = [l for l in open(sys.argv[1]) if not l.startswith('#')]
head = lines[0].strip().split(',')
it = head.index('t')
with open('ms.csv', 'w') as f:
    f.write(lines[0])
    for l in lines[1:]:
        c = l.strip().split(',')
        c[it] = repr(float(c[it]) * 1e3)
        f.write(','.join(c) + '\n')
PY
expect_exit 0 $TT identify friction --log ms.csv --inertia $J --json
expect_grep "disagrees with the time stamps" err.txt
/usr/bin/python3 -c "
import json; k=json.load(open('out.txt'))['sampling']['velocity_scale']
assert abs(k[0] - 1e-3) < 1e-5, k"
expect_exit 3 $TT identify friction --log ms.csv --inertia $J --memory
expect_grep "the dynamic models step on these stamps" err.txt
expect_exit 0 $TT identify friction --log ms.csv --inertia $J --time-unit ms --json
/usr/bin/python3 -c "
import json; s=json.load(open('out.txt'))['sampling']
assert abs(s['velocity_scale'][0] - 1) < 0.01 and abs(s['median_dt'] - 0.004) < 1e-9, s"

# --position-model (issue 15): a planted rigid-body-model error 0.04 sin q + 0.02 cos q added to the
# logged torque is recovered by `gravity` on every model, scored as <model>+gravity on the held-out
# part, helps there, and is flagged loudly (a warning, the JSON note). Off by default: no key.
/usr/bin/python3 - $D/torque_j7.csv <<'PY'
import math, sys
lines = [l for l in open(sys.argv[1]) if not l.startswith('#')]
head = lines[0].strip().split(',')
iq, it = head.index('q'), head.index('tau')
with open('gravity_err.csv', 'w') as f:
    f.write(lines[0])
    for l in lines[1:]:
        c = l.strip().split(',')
        q = float(c[iq])
        c[it] = repr(float(c[it]) + 0.04 * math.sin(q) + 0.02 * math.cos(q))
        f.write(','.join(c) + '\n')
PY
expect_exit 0 $TT identify friction --log gravity_err.csv --inertia $J --json
/usr/bin/python3 -c "import json; j=json.load(open('out.txt'))['joints'][0]; assert 'position_model' not in j, j.keys()"
expect_exit 0 $TT identify friction --log gravity_err.csv --inertia $J --position-model gravity --json
expect_grep "RIGID-BODY" err.txt
/usr/bin/python3 - out.txt <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))['joints'][0]
pm = j['position_model']
assert pm['model'] == 'gravity' and pm['units'] == 'N m' and 'RIGID-BODY' in pm['note'], pm
fit = {f['name']: f for f in pm['fits']}
assert 'static_b4+gravity' in fit, list(fit)
f = fit['static_b4+gravity']
for k, v in (('a1', 0.04), ('b1', 0.02)):
    got, sd = f['coefficients'][k], f['std'][k]
    assert abs(got - v) <= max(5 * sd, 0.1 * abs(v)), (k, got, v, sd)
assert f['helps_validation'] is True, f
names = [m['name'] for m in j['validation']['models']]
assert 'static_b4+gravity' in names and 'static_b4' in names, names
print('planted a1 0.04 b1 0.02 ->', f['coefficients'], 'held out', f['validation_rms'], 'without', f['validation_rms_without'])
PY
# With --memory the frictional-memory model gets the term too (frictional_memory+gravity), scored
# beside the rest; the runtime choice never takes a model with the term (it is not friction).
expect_exit 0 $TT identify friction --log gravity_err.csv --inertia $J --memory --position-model gravity --json
/usr/bin/python3 - out.txt <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))['joints'][0]
fit = {f['name']: f for f in j['position_model']['fits']}
assert 'frictional_memory+gravity' in fit, list(fit)
f = fit['frictional_memory+gravity']
assert f['base'] == 'frictional_memory' and f['parameters'] == j['frictional_memory']['parameters'] + 2, f
names = [m['name'] for m in j['validation']['models']]
assert 'frictional_memory+gravity' in names and 'frictional_memory' in names, names
assert '+' not in j['feed_forward']['runtime_model'], j['feed_forward']
# The model fitted with the term is reported with it: its static part and lag.
mm = f['model']
assert mm['time_constant'] > 0 and mm['positive']['tau_c'] > 0 and mm['negative']['tau_c'] < 0, mm
print('frictional_memory+gravity', f['coefficients'], 'held out', f['validation_rms'], 'without', f['validation_rms_without'])
PY
expect_exit 0 $TT identify friction --log gravity_err.csv --inertia $J --position-model fourier:2 --json
/usr/bin/python3 -c "
import json; f=json.load(open('out.txt'))['joints'][0]['position_model']['fits'][0]
assert set(f['coefficients']) == {'a1', 'b1', 'a2', 'b2'}, f['coefficients']"
# Every fit reports where it was fitted and what the term amounts to there (q_fitted, term_range),
# and whether its coefficients cancel (far larger than the term: a collinear basis over a short
# range, ident_test_friction_position). Over this log's 8 rad the Fourier basis is well
# conditioned: not flagged, no warning. poly:3 (Legendre over the log's range, which the JSON
# gives): coefficients the size of the term.
/usr/bin/python3 - out.txt <<'PY'
import json, sys
f = json.load(open(sys.argv[1]))['joints'][0]['position_model']['fits'][0]
lo, hi = f['term_range']
assert f['q_fitted'][1] - f['q_fitted'][0] > 6, f
assert f['coefficients_cancel'] is False and max(map(abs, f['coefficients'].values())) <= 10 * max(abs(lo), abs(hi)), f
assert abs(hi - 0.0447) < 0.005 and abs(lo + 0.0447) < 0.005, f  # |0.04 sin q + 0.02 cos q| <= 0.0447
PY
if grep -q "cancel to a term within" err.txt; then echo "FAIL: fourier:2 flagged as cancelling over 8 rad"; cat err.txt; exit 1; fi
expect_exit 0 $TT identify friction --log gravity_err.csv --inertia $J --position-model poly:3 --json
/usr/bin/python3 - out.txt <<'PY'
import json, sys
pm = json.load(open(sys.argv[1]))['joints'][0]['position_model']
assert pm['model'] == 'poly3' and 'Legendre' in pm['basis'], pm
f = pm['fits'][0]
assert f['name'] == 'static_b4+poly3' and set(f['coefficients']) == {'c2', 'c3'}, f
assert f['coefficients_cancel'] is False, f
assert f['q_range'] == f['q_fitted'] or f['q_range'][0] <= f['q_fitted'][0] <= f['q_fitted'][1] <= f['q_range'][1], f
lo, hi = f['term_range']
assert max(map(abs, f['coefficients'].values())) <= 2 * max(abs(lo), abs(hi)), f
print('poly3', f['coefficients'], 'term range', f['term_range'], 'over q', f['q_range'])
PY
if grep -q "cancel to a term within" err.txt; then echo "FAIL: poly:3 flagged as cancelling"; cat err.txt; exit 1; fi
expect_exit 2 $TT identify friction --log gravity_err.csv --inertia $J --position-model fourier:0
expect_grep "position-model" err.txt
expect_exit 2 $TT identify friction --log gravity_err.csv --inertia $J --position-model poly:1
expect_grep "poly:N" err.txt
expect_exit 2 $TT identify friction --log gravity_err.csv --inertia $J --position-model bogus
expect_grep "position-model" err.txt

# --memory (frictional memory, issue 15): a planted lag T_L = 30 ms. The logged velocity is replaced
# by u with first-order lag LP(u) = the original qd (u[k] = (qd[k] - a qd[k-1]) / (1 - a), a =
# exp(-dt / T_L)), so the friction of the log is exactly the static model driven by a lagged velocity.
/usr/bin/python3 - $D/spline_j7.csv <<'PY'
import math, sys
lines = [l for l in open(sys.argv[1]) if not l.startswith('#')]
head = lines[0].strip().split(',')
it, iqd = head.index('t'), head.index('qd')
rows = [l.strip().split(',') for l in lines[1:]]
a = math.exp(-0.004 / 0.03)
with open('memory.csv', 'w') as f:
    f.write(lines[0])
    prev = float(rows[0][iqd])
    for k, c in enumerate(rows):
        qd = float(c[iqd])
        u = qd if k == 0 else (qd - a * prev) / (1 - a)
        prev = qd
        c[iqd] = repr(u)
        f.write(','.join(c) + '\n')
PY
# The reference: the static model on the original log (same friction, same noise, no lag), held out.
expect_exit 0 $TT identify friction --log $D/spline_j7.csv --inertia $J --json
mv out.txt static.json
expect_exit 0 $TT identify friction --log memory.csv --inertia $J --memory --json
/usr/bin/python3 - out.txt static.json <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))['joints'][0]
ref = [x for x in json.load(open(sys.argv[2]))['joints'][0]['validation']['models'] if x['name'] == 'static_b4'][0]
m = j['frictional_memory']
assert abs(m['time_constant'] - 0.03) <= 0.0015, m
assert m['parameters'] == m['free_static'] + 1 and m['rms'] <= m['rms_staged'], m
v = j['validation']
assert v['best'] == 'frictional_memory', [(x['name'], x['rms']) for x in v['models']]
best, static = v['models'][0], [x for x in v['models'] if x['name'] == 'static_b4'][0]
# Held out (the dynamic states warmed up on the head of the log): within 25 % of what the static
# model achieves on the log without a lag, and at most half of the static model's RMS on this one.
assert best['rms'] < 1.25 * ref['rms'] and best['rms'] < 0.5 * static['rms'], (best['rms'], ref['rms'], static['rms'])
print('planted T_L 0.03 s ->', m['time_constant'], 's; held-out RMS', best['rms'], '(static here', static['rms'],
      '; static on the log without lag', ref['rms'], ')')
PY
expect_exit 0 $TT identify friction --log memory.csv --inertia $J --memory
expect_grep "frictional memory + static" out.txt
# What is validated is what runs: the tuning file carries the runtime model the validation chose
# (--feed-forward auto): here the memory model, with its own static part and its lag; the
# held-out RMS it states is that model's. check-config reads it back as the runtime feed-forward.
expect_exit 0 $TT identify friction --log memory.csv --inertia $J --memory --tuning $SRC/data/replay/tuning.json \
  -o mem_tun.json
expect_grep "feed-forward in mem_tun.json: frictional_memory" out.txt
/usr/bin/python3 - mem_tun.json <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))['friction']['joints'][0]
lag, sel = j['velocity_lag'], j['selection']
assert abs(lag['time_constant'] - 0.03) <= 0.0015 and lag['units'] == 's', lag
assert j['runtime_model'] == sel['runtime_model'] == 'frictional_memory' and sel['held_out'], sel
assert sel['best_runs_at_runtime'], sel
assert j['validation_rms'] == sel['rms'] < 0.5 * sel['static_b4_rms'], (j['validation_rms'], sel)
PY
expect_exit 0 $TT check-config mem_tun.json --json
/usr/bin/python3 -c "
import json; f=json.load(open('out.txt'))['friction_feed_forward'][0]
assert f['runtime_model'] == 'frictional_memory' and abs(f['velocity_lag'] - 0.03) <= 0.0015, f"
expect_exit 0 $TT check-config mem_tun.json
expect_grep "runtime feed-forward frictional_memory" out.txt
# --feed-forward static keeps the static model (and says so); memory without the fit is refused.
expect_exit 0 $TT identify friction --log memory.csv --inertia $J --memory --feed-forward static -o mem_static.json
/usr/bin/python3 -c "
import json; j=json.load(open('mem_static.json'))['friction']['joints'][0]
assert 'velocity_lag' not in j and j['runtime_model'] == j['selection']['runtime_model'] == 'static_b4', j['selection']
assert j['selection']['best'] == 'frictional_memory' and not j['selection']['best_runs_at_runtime'], j['selection']"
expect_exit 0 $TT identify friction --log memory.csv --inertia $J --memory --feed-forward simplified -o mem_simple.json
/usr/bin/python3 -c "
import json; j=json.load(open('mem_simple.json'))['friction']['joints'][0]
assert 'velocity_lag' not in j and j['runtime_model'] == 'simplified_613', j['selection']"
expect_exit 2 $TT identify friction --log memory.csv --inertia $J --feed-forward memory -o mem_refused.json
expect_grep "feed-forward memory needs" err.txt
test ! -e mem_refused.json || { echo "FAIL: a refused run left an output file"; exit 1; }
expect_exit 2 $TT identify friction --log memory.csv --inertia $J --memory --feed-forward lugre -o mem_refused.json
expect_grep "feed-forward lugre needs" err.txt
expect_exit 2 $TT identify friction --log memory.csv --inertia $J --memory --feed-forward bogus -o mem_refused.json
test ! -e mem_refused.json || { echo "FAIL: a refused run left an output file"; exit 1; }
# --dynamic fits it too; without --memory/--dynamic there is no such key.
expect_exit 0 $TT identify friction --log $D/torque_j7.csv --inertia $J --dynamic --json
/usr/bin/python3 -c "
import json; j=json.load(open('out.txt'))['joints'][0]
assert 'frictional_memory' in j and 'frictional_memory' in [m['name'] for m in j['validation']['models']], j.keys()"
expect_exit 0 $TT identify friction --log $D/torque_j7.csv --inertia $J --json
/usr/bin/python3 -c "import json; j=json.load(open('out.txt'))['joints'][0]; assert 'frictional_memory' not in j"

# CLI test of the validation of `identify actuator` (issue 15): rejection of models the data do
# not support (exit 1 when every model is rejected), residual analysis in the JSON.
# Sourced by run_one.sh: $TT is the binary, $SRC the source dir; runs in a temporary directory.

# --- a sine-only excitation: the FIR and the second-order model are rejected, first order kept
/usr/bin/python3 - <<'PY'
import math, random
random.seed(1)
T = 0.004
with open("sine.csv", "w") as f:
    f.write("time,tau_fw,tau\n")
    y1 = 0.0
    for k in range(4000):
        u = math.sin(2 * math.pi * 3 * k * T)
        f.write(f"{k*T:.6f},{u:.9f},{y1 + 0.01 * random.gauss(0, 1):.9f}\n")
        y1 = 0.7 * y1 + 0.3 * u  # a first-order filter with a one-sample lag
with open("unrelated.csv", "w") as f:
    f.write("time,tau_fw,tau\n")
    for k in range(3000):
        f.write(f"{k*T:.6f},{random.gauss(0, 1):.9f},{5 + random.gauss(0, 1):.9f}\n")
PY
expect_exit 0 "$TT" identify actuator --log sine.csv --input-col tau_fw --output-col tau --delay 0 --json
cp out.txt sine.json
/usr/bin/python3 - <<'PY'
import json
j = json.load(open("sine.json"))["joints"][0]
assert j["excitation"]["pe_order"] == 2, j["excitation"]
assert j["fir"]["accepted"] is False and "persistently exciting of order 2" in j["fir"]["reason"], j["fir"]
assert j["second_order"]["accepted"] is False
assert j["first_order"]["accepted"] is True and j["first_order"]["reason"] is None
assert j["any_accepted"] is True
PY
expect_grep 'FIR model rejected' err.txt
# the rejected FIR is not written as a model: exit 1, no file
expect_exit 1 "$TT" identify actuator --log sine.csv --input-col tau_fw --output-col tau --delay 0 --model fir -o m.json
expect_grep 'rejected' err.txt
[ ! -e m.json ] || { echo "FAIL: a rejected model was written"; exit 1; }
expect_exit 0 "$TT" identify actuator --log sine.csv --input-col tau_fw --output-col tau --delay 0 --model first -o m.json
expect_grep '"first_order"' m.json

# --- an output unrelated to the input: every model fits worse than the mean -> exit 1, no files
expect_exit 1 "$TT" identify actuator --log unrelated.csv --input-col tau_fw --output-col tau --delay 1 --json \
  --curve c.csv
expect_grep 'every model was rejected' err.txt
expect_grep 'worse than the mean' err.txt
expect_grep '"accepted": false' out.txt
[ ! -e c.csv ] || { echo "FAIL: --curve written although every model was rejected"; exit 1; }

# --- a constant input stays exit 3 with a message saying so
awk -F, -v OFS=, 'NR>1{$2="0.5"}1' unrelated.csv > const.csv
expect_exit 3 "$TT" identify actuator --log const.csv --input-col tau_fw --output-col tau
expect_grep 'constant' err.txt
expect_grep 'nothing excites' err.txt
echo "actuator validation CLI: all checks passed"

# --- held-out validation: automatic split of the last 25 %, --holdout 0, --validate FILE
expect_exit 0 "$TT" synth actuator --filter f2 --seed 4 --duration 20 -o f2.csv
expect_exit 0 "$TT" synth actuator --filter f2 --seed 5 --duration 10 -o f2v.csv
expect_exit 0 "$TT" identify actuator --log f2.csv --input-col tau_fw --output-col tau --delay 1 --json
cp out.txt h.json
expect_exit 0 "$TT" identify actuator --log f2.csv --input-col tau_fw --output-col tau --delay 1 --json --holdout 0
cp out.txt h0.json
expect_exit 0 "$TT" identify actuator --log f2.csv --input-col tau_fw --output-col tau --delay 1 --json --validate f2v.csv
cp out.txt hv.json
/usr/bin/python3 - <<'PY'
import json
h = json.load(open("h.json"))["joints"][0]
assert h["validation"]["source"] == "holdout" and h["validation"]["holdout_fraction"] == 0.25
assert h["samples"] == 5001 and h["estimation_samples"] == 3751 and h["validation"]["samples"] == 1250
assert h["validation"]["first_sample"] == 3751
for m in ("fir", "first_order", "second_order"):
    assert "fit_percent" in h[m] and "validation_fit_percent" in h[m], m
assert h["second_order"]["validation_fit_percent"] > 95
h0 = json.load(open("h0.json"))["joints"][0]
assert h0["validation"]["source"] == "none" and h0["estimation_samples"] == 5001
assert "validation_fit_percent" not in h0["second_order"]
hv = json.load(open("hv.json"))["joints"][0]
assert hv["validation"]["source"] == "file" and hv["validation"]["file"] == "f2v.csv"
assert hv["validation"]["samples"] == 2501 and hv["estimation_samples"] == 5001
PY
expect_exit 2 "$TT" identify actuator --log f2.csv --input-col tau_fw --output-col tau --holdout 0.95
echo "actuator held-out validation CLI: all checks passed"

# --- --frd: CSV and MAT (by extension) with the accepted models as numerator/denominator
expect_exit 0 "$TT" identify actuator --log f2.csv --input-col tau_fw --output-col tau --delay 1 --frd f.csv
expect_exit 0 "$TT" identify actuator --log f2.csv --input-col tau_fw --output-col tau --delay 1 --frd f.mat
test -s f.mat
expect_grep '^omega_rad_s,real,imag,magnitude,phase_deg,coherence$' f.csv
expect_grep '^# model second_order: numerator = \[' f.csv
/usr/bin/python3 - <<'PY'
import csv, cmath, math
rows = [r for r in csv.reader(l for l in open("f.csv") if not l.startswith("#"))]
assert rows[0] == ["omega_rad_s", "real", "imag", "magnitude", "phase_deg", "coherence"]
for r in rows[1:]:
    w, re, im, mag, ph, coh = map(float, r)
    z = complex(re, im)
    assert abs(abs(z) - mag) <= 1e-12 * max(1, mag) and min(abs(d) for d in (math.degrees(cmath.phase(z)) - ph + s for s in (-360, 0, 360))) < 1e-9
    assert 0 <= coh <= 1
assert len(rows) == 1 + 129 and abs(float(rows[-1][0]) - math.pi / 0.004) < 1e-9  # header + bins 0..128
PY
# the MAT file starts with MATLAB 5's text header
head -c 10 f.mat | grep -q 'MATLAB 5.0'
echo "actuator --frd CLI: all checks passed"

# --- jittered time stamps in ms: refused with a hint, accepted with --resample; sampling in JSON
/usr/bin/python3 - <<'PY'
import random
random.seed(3)
y = 0.0
with open("jit.csv", "w") as f:
    f.write("time,tau_fw,tau\n")
    for k in range(3000):
        u = random.gauss(0, 1)
        f.write(f"{(k * 0.004 + random.uniform(-4e-4, 4e-4)) * 1000:.6f},{u:.9f},{y:.9f}\n")
        y = 0.8 * y + 0.2 * u
PY
expect_exit 3 "$TT" identify actuator --log jit.csv --input-col tau_fw --output-col tau --time-unit ms
expect_grep 'irregular sampling' err.txt
expect_grep '--resample T' err.txt
expect_exit 0 "$TT" identify actuator --log jit.csv --input-col tau_fw --output-col tau --time-unit ms --resample 0.004 --json
/usr/bin/python3 -c '
import json
j = json.load(open("out.txt"))
s = j["sampling"]
assert s["resampled"] is True and s["time_column_unit"] == "ms" and s["logged_rows"] == 3000, s
assert abs(s["median_step"] - 0.004) < 2e-4 and 4e-4 < s["max_step_deviation"] <= 8e-4 + 1e-9, s
assert j["sample_time"] == 0.004
assert "linear interpolation" in s["resample_method"]'
expect_exit 2 "$TT" identify actuator --log jit.csv --input-col tau_fw --output-col tau --time-unit min
echo "actuator sampling CLI: all checks passed"

# CLI integration test of `teletune identify actuator` and `teletune synth actuator`.
# Sourced by run_one.sh: $TT is the binary, $SRC the source dir; runs in a temporary directory.

# --- synth: seeded and reproducible
expect_exit 0 "$TT" synth actuator --filter f2 --seed 1 --duration 20 -o a.csv
expect_exit 0 "$TT" synth actuator --filter f2 --seed 1 --duration 20 -o b.csv
cmp a.csv b.csv
expect_grep '^time,tau_fw,tau$' a.csv
expect_exit 2 "$TT" synth actuator --filter f3 -o c.csv
expect_exit 2 "$TT" synth actuator --snr abc -o c.csv

# --- identification of F2 from the committed 60 s log: delay 1, poles within 1 %, JSON keys
expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.csv" --input-col tau_fw --output-col tau \
  --validate "$SRC/data/actuator/f2_joint1_validation.csv" --json --curve curve.csv --plot bode.svg
cp out.txt ident.json
grep -q '<svg' bode.svg || { echo "FAIL: bode.svg"; exit 1; }
# --hz: the same figure on a Hz axis, as PDF
expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.csv" --input tau_fw --output tau \
  --hz --plot bode.pdf
[ "$(head -c 5 bode.pdf)" = "%PDF-" ] || { echo "FAIL: bode.pdf is not a PDF"; exit 1; }
/usr/bin/python3 - <<'PY'
import json, math
j = json.load(open("ident.json"))["joints"][0]
assert j["delay_samples"] == 1, j["delay_samples"]
re, im = j["second_order"]["poles"][0]
err = math.hypot(re + 152.15, abs(im) - 41.357) / math.hypot(152.15, 41.357)
assert err < 0.01, err
for m in ("fir", "first_order", "second_order"):
    assert "fit_percent" in j[m] and "validation_fit_percent" in j[m], m
for k in ("taps", "dc_gain"):
    assert k in j["fir"]
for k in ("gain", "pole", "dc_gain", "bandwidth_3db"):
    assert k in j["first_order"]
for k in ("numerator", "denominator", "dc_gain", "bandwidth_3db"):
    assert k in j["second_order"]
assert abs(j["second_order"]["bandwidth_3db"] - 107.7) < 1.5
assert j["second_order"]["validation_fit_percent"] > 95
# residual analysis (resid): the right order is white and independent of the input
for m in ("fir", "first_order", "second_order"):
    ra = j[m]["residual_analysis"]
    for k in ("whiteness_pass", "independence_pass", "lags", "bound_99"):
        assert k in ra, (m, k)
    assert ra["lags"] == 25 and len(ra["autocorrelation"]) == 26 and len(ra["cross_correlation"]) == 51
assert j["second_order"]["residual_analysis"]["whiteness_pass"] is True
assert j["first_order"]["residual_analysis"]["whiteness_pass"] is False
PY
expect_grep '^w,freq_hz,mag,phase_deg,coherence,pxx,pyy,fir_mag' curve.csv
test -s bode.svg

# --- F1 log: first-order pole within 1 %
expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/f1_joint1.csv" --input-col tau_fw --output-col tau --json
/usr/bin/python3 -c '
import json, sys
j = json.load(open("out.txt"))["joints"][0]
assert j["delay_samples"] == 1
assert abs(j["first_order"]["pole"] + 72.9) / 72.9 < 0.01, j["first_order"]["pole"]
assert j["first_order"]["pole_magnitude"] == -j["first_order"]["pole"]'

# --- human summary and multi-joint expansion
expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/f2_7joints.csv" --joints 1..3 \
  --input-col 'tau_fw_{i}' --output-col 'tau_{i}' --curve multi.csv
expect_grep 'joint 3: tau_fw_3 -> tau_3' out.txt
expect_grep 'dead time     1 sample' out.txt
expect_grep '^joint,w,' multi.csv
expect_exit 2 "$TT" identify actuator --log "$SRC/data/actuator/f2_7joints.csv" --joints 1..3 --input-col tau_fw_1 --output-col tau_1

# --- tuning file section and standalone model file
printf '{"format": "teletune-tuning", "version": 1, "sample_time": 0.004}\n' > in.json
expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.csv" --input-col tau_fw --output-col tau \
  --tuning in.json -o out.json --model first
expect_grep '"actuator"' out.json
expect_grep '"first_order"' out.json
expect_exit 2 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.csv" --input-col tau_fw --output-col tau --tuning in.json
expect_exit 2 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.csv" --input-col tau_fw --output-col tau \
  --tuning in.json -o in.json
expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.csv" --input-col tau_fw --output-col tau -o model.json --model fir
expect_grep '"teletune-actuator-model"' model.json
expect_grep '"taps"' model.json
expect_exit 2 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.csv" --input-col tau_fw --output-col tau --model fourth -o m.json

# --- order selection by AIC (--model auto, the default): the planted order is selected and written,
# the candidate table (orders 1-3 at every dead time, FIR lengths) is in the JSON; --model forces one
for f in f1 f2; do
  expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/${f}_joint1.csv" --input-col tau_fw --output-col tau \
    --max-delay 3 --json -o auto_$f.json
  mv out.txt sel_$f.json
done
expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.csv" --input-col tau_fw --output-col tau \
  --max-delay 3 --model third -o third.json
/usr/bin/python3 - <<'PY'
import json
for f, order, key in (("f1", 1, "first_order"), ("f2", 2, "second_order")):
    j = json.load(open(f"sel_{f}.json"))["joints"][0]
    s = j["order_selection"]
    assert s["selected"]["order"] == order and s["selected"]["model"] == key, (f, s["selected"])
    assert s["selected"]["criterion"] == "aic" and s["selected"]["delay_samples"] == 1, s["selected"]
    assert s["used"] == {"model": key, "by": "auto"}, s["used"]
    cont = [c for c in s["candidates"] if c["family"] == "continuous"]
    assert sorted({(c["order"], c["delay_samples"]) for c in cont}) == [(m, d) for m in (1, 2, 3) for d in range(4)], cont
    assert min(c["aic"] for c in cont) == s["selected"]["aic"]
    assert any(c["family"] == "fir" for c in s["candidates"])
    assert j[key]["selected"] and j[key]["used"] and not j["fir"]["used"]
    assert j["delay_samples"] == j[key]["delay_samples"] == 1
    for m in ("first_order", "second_order", "third_order"):
        assert "residual_analysis" in j[m] and "uncertainty" in j[m] and "validation_fit_percent" in j[m], m
    assert len(j["third_order"]["denominator"]) == 4
    written = json.load(open(f"auto_{f}.json"))["actuator"]
    assert written["model"] == key, written["model"]
    assert written["joints"][0]["denominator"] == j[key]["denominator"]
    assert written["joints"][0]["log_dead_time_samples"] == 1
t = json.load(open("third.json"))["actuator"]
assert t["model"] == "third_order" and len(t["joints"][0]["denominator"]) == 4, t
PY
# a tuning file with a third-order actuator loads (check-config)
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --ks-margin 0.9 -q -o tt.json
expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.csv" --input-col tau_fw --output-col tau \
  --max-delay 3 --tuning tt.json -o t3.json --model 3
expect_exit 0 "$TT" check-config t3.json --json
expect_grep '"actuator": true' out.txt

# --- bad input: each a clear error, exit 3, naming file/line/column
head -300 a.csv > short_ok.csv
expect_exit 3 "$TT" identify actuator --log a.csv --input-col tau_fw --output-col torque
expect_grep "a.csv" err.txt
expect_grep "torque" err.txt
# non-numeric cell on data line 10 (3 comment lines + header: line 10 is data row 6)
awk -F, -v OFS=, 'NR==10{$2="abc"}1' short_ok.csv > nonnum.csv
expect_exit 3 "$TT" identify actuator --log nonnum.csv --input-col tau_fw --output-col tau
expect_grep 'nonnum.csv:10' err.txt
awk -F, -v OFS=, 'NR==12{$3="nan"}1' short_ok.csv > nan.csv
expect_exit 3 "$TT" identify actuator --log nan.csv --input-col tau_fw --output-col tau
expect_grep 'nan.csv:12' err.txt
awk -F, -v OFS=, 'NR==20{$1="0.001"}1' short_ok.csv > nonmono.csv
expect_exit 3 "$TT" identify actuator --log nonmono.csv --input-col tau_fw --output-col tau
expect_grep "nonmono.csv:20:1 (column 'time')" err.txt
expect_grep 'does not increase' err.txt
awk -F, -v OFS=, 'NR>=30 && NR>4 {$1=$1+0.002}1' short_ok.csv > irregular.csv
expect_exit 3 "$TT" identify actuator --log irregular.csv --input-col tau_fw --output-col tau
expect_grep "irregular.csv:30:1 (column 'time')" err.txt
expect_grep 'irregular sampling' err.txt
# --sample-time skips the time column (the irregular log is then accepted)
expect_exit 0 "$TT" identify actuator --log irregular.csv --input-col tau_fw --output-col tau --sample-time 0.004
head -104 a.csv > tooshort.csv
expect_exit 3 "$TT" identify actuator --log tooshort.csv --input-col tau_fw --output-col tau
expect_grep 'fewer than one Welch segment' err.txt
awk -F, -v OFS=, 'NR>4{$2="0.5"}1' short_ok.csv > const.csv
expect_exit 3 "$TT" identify actuator --log const.csv --input-col tau_fw --output-col tau
expect_grep "column 'tau_fw'" err.txt
expect_grep 'constant' err.txt
expect_exit 2 "$TT" identify actuator --log a.csv --input-col tau_fw --output-col tau --overlap 1.5
expect_exit 2 "$TT" identify actuator --log a.csv --input-col tau_fw --output-col tau --window kaiser

# --- low coherence: a warning on stderr, result still given
expect_exit 0 "$TT" synth actuator --seed 5 --duration 20 --snr 0 -o noisy.csv
expect_exit 0 "$TT" identify actuator --log noisy.csv --input-col tau_fw --output-col tau --delay 1
expect_grep 'warning: coherence below 0.5' err.txt
expect_grep 'second order' out.txt
# --- a long log (1e6 samples): progress of each step on stderr, same result for 1 and 2 threads,
# and SIGINT during a fit: exit 130 at once, no model file (nor its temporary file)
expect_exit 0 "$TT" synth actuator --seed 3 --duration 4000 --digits 7 -o long.csv
expect_exit 0 "$TT" identify actuator --log long.csv --input-col tau_fw --output-col tau --delay 1 \
  --spectrum-only --threads 1 --curve c1.csv
expect_exit 0 "$TT" identify actuator --log long.csv --input-col tau_fw --output-col tau --delay 1 \
  --spectrum-only --threads 2 --curve c2.csv
cmp <(grep -v '^#' c1.csv) <(grep -v '^#' c2.csv)
rm -f model.json
set +e
"$TT" identify actuator --log long.csv --input-col tau_fw --output-col tau --delay 1 -o model.json 2>int.err &
pid=$!
for _ in $(seq 1 1200); do grep -q 'first-order output-error fit' int.err && break; sleep 0.1; done
kill -INT $pid
wait $pid; rc=$?
set -e
grep -q 'first-order output-error fit' int.err || { echo "FAIL: no progress line on stderr"; cat int.err; exit 1; }
[ "$rc" = 130 ] || { echo "FAIL: identify actuator interrupted by SIGINT exited $rc"; cat int.err; exit 1; }
grep -q 'interrupted by signal 2' int.err
[ ! -e model.json ] || { echo "FAIL: model.json written after the interruption"; exit 1; }
if ls model.json.tmp-* >/dev/null 2>&1; then echo "FAIL: temporary file left after SIGINT"; exit 1; fi
rm -f long.csv
echo "identify actuator CLI: all checks passed"

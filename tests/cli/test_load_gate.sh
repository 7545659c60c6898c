# Loading is a gate, and sample times are reconciled (issue 13):
#  - a tuning file whose profile L is not absolutely stable from w = 0 at d + T is refused by
#    check-config (exit 4) AND by the runtime loader (examples/01_load_and_step, exit 4), with the
#    same message naming the profile and the check;
#  - a dead time identified in log samples at T_log is stored converted to controller samples at
#    the file's T (or refused), and check-config refuses an unconverted section at another T.
EX="$(dirname "$TT")/example_01_load_and_step"
[ -x "$EX" ] || { echo "FAIL: $EX not built (target example_01_load_and_step)"; exit 1; }

# --- A. the load gate ----------------------------------------------------------------------------
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --ks-margin 0.5 --bm-max 4 --ms-min 1 --km 4 \
  --global-evals 2000 -q -o t.json
expect_exit 0 "$TT" smc-gains --tuning t.json -o good.json --m-hat 1.2 --b-hat 2.6 -q
expect_exit 0 "$TT" check-config good.json
expect_exit 0 "$EX" good.json
expect_grep 'master law saturation' out.txt
expect_grep 'profiles.H is not absolutely stable' err.txt   # H: reported on stderr, not refused
# the modified file: profile L made stiff (ks = 1e6), everything else unchanged
/usr/bin/python3 -c '
import json
d = json.load(open("good.json"))
d["profiles"]["L"]["ks"] = 1e6
json.dump(d, open("bad.json", "w"), indent=2)'
expect_exit 4 "$TT" check-config bad.json
expect_grep 'profile L        NOT absolutely stable from w = 0' out.txt
expect_grep 'bad.json: profiles.L is not absolutely stable from w = 0 at d + T = 0.104 s (early crossing: ks = 1e6 > bound ' err.txt
grep -o 'bad.json: profiles.L .*refused' err.txt > reason_check_config.txt
expect_exit 4 "$EX" bad.json
expect_grep 'error: bad.json: profiles.L is not absolutely stable' err.txt
grep -o 'bad.json: profiles.L .*refused' err.txt > reason_example.txt
cmp reason_check_config.txt reason_example.txt || { echo "FAIL: different reasons"; cat reason_*.txt; exit 1; }
grep -q 'N/m of (4.19)); refused' reason_example.txt
if grep -q '^t = ' out.txt; then echo "FAIL: the example stepped the controllers of a refused file"; exit 1; fi
# the JSON report carries the same verdict
expect_exit 4 "$TT" check-config bad.json --json
/usr/bin/python3 -c '
import json
j = json.load(open("out.txt"))
assert j["L"]["absolutely_stable_from_zero"] is False and j["L"]["early_crossing"] is True, j["L"]
assert j["L"]["reason"].startswith("early crossing: ks = 1e6 > bound"), j["L"]["reason"]
assert j["verdict"] == open("reason_example.txt").read().strip(), j["verdict"]
assert 1e6 > j["L"]["ks_bound"]'
# simulate loads through the same gate
expect_exit 4 "$TT" simulate "$SRC/data/scenarios/free_motion.json" --tuning bad.json
expect_grep 'profiles.L is not absolutely stable' err.txt
# ... and --unchecked studies the refused design, saying so (free motion: no contact, any verdict)
set +e
"$TT" simulate "$SRC/data/scenarios/free_motion.json" --tuning bad.json --unchecked --duration-scale 0.1 --json \
  > out.txt 2> err.txt
rc=$?
set -e
[ "$rc" = 0 ] || [ "$rc" = 4 ] || { echo "FAIL: simulate --unchecked exit $rc"; cat err.txt; exit 1; }
expect_grep 'teletune simulate: warning: bad.json: profiles.L is not absolutely stable' err.txt
expect_grep 'loaded unchecked' err.txt
/usr/bin/python3 -c '
import json
j = json.load(open("out.txt"))
notes = j["runs"][0]["metrics"]["runtime_controllers"]
assert any("DeviceSmc" in n for n in notes), notes'
# replay goes through the same gate
expect_exit 4 "$TT" replay --log "$SRC/data/replay/teleop_log.csv" --tuning bad.json
expect_grep 'profiles.L is not absolutely stable' err.txt

# --- B. dead time: log samples at T_log -> controller samples at T -------------------------------
# 2 samples of dead time in a 2 ms log, identified into a 1 ms tuning file: 4 controller samples.
# (--max-delay 4: the planted dead times are 1 and 2 samples; the search over 0..10 is the subject
# of test_identify_actuator.sh, and under the sanitizers each searched dead time costs ~10 s.)
expect_exit 0 "$TT" synth actuator --filter f2 --seed 2 --duration 20 --sample-time 0.002 --delay 2 -o log2ms.csv
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --ks-margin 0.5 --global-evals 2000 --sample-time 0.001 -q -o t1ms.json
expect_exit 0 "$TT" identify actuator --log log2ms.csv --input-col tau_fw --output-col tau --max-delay 4 --tuning t1ms.json -o t1ms_act.json
expect_grep 'dead time     2 samples (0.004 s) = 4 controller samples at T = 0.001 s' out.txt
/usr/bin/python3 -c '
import json
d = json.load(open("t1ms_act.json"))
a = d["actuator"]
assert d["sample_time"] == 0.001 and a["log_sample_time"] == 0.002, (d["sample_time"], a)
j = a["joints"][0]
assert j["log_dead_time_samples"] == 2 and j["dead_time_samples"] == 4, j
assert abs(j["dead_time_s"] - 0.004) < 1e-15, j["dead_time_s"]
assert "delay_samples" not in j and "sample_time" not in a'
expect_exit 0 "$TT" check-config t1ms_act.json
# its readers use the controller-sample value: smc-gains' predictive delay
expect_exit 0 "$TT" smc-gains --tuning t1ms_act.json -o t1ms_smc.json --m-hat 1.2 --b-hat 2.6 \
  --slave-delay-from-actuator -q
/usr/bin/python3 -c '
import json
s = json.load(open("t1ms_smc.json"))["smc"]
assert s["slave"]["predictive"]["delay_samples"] == 4, s["slave"]
assert "predictive" not in s["master"]'
# an explicit predictive delay in log samples (2) is warned about: the section says 4 controller samples
expect_exit 0 "$TT" smc-gains --tuning t1ms_act.json -o t1ms_smc2.json --m-hat 1.2 --b-hat 2.6 --slave-delay-samples 2
expect_grep 'warning: slave: predictive delay 2 samples differs from the actuator section'"'"'s dead time 4 controller samples (0.004 s at T = 0.001 s)' err.txt
expect_exit 2 "$TT" smc-gains --tuning good.json -o x.json --m-hat 1.2 --delay-from-actuator
expect_grep 'has no "actuator" section' err.txt
# a 3 ms log with 1 sample of dead time into a 2 ms file is 1.5 controller samples: refused
expect_exit 0 "$TT" synth actuator --filter f2 --seed 3 --duration 20 --sample-time 0.003 --delay 1 -o log3ms.csv
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --ks-margin 0.5 --global-evals 2000 --sample-time 0.002 -q -o t2ms.json
expect_exit 3 "$TT" identify actuator --log log3ms.csv --input-col tau_fw --output-col tau --max-delay 4 --tuning t2ms.json -o never.json
expect_grep 'log3ms.csv: dead time 1 log sample at T_log = 0.003 s (0.003 s) is 1.5 controller samples at T = 0.002 s, not a whole number' err.txt
expect_grep 'refused: not written to never.json' err.txt
[ ! -e never.json ] || { echo "FAIL: never.json written"; exit 1; }
# FIR taps are per log sample: not at another controller sample time
expect_exit 3 "$TT" identify actuator --log log2ms.csv --input-col tau_fw --output-col tau --max-delay 4 --tuning t1ms.json -o never.json --model fir
expect_grep 'FIR taps are per log sample' err.txt
[ ! -e never.json ]
# the hand-edited file: the old section (2 samples at sample_time 2 ms, no conversion) in a 1 ms file
/usr/bin/python3 -c '
import json
d = json.load(open("t1ms_act.json"))
a = d["actuator"]
a["sample_time"] = a.pop("log_sample_time")
for j in a["joints"]:
    j["delay_samples"] = j.pop("log_dead_time_samples")
    del j["dead_time_samples"], j["dead_time_s"]
json.dump(d, open("handedit.json", "w"), indent=2)'
expect_exit 3 "$TT" check-config handedit.json
expect_grep 'handedit.json at /actuator/sample_time: sample time 0.002 s of the actuator log differs from the file'"'"'s sample_time 0.001 s' err.txt
expect_grep '2 log samples are 4 controller samples' err.txt
expect_exit 3 "$EX" handedit.json
# the old names at the file's own sample time are read, with a deprecation warning
/usr/bin/python3 -c '
import json
d = json.load(open("handedit.json"))
d["sample_time"] = 0.002
json.dump(d, open("old_same_clock.json", "w"), indent=2)'
expect_exit 0 "$TT" check-config old_same_clock.json
expect_grep 'warning: old_same_clock.json at /actuator/sample_time: deprecated key, read as "log_sample_time"' err.txt
expect_grep 'at /actuator/joints/0/delay_samples: deprecated key, read as "log_dead_time_samples"' err.txt
# What tune writes is what the loader accepts: the robust default holds at d + T (the gate's delay),
# for short delays (T/d = 40 %), the README problem and a long delay, at both loop rates.
for args in "--delay 0.01" "--delay 0.1" "--delay 0.1 --sample-time 0.001" "--delay 1"; do
  # shellcheck disable=SC2086
  expect_exit 0 "$TT" tune --kp 1 --kf 0.3 $args -q -o designed.json
  expect_exit 0 "$TT" check-config designed.json
  expect_grep 'profile L        absolutely stable from w = 0' out.txt
done
echo "load gate and dead-time reconciliation: all checks passed"

# CLI: tune, profiles, tuning file, check-config, --delays table.
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --bm-max 4 --ms-min 1 --objective envelope --json
expect_grep '"w2_objective": 14.0501396' out.txt
expect_grep '"w2_envelope": 14.0501396' out.txt
expect_grep '"absolutely_stable_from_zero": true' out.txt
expect_grep 'GN_ISRES' out.txt
expect_grep 'LN_COBYLA' out.txt
# actual-curve objective (reference 14.199087105316952)
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --objective actual --json
expect_grep '"w2": 14.19908' out.txt
# substitution method is reported and no better
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --method substitute --alpha 0.5 --json
expect_grep '"method": "substitute"' out.txt
# tuning file, then check-config (margin so that d + T keeps L stable)
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --ks-margin 0.9 --mm 2 --km 5 -o tuning.json -q
expect_grep '"format": "teletune-tuning"' tuning.json
expect_grep '"sha256"\|"command_line"' tuning.json
expect_grep '"mm": 2' tuning.json
expect_exit 0 "$TT" check-config tuning.json --json
expect_grep '"absolutely_stable_from_zero": true' out.txt
# the default (robust) design holds at d + T, the delay the loader checks: no warning, check-config 0
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 -o robust.json -q
! grep -q 'warning' out.txt || { echo "FAIL: the robust default warns:"; cat out.txt; exit 1; }
expect_grep 'd + T = 0.104 s (the delay the loader checks)' out.txt
expect_exit 0 "$TT" check-config robust.json
# the thesis's (4.23) optimum, at the (4.19) bound at d exactly: the sample time creates an early
# crossing, tune warns and check-config says so (exit 4)
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --objective envelope -o edge.json -q
expect_grep 'warning' out.txt
expect_exit 4 "$TT" check-config edge.json
expect_grep 'NOT absolutely stable' out.txt
# schema errors name the JSON path (exit 3)
sed 's/"bs": 9/"bs": -9/' tuning.json > bad.json
expect_exit 3 "$TT" check-config bad.json
expect_grep 'bad.json at /profiles/L/bs' err.txt
sed 's/"sample_time"/"sample_tim"/' tuning.json > bad2.json
expect_exit 3 "$TT" check-config bad2.json
expect_grep 'at /sample_tim: unknown key' err.txt
echo '{"format": "teletune-tuning", "version": 1' > trunc.json
expect_exit 3 "$TT" check-config trunc.json
expect_grep 'trunc.json:2:1: invalid JSON' err.txt
# default objective robust; long delays write a file that check-config's own analysis accepts at d
for d in 1 2 5; do
  expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay $d -o long$d.json -q --json
  expect_grep '"objective": "robust"' out.txt
  expect_grep '"stable_after_rounding_to_6_digits": true' out.txt
  expect_grep '"absolutely_stable_from_zero": true' out.txt
  [ -s long$d.json ]
done
# the thesis's objectives unchanged: exit 4 and no file at d = 1 s
expect_exit 4 "$TT" tune --kp 1 --kf 0.3 --delay 1 --objective envelope -o never1.json
[ ! -e never1.json ]
# fidelity target out of reach within the limits: loud warning, best H written (exit 0)
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --scale-max 10 -o capped.json
expect_grep 'WARNING' err.txt
expect_grep 'OUT OF REACH' err.txt
expect_grep '"target_met": false' capped.json
expect_grep '"scale": 10' capped.json
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --ks-max 1000 --json
expect_grep '"limited_by": "--ks-max"' out.txt
# --scale writes exactly that H
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --scale 12.5 --json
expect_grep '"scale": 12.5' out.txt
expect_grep '"scale_from_user": true' out.txt
# the fidelity target is met by default, with a sane factor
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --json
expect_grep '"kt_deviation_db": 1.0000\|"kt_deviation_db": 0.9999' out.txt
expect_exit 2 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --force-max 10
expect_grep 'penetration-max' err.txt
expect_exit 2 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --ks-max 1
expect_grep 'ks-max' err.txt
# extreme values: refused naming the option (exit 2), no hang
expect_exit 2 "$TT" tune --kp 1 --kf 0.3 --delay 1e-300
expect_grep 'delay' err.txt
expect_exit 2 "$TT" tune --kp 1e300 --kf 0.3 --delay 0.1
expect_grep 'kp' err.txt
expect_exit 2 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --bs-max 1e-300
expect_grep 'bs-max' err.txt
# bad values: exit 2
expect_exit 2 "$TT" tune --kp 1 --kf 0.3 --delay 0
expect_grep 'delay must be > 0' err.txt
expect_exit 2 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --ks-margin 2
expect_exit 2 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --objective best
# delay range table
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delays 0.05:0.5:4:log -o d.csv -q
[ "$(wc -l < d.csv)" -eq 5 ]
head -1 d.csv | grep -q '^delay,bm,bs,ks,ms,w2'
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delays 0.05:0.5:3 --format jsonl -q
[ "$(wc -l < out.txt)" -eq 3 ]
# the identification steps extend the file; check-config reads every section
expect_exit 0 "$TT" identify friction --log "$SRC/data/friction/torque_j7.csv" --inertia 0.01 \
    --elastic-log "$SRC/data/friction/sweep_j7.csv" --tuning tuning.json -o tf.json
# (--max-delay 3: the log's dead time is 1 sample; the full search is test_identify_actuator.sh's)
expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.csv" --input-col tau_fw --output-col tau \
    --max-delay 3 --tuning tf.json -o tfa.json
expect_exit 0 "$TT" check-config tfa.json --json
expect_grep '"actuator": true' out.txt
expect_grep '"friction": true' out.txt
expect_exit 2 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.csv" --input-col tau_fw --output-col tau \
    --tuning tfa.json -o tfa.json

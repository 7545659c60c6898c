# CLI: tune, profiles, tuning file, check-config, --delays table.
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --bm-max 4 --ms-min 1 --json
expect_grep '"w2": 14.0501396' out.txt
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
# at the bound exactly the sample time creates an early crossing: check-config says so (exit 4)
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 -o edge.json -q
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
# transparency target out of reach: exit 4, no file written
expect_exit 4 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --scale-max 10 -o never.json
expect_grep 'NO factor' out.txt
[ ! -e never.json ]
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
expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.csv" --input tau_fw --output tau \
    --tuning tf.json -o tfa.json
expect_exit 0 "$TT" check-config tfa.json --json
expect_grep '"actuator": true' out.txt
expect_grep '"friction": true' out.txt
expect_exit 2 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.csv" --input tau_fw --output tau \
    --tuning tfa.json -o tfa.json

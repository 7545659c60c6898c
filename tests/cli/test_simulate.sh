# teletune simulate: built-ins, scenario files, --tuning, outputs, verdict exit codes, errors.
expect_exit 0 "$TT" simulate --list
expect_grep "variable-impedance" out.txt
expect_grep "differentiators" out.txt

# a built-in, shortened, with every output
expect_exit 0 "$TT" simulate wall-contact --duration-scale 0.25 --json -o trace.csv --plot wall.png
expect_grep '"verdict": "stable"' out.txt
expect_grep '"bounces"' out.txt
expect_grep 'filtered_force_sensor/xm' trace.csv
test -s wall.png || { echo "FAIL: no plot"; exit 1; }

# every built-in runs short (a shortened run may end mid-transient: verdict either way)
for s in chattering ismc smpc variable-impedance predictive-smc arm-2dof differentiators; do
  set +e; "$TT" simulate "$s" --duration-scale 0.3 --substeps 4 >out.txt 2>err.txt; rc=$?; set -e
  [ "$rc" = 0 ] || [ "$rc" = 4 ] || { echo "FAIL: $s exit $rc"; cat err.txt; exit 1; }
  expect_grep "^verdict: " out.txt
done
# full length: the verdicts are stable and the claims hold
expect_exit 0 "$TT" simulate chattering
expect_grep "claim reproduced: STA tracks best" out.txt
expect_exit 0 "$TT" simulate variable-impedance --json
expect_grep '"verdict": "stable"' out.txt

# scenario files; the trace has the documented columns
expect_exit 0 "$TT" simulate "$SRC/data/scenarios/free_motion.json" -o fm.csv --plot fm.svg
head -1 fm.csv | grep -q "^t,xm,vm,xs,vs,xm_d,fh,fe,fm,fs,v_m,sigma_m,sigma_s,x_ideal,E_h,E_e,E_net,E_obs,trend,profile" \
  || { echo "FAIL: trace header"; head -1 fm.csv; exit 1; }
test -s fm.svg || { echo "FAIL: no svg"; exit 1; }
expect_exit 0 "$TT" simulate "$SRC/data/scenarios/master_step_sta.json" --json
expect_grep '"ideal_rms_master"' out.txt

# --tuning replaces the controllers' design; --dump-scenario shows the result
expect_exit 0 "$TT" simulate "$SRC/data/scenarios/two_state.json" --tuning "$SRC/tests/sim/data/tuning_example.json" \
  --dump-scenario resolved.json --duration-scale 0.5
expect_grep '"ks": 400' resolved.json
expect_exit 2 "$TT" simulate wall-contact --tuning "$SRC/tests/sim/data/tuning_example.json"

# an unstable scenario exits 4: delayed force feedback with a stiff slave and no damping
python3 - "$SRC/data/scenarios/delay_contact.json" > unstable.json <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["channel"]["delay"] = 0.5
d["channel"]["kf"] = 1.0
d["slave"]["controller"]["impedance"] = {"m": 1, "b": 1, "k": 2000}
d["duration"] = 20
print(json.dumps(d))
PY
expect_exit 4 "$TT" simulate unstable.json --json
expect_grep '"verdict": "unstable"' out.txt

# bad input: unknown key (exit 3, JSON path), unknown name (exit 2), output over the input refused
echo '{"duration": 5, "chanel": {}}' > bad.json
expect_exit 3 "$TT" simulate bad.json
expect_grep "chanel" err.txt
python3 -c "import json,sys; d=json.load(open(sys.argv[1])); d['master']['controller']['k1']=-1; print(json.dumps(d))" \
  "$SRC/data/scenarios/free_motion.json" > badgain.json
expect_exit 3 "$TT" simulate badgain.json
expect_grep "k1" err.txt
expect_exit 2 "$TT" simulate no-such-scenario
expect_exit 2 "$TT" simulate "$SRC/data/scenarios/free_motion.json" --duration-scale 2
cp "$SRC/data/scenarios/free_motion.json" in.json
expect_exit 2 "$TT" simulate in.json -o in.json
cmp -s in.json "$SRC/data/scenarios/free_motion.json" || { echo "FAIL: input overwritten"; exit 1; }

# --profile switching: the two-state adaptation between the tuning file's H and L; it needs --tuning.
# The tuning is designed for the scenario's delay (0.1 s) and loop (1 kHz), as the pipeline does:
# fixed L, switching and (in this short run) H are stable.
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --sample-time 0.001 --bm-max 4 --ms-min 1 --mm 1 --km 4 \
  --ks-margin 0.5 -o t01.json
expect_exit 0 "$TT" simulate "$SRC/data/scenarios/delay_contact.json" --tuning t01.json \
  --profile switching --dump-scenario sw.json --duration-scale 0.2
expect_grep '"mode": "two_state"' sw.json
expect_grep 'stable' out.txt
expect_exit 0 "$TT" simulate "$SRC/data/scenarios/delay_contact.json" --tuning "$SRC/tests/sim/data/tuning_example.json" \
  --profile H --dump-scenario h.json --duration-scale 0.1
expect_grep '"mode": "fixed"' h.json
expect_grep '"ks": 400' h.json
expect_exit 2 "$TT" simulate "$SRC/data/scenarios/delay_contact.json" --profile switching

# drifted is not unstable: a master without a return spring (km = 0) under a steady force drifts
# past the 10 m position bound at 0.25 m/s (exit 0, verdict "drifted"); a runaway faster than the
# drift speed is a divergence (exit 4)
cat > drift.json <<'JSON'
{"duration": 50, "sample_time": 0.002, "slave": null,
 "master": {"plant": {"m": 1, "b": 2},
            "controller": {"kind": "impedance", "estimate": {"m": 1, "b": 2}, "impedance": {"m": 1, "b": 2, "k": 0}}},
 "channel": {"kf": 0}, "operator": {"shape": "constant", "amplitude": 0.5}}
JSON
expect_exit 0 "$TT" simulate drift.json --json
expect_grep '"verdict": "drifted"' out.txt
expect_grep 'km = 0 leaves the master without a return spring' out.txt
python3 -c "import json; d=json.load(open('drift.json')); d['verdict']={'drift_velocity': 0.1}; json.dump(d, open('runaway.json','w'))"
expect_exit 4 "$TT" simulate runaway.json
expect_grep "diverged" out.txt

# a sample-rate limit cycle is an oscillation: the README's example contact before the fix (4 ms loop,
# the slave's phi = 0.01 and K = 5.15 of the then pipeline, profile L) buzzes at 125 Hz (Nyquist)
python3 - "$SRC/data/scenarios/delay_contact.json" > buzz.json <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["sample_time"] = 0.004
d["duration"] = 10
d["slave"]["controller"].update({"K": 5.15, "phi": 0.01, "impedance": {"m": 1, "b": 8.46863, "k": 53.1308}})
print(json.dumps(d))
PY
expect_exit 4 "$TT" simulate buzz.json --json
expect_grep '"frequency_hz": 125' out.txt
expect_grep 'sustained oscillation at 125 Hz' out.txt
expect_exit 0 "$TT" simulate "$SRC/data/scenarios/delay_contact.json" --json --duration-scale 0.25
expect_grep '"oscillation": null' out.txt
# tune warns when km = 0 leaves the master without a return spring (the drift above), not with km > 0
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --bm-max 4 --ms-min 1 -o km0.json
expect_grep "km = 0 leaves the master without a return spring" err.txt
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --bm-max 4 --ms-min 1 --km 4 -o km4.json
! grep -q "return spring" err.txt || { echo "FAIL: km warning with km = 4"; exit 1; }

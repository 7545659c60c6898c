# teletune simulate on N-DOF arm scenarios (orocos-kdl dynamics): outputs, the thesis 5.5 claim
# (joint SMC rejects a 20 % model error that computed torque shows), verdict bound, bad files.
expect_exit 0 "$TT" simulate "$SRC/data/scenarios/arm7_smc.json" --json -o arm.csv --plot arm.png --duration-scale 0.5
expect_grep '"verdict": "stable"' out.txt
expect_grep '"joints": 7' out.txt
smc=$(grep -o '"max_error": [0-9.e-]*' out.txt | head -1 | awk '{print $2}')
head -1 arm.csv | grep -q "q7" || { echo "FAIL: trace has no q7"; head -1 arm.csv; exit 1; }
test -s arm.png || { echo "FAIL: no plot"; exit 1; }
expect_exit 0 "$TT" simulate "$SRC/data/scenarios/arm7_computed_torque.json" --json --duration-scale 0.5
ct=$(grep -o '"max_error": [0-9.e-]*' out.txt | head -1 | awk '{print $2}')
awk -v a="$smc" -v b="$ct" 'BEGIN { exit !(a * 5 < b) }' \
  || { echo "FAIL: joint SMC max error $smc not 5x below computed torque's $ct"; exit 1; }
# a tight verdict bound makes the run unstable (exit 4)
mkdir arms scen && cp "$SRC/data/arms/arm7.json" arms/
sed 's/"max_error": 0.05/"max_error": 1e-6/' "$SRC/data/scenarios/arm7_smc.json" > scen/tight.json
expect_exit 4 "$TT" simulate scen/tight.json --duration-scale 0.25
expect_grep "exceeds verdict.max_error" out.txt
# bad files: wrong vector length, unknown key, missing arm file (exit 3 with the JSON path)
sed 's/"amplitude": \[0.3, 0.2, 0.3, 0.2, 0.3, 0.2, 0.3\]/"amplitude": [0.3, 0.2]/' "$SRC/data/scenarios/arm7_smc.json" > scen/short.json
expect_exit 3 "$TT" simulate scen/short.json
expect_grep "/reference/amplitude" err.txt
expect_grep "expected 7 values" err.txt
sed 's/"substeps": 10,/"substeps": 10, "bogus": 1,/' "$SRC/data/scenarios/arm7_smc.json" > scen/bogus.json
expect_exit 3 "$TT" simulate scen/bogus.json
expect_grep "bogus" err.txt
sed 's#../arms/arm7.json#../arms/none.json#' "$SRC/data/scenarios/arm7_smc.json" > scen/noarm.json
expect_exit 3 "$TT" simulate scen/noarm.json
expect_grep "/arm" err.txt
expect_exit 2 "$TT" simulate "$SRC/data/scenarios/arm7_smc.json" --tuning "$SRC/data/replay/tuning.json"

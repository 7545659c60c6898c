# teletune pipeline: the README's main job on data/, its outputs, derived SMC inputs, failures.
# The example data, validation runs shortened.
expect_exit 0 "$TT" pipeline "$SRC/data" -o tuning.json --report rep --duration-scale 0.3 --json
expect_grep '"exit": 0' out.txt
expect_grep '"step": "identify-friction"' out.txt
expect_grep '"option": "disturbance"' out.txt
expect_grep 'teletune pipeline: \[1\] tune' err.txt
test -s tuning.json || { echo "FAIL: no tuning file"; exit 1; }
for sec in '"actuator"' '"friction"' '"smc"' '"profiles"'; do expect_grep "$sec" tuning.json; done
expect_grep '"history"' tuning.json
# the tuning file loads and passes its own checks, and the SMC section drives the simulation
expect_exit 0 "$TT" check-config tuning.json
expect_exit 0 "$TT" simulate "$SRC/data/scenarios/free_motion.json" --tuning tuning.json --dump-scenario dump.json \
  --duration-scale 0.1
expect_grep '"kind": "sta"' dump.json
# the report: one section per step, figures that exist, the derived inputs with their sources
test -s rep/report.md || { echo "FAIL: no report"; exit 1; }
for h in "tune the stable band" "Llewellyn curve" "identify the actuator" "identify the joint friction" \
         "sliding-mode gains" "closed-loop validation" "derived from the identification" "Result: validated"; do
  expect_grep "$h" rep/report.md
done
for f in $(grep -o '([a-zA-Z0-9_]*\.png)' rep/report.md | tr -d '()'); do
  test -s "rep/$f" || { echo "FAIL: report figure $f missing"; exit 1; }
done
test -s rep/steps/5_smc.json || { echo "FAIL: no intermediate tuning file"; exit 1; }
! ls rep.partial-* >/dev/null 2>&1 || { echo "FAIL: partial report folder left"; exit 1; }
# a second run replaces its own report folder
expect_exit 0 "$TT" pipeline "$SRC/data" -o tuning2.json --report rep --duration-scale 0.1 -q
cmp -s <(sed -n '/"profiles"/,/}/p' tuning.json) <(sed -n '/"profiles"/,/}/p' tuning2.json) \
  || { echo "FAIL: the pipeline is not deterministic"; exit 1; }

# a folder that is not a report is never replaced (exit 2)
mkdir mine && echo keep > mine/notes.txt
expect_exit 2 "$TT" pipeline "$SRC/data" -o t.json --report mine
expect_grep "not a pipeline report folder" err.txt
test -s mine/notes.txt || { echo "FAIL: user folder touched"; exit 1; }

# a folder without a manifest (exit 2) and bad manifests (exit 3 with the JSON path)
mkdir empty
expect_exit 2 "$TT" pipeline empty
expect_grep "pipeline.json" err.txt
mkdir d
cp -r "$SRC/data/actuator" "$SRC/data/friction" "$SRC/data/scenarios" d/
sed 's/"tune": {/"tune": {"bogus-key": 1, /' "$SRC/data/pipeline.json" > d/pipeline.json
expect_exit 3 "$TT" pipeline d -o t.json --report r1
expect_grep "step 'tune' failed" err.txt
expect_grep "/tune" err.txt
test ! -e t.json || { echo "FAIL: tuning written after a failure"; exit 1; }
sed 's/"kp": 1,/"kp": 1, "output": "x.json",/' "$SRC/data/pipeline.json" > d/pipeline.json
expect_exit 3 "$TT" pipeline d -o t.json --report r1
expect_grep "/tune/output" err.txt
expect_grep "set by the pipeline" err.txt
sed 's#"log": "actuator/f2_joint1.csv"#"log": "actuator/missing.csv"#' "$SRC/data/pipeline.json" > d/pipeline.json
expect_exit 3 "$TT" pipeline d -o t.json --report r1
expect_grep "/actuator/log" err.txt
expect_grep "missing.csv" err.txt
sed 's/"version": 1,/"version": 9,/' "$SRC/data/pipeline.json" > d/pipeline.json
expect_exit 3 "$TT" pipeline d -o t.json --report r1
expect_grep "/version" err.txt
test ! -e t.json || { echo "FAIL: tuning written after a failure"; exit 1; }
! ls r1.partial-* >/dev/null 2>&1 || { echo "FAIL: partial report folder left"; exit 1; }

# a validation that fails: STA on the slave in contact with the 6e5 N/m wall (gains from the
# derived perturbation rate) -> exit 4, report written, no tuning file
sed 's/"master-law": "super_twisting"/"slave-law": "super_twisting"/' "$SRC/data/pipeline.json" > d/pipeline.json
expect_exit 4 "$TT" pipeline d -o t.json --report r2
expect_grep "NOT validated" out.txt
expect_grep "Result: NOT validated (exit 4)" r2/report.md
test ! -e t.json || { echo "FAIL: tuning written for an unstable validation"; exit 1; }

# an input is never overwritten
expect_exit 2 "$TT" pipeline d -o d/pipeline.json --report r3

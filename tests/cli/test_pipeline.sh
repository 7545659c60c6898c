# teletune pipeline: the README's main job on data/, its outputs, derived SMC inputs, failures.
# The example data, validation runs shortened.
expect_exit 0 "$TT" pipeline "$SRC/data" -o tuning.json --report rep --duration-scale 0.3 --json
expect_grep '"exit": 0' out.txt
cp out.txt summary.json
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
# validation: every scenario as fixed L, fixed H and switching at the design delay, with the
# identified actuator and friction in the plant; H reported, not gated
for h in "delay_contact.json, fixed L, d = 0.1 s" "delay_contact.json, fixed H, d = 0.1 s" \
         "delay_contact.json, switching, d = 0.1 s" "free_motion.json, switching, d = 0.1 s" \
         "Run \*\*fixed H\*\* at d = 0.1 s" "Not gated" "slave actuator: identified second_order" \
         "dead time [0-9]* x 0.001 s" "slave friction: identified" "rotary through r = 0.1 m" \
         "N m / r = 0.1 m" "peak / settled - 1" "--delay 0.101 " \
         "slave: the tuning file.s smc.slave, built by the runtime factory (DeviceSmc" \
         "master: the tuning file.s smc.master, built by the runtime factory (DeviceSmc"; do
  expect_grep "$h" rep/report.md
done
! grep -q "N (m)" rep/report.md || { echo "FAIL: friction still divided by kg without units"; exit 1; }
! grep -Eq "[0-9]\.[0-9]*0000000000[0-9]|[0-9]\.[0-9]*9999999999[0-9]" rep/report.md \
  || { echo "FAIL: float noise in the report"; grep -E "0000000000|9999999999" rep/report.md; exit 1; }
# the validated contact (delay_contact, fixed L): no sustained oscillation, a smooth contact force
# (std of the sample-to-sample change <= 0.1 N over the contact); the scenario as validated is kept
python3 - summary.json rep <<'PY2'
import json, sys, glob
summary = json.load(open(sys.argv[1]))
steps = summary["steps"]
i = [k for k, s in enumerate(steps) if s["step"] == "simulate delay_contact_L"][0]
r = json.load(open(f"{sys.argv[2]}/steps/{i + 1}_simulate.out.json"))
m = r["runs"][0]["metrics"]
assert r["verdict"] == "stable", r["verdict_reason"]
assert m["oscillation"] is None, m["oscillation"]
assert m["settled_contact_force"] > 1.0, m["settled_contact_force"]
assert m["contact_force_step_std"] <= 0.1, m["contact_force_step_std"]
names = [s["step"] for s in steps]
for n in ["simulate delay_contact_L", "simulate delay_contact_H", "simulate delay_contact_switching",
          "simulate free_motion_L", "simulate free_motion_H", "simulate free_motion_switching"]:
    assert n in names, (n, names)
sc = json.load(open(glob.glob(f"{sys.argv[2]}/steps/*_delay_contact.scenario.json")[0]))
assert sc["channel"]["delay"] == 0.1 and sc["slave"]["friction"]["radius"] == 0.1, sc["slave"]
assert sc["slave"]["actuator"]["denominator"][0] == 1.0 and len(sc["slave"]["actuator"]["denominator"]) == 3
assert sc["master"].get("friction") is None
PY2
! ls rep.partial-* >/dev/null 2>&1 || { echo "FAIL: partial report folder left"; exit 1; }
# a second run replaces its own report folder
expect_exit 0 "$TT" pipeline "$SRC/data" -o tuning2.json --report rep --duration-scale 0.1 -q
cmp -s <(sed -n '/"profiles"/,/}/p' tuning.json) <(sed -n '/"profiles"/,/}/p' tuning2.json) \
  || { echo "FAIL: the pipeline is not deterministic"; exit 1; }

# --delay sets the network delay of every validation run (and the design): validated or refused at
# 0.5 s, never at the scenario files' 0.1 s
set +e; "$TT" pipeline "$SRC/data" --delay 0.5 -o t05.json --report rep05 --duration-scale 0.3 -q >out.txt 2>err.txt
rc=$?; set -e
[ "$rc" = 0 ] || [ "$rc" = 4 ] || { echo "FAIL: --delay 0.5 exit $rc"; cat err.txt; exit 1; }
for h in "fixed L, d = 0.5 s" "fixed H, d = 0.5 s" "switching, d = 0.5 s" "network delay d = 0.5 s"; do
  expect_grep "$h" rep05/report.md
done
! grep -q "d = 0.1 s" rep05/report.md || { echo "FAIL: a validation run at 0.1 s"; exit 1; }
if [ "$rc" = 4 ]; then expect_grep "Result: NOT validated (exit 4)" rep05/report.md; test ! -e t05.json; fi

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

# units and devices: a rotary friction log without the transmission radius, a linear one with a
# radius, a manifest without "device" (written before these keys): exit 3 naming the path, report
# written
python3 -c "import json,sys; d=json.load(open(sys.argv[1])); del d['friction']['radius']; json.dump(d, open('d/pipeline.json','w'))" "$SRC/data/pipeline.json"
expect_exit 3 "$TT" pipeline d -o t.json --report r4
expect_grep "d/pipeline.json" err.txt
expect_grep "/friction" err.txt
expect_grep "radius" err.txt
expect_grep "Result: NOT validated (exit 3)" r4/report.md
test ! -e t.json || { echo "FAIL: tuning written after a refusal"; exit 1; }
python3 -c "import json,sys; d=json.load(open(sys.argv[1])); d['friction']['kind']='linear'; json.dump(d, open('d/pipeline.json','w'))" "$SRC/data/pipeline.json"
expect_exit 3 "$TT" pipeline d -o t.json --report r4
expect_grep "/friction/radius" err.txt
expect_grep "inconsistent units" err.txt
python3 -c "import json,sys; d=json.load(open(sys.argv[1])); del d['actuator']['device']; json.dump(d, open('d/pipeline.json','w'))" "$SRC/data/pipeline.json"
expect_exit 3 "$TT" pipeline d -o t.json --report r4
expect_grep "/actuator" err.txt
expect_grep "missing \"device\"" err.txt
# a missing identification step: the plant lacks the friction, so the result is not "validated"
python3 -c "import json,sys; d=json.load(open(sys.argv[1])); del d['friction']; json.dump(d, open('d/pipeline.json','w'))" "$SRC/data/pipeline.json"
expect_exit 4 "$TT" pipeline d -o t.json --report r5 --duration-scale 0.1
expect_grep "friction (manifest section /friction) was not identified" r5/report.md
test ! -e t.json || { echo "FAIL: tuning written without the friction identified"; exit 1; }

# an input is never overwritten
expect_exit 2 "$TT" pipeline d -o d/pipeline.json --report r3

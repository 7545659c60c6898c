# SIGINT and SIGTERM end every command promptly (issue 18): each command is started on a long run,
# signalled mid-run, and must exit 130 (SIGINT) or 143 (SIGTERM) within the budget, say so on
# stderr, and leave no output, no temporary file (*.tmp-*) and no partial report (*.partial-*);
# an output that existed before the run is untouched. The promise is 100 ms (the watchdog's 25 ms
# grace plus the clean-up); the test allows LIMIT_MS for scheduling on a loaded CI machine and
# prints the measured latencies.
LIMIT_MS=${LIMIT_MS:-300}
summary=""

# interrupt NAME SIG READY cmd...: runs cmd in the background (stdout int.out, stderr int.err),
# waits until READY ("after:SECONDS", or "grep:PATTERN" on stderr, at most 60 s), checks that it is
# still running, sends SIG and measures the time until it has exited.
interrupt() {
  local name=$1 sig=$2 ready=$3
  shift 3
  rm -f int.out int.err
  "$@" >int.out 2>int.err &
  local pid=$!
  # Mid-run means past start-up: on a loaded machine loading the binary can take longer than the
  # wait below, and a signal before main() installs its handlers kills the process outright (which
  # the shell also reports as 128 + N). Wait until the handlers show in /proc (SigCgt bits 2, 15).
  local i cgt=0
  for i in $(seq 1 400); do
    cgt=$(awk '/^SigCgt:/ { print $2 }' "/proc/$pid/status" 2>/dev/null || echo 0)
    (( (16#${cgt:-0} & 0x4002) == 0x4002 )) && break
    sleep 0.025
  done
  case $ready in
    after:*) sleep "${ready#after:}" ;;
    grep:*)
      for i in $(seq 1 1200); do
        grep -q -- "${ready#grep:}" int.err && break
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.05
      done ;;
  esac
  if ! kill -0 "$pid" 2>/dev/null; then
    set +e; wait "$pid"; local early=$?; set -e
    echo "FAIL: $name ended (exit $early) before the signal: not a long run, pick a longer case"
    head -20 int.err; exit 1
  fi
  local t0=$EPOCHREALTIME
  kill "-$sig" "$pid"
  set +e; wait "$pid"; local rc=$?; set -e
  local t1=$EPOCHREALTIME
  local ms=$(( (${t1/./} - ${t0/./}) / 1000 ))
  local want=130 num=2
  if [ "$sig" = TERM ]; then want=143; num=15; fi
  summary+="$(printf '  %-34s SIG%-4s %4d ms\n' "$name" "$sig" "$ms")"$'\n'
  [ "$rc" = "$want" ] || { echo "FAIL: $name: SIG$sig gave exit $rc, expected $want"; head -20 int.err; exit 1; }
  [ "$ms" -lt "$LIMIT_MS" ] || { echo "FAIL: $name took $ms ms to end after SIG$sig (limit $LIMIT_MS ms)"; exit 1; }
  grep -q "interrupted by signal $num (SIG$sig)" int.err \
    || { echo "FAIL: $name: no interruption message"; head -20 int.err; exit 1; }
  local left
  left=$(find . -name '*.tmp-*' -o -name '*.partial-*')
  [ -z "$left" ] || { echo "FAIL: $name left temporary outputs: $left"; exit 1; }
}
# unchanged FILE: FILE still holds what keep/FILE holds (an output that existed before the run)
keep() { mkdir -p keep; cp -r "$1" "keep/$1"; }
unchanged() { diff -r "keep/$1" "$1" >/dev/null || { echo "FAIL: $1 was changed by an interrupted run"; exit 1; }; }
absent() { [ ! -e "$1" ] || { echo "FAIL: $1 written by an interrupted run"; exit 1; }; }

PFF="--bm 4 --ms 1 --bs 10 --kp 1 --kf 0.3 --delay 0.1"

# --- stability: the PF-F crossing search, which does not poll the flag (the watchdog ends it). With
# ks = 1e30 it walks every hump up to the resonance; once that search is bounded (issue 18) it ends
# fast, and the case below with a 2e6-point curve takes over.
set +e; timeout 1 "$TT" stability $PFF --ks 1e30 >/dev/null 2>&1; slow=$?; set -e
if [ "$slow" = 124 ]; then  # timed out: still slow
  interrupt "stability (crossing search)" TERM after:0.3 "$TT" stability $PFF --ks 1e30
else
  echo "note: stability --ks 1e30 is no longer slow; interrupting a 2e6-point curve instead"
fi
echo "previous" >curve.csv; keep curve.csv
interrupt "stability --curve (2e6 points)" INT after:0.3 \
  "$TT" stability --bm 4 --ms 1 --bs 10 --ks 1e9 --kp 1 --kf 0.3 --delay 100 --curve curve.csv
unchanged curve.csv

# --- sweep with -o, single-threaded and multi-threaded
"$TT" sweep $PFF --ks 20 --vary bs=1:10:4 -q -o sweep.csv; keep sweep.csv
interrupt "sweep -o (1 thread)" TERM after:0.3 \
  "$TT" sweep $PFF --ks 20 --vary bs=1:100:3000 --vary ks=1:100:3000 --threads 1 -q -o sweep.csv
unchanged sweep.csv
interrupt "sweep -o (2 threads)" INT after:0.3 \
  "$TT" sweep $PFF --ks 20 --vary bs=1:100:3000 --vary ks=1:100:3000 --threads 2 -q -o sweep.csv
unchanged sweep.csv

# --- tune: a global search far too long to finish
echo '{"previous": true}' >tune.json; keep tune.json
interrupt "tune" TERM after:0.3 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --global-evals 100000000 --global-evals-min 100000000 -q -o tune.json
unchanged tune.json

# --- identify actuator / friction on generated logs (long enough to be mid-run after 0.3 s)
"$TT" synth actuator --seed 3 --duration 2000 --digits 7 -o act.csv
interrupt "identify actuator" INT after:0.3 \
  "$TT" identify actuator --log act.csv --input-col tau_fw --output-col tau --delay 1 -o model.json --curve c.csv
absent model.json; absent c.csv
"$TT" synth friction --experiment sweep --seed 2 --duration 2000 --digits 7 -o fr.csv
# --dynamic: the static fit alone of these 5e5 rows ends in ~0.35 s (too close to 0.3 s); the
# dynamic models' fits take tens of seconds.
interrupt "identify friction" TERM after:0.3 \
  "$TT" identify friction --log fr.csv --inertia 0.01 --dynamic -o fmodel.json
absent fmodel.json

# --- simulate: a long run with a trace file
sed 's/"duration": [0-9.]*,/"duration": 4000,/' "$SRC/data/scenarios/delay_contact.json" >long.json
echo "previous" >trace.csv; keep trace.csv
interrupt "simulate" TERM after:0.3 "$TT" simulate long.json -o trace.csv
unchanged trace.csv

# --- replay of a long log (6e5 samples, written by awk: a simulation would take seconds; 2e5 samples
# replay in ~0.5 s since huge pages, too close to the signal at 0.3 s)
awk 'BEGIN { print "t,x_m,v_m,f_h,x_s,v_s,f_e,u_s"
  for (k = 0; k < 600000; k++) { t = k * 0.004; s = sin(0.2 * t); c = cos(0.2 * t)
    printf "%.3f,%.6g,%.6g,%.6g,%.6g,%.6g,0,0\n", t, 0.05 * s, 0.01 * c, 2 * s, 0.05 * s, 0.01 * c } }' >replay_log.csv
interrupt "replay" INT after:0.3 "$TT" replay --log replay_log.csv --tuning "$SRC/data/replay/tuning.json" -o replay.csv
absent replay.csv

# --- pipeline on a copy of data/ whose validation scenarios run for a long time: interrupted early (in
# its tune step) and in a validation step (in-process runs of other commands); the previous report
# folder and tuning file stay as they were
cp -r "$SRC/data" pdata
sed -i 's/"duration": [0-9.]*,/"duration": 4000,/' pdata/scenarios/delay_contact.json pdata/scenarios/free_motion.json
mkdir rep; echo "teletune pipeline report folder" >rep/.teletune-pipeline-report; echo old >rep/report.md
keep rep
echo '{"previous": true}' >ptuning.json; keep ptuning.json
interrupt "pipeline (tune step)" INT after:0.2 "$TT" pipeline pdata -o ptuning.json --report rep
unchanged rep; unchanged ptuning.json
interrupt "pipeline (validation step)" TERM "grep:closed-loop validation" \
  "$TT" pipeline pdata -o ptuning.json --report rep
unchanged rep; unchanged ptuning.json

printf 'signal latency (signal to exit, limit %s ms):\n%s' "$LIMIT_MS" "$summary"
echo "signals CLI: all checks passed"

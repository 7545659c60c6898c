# Property test (issue 18): seeded log-uniform parameters from 1e-300 to 1e300 (masses, dampings,
# stiffnesses, scalings kp kf; delays 1e-9 to 1e4 s) for every analysis command. Each call must end
# within 2 s, with a documented exit code (0 1 2 3 4), and never print NaN.
# PROPERTY_CALLS (default 40 per command) and PROPERTY_SEED (default 18) override the sample.
calls=${PROPERTY_CALLS:-40}
seed=${PROPERTY_SEED:-18}
# One line per call: bm ms bs ks kp kf delay; half the sets log-uniform over the whole range, half
# over moderate scales so that answers (not only refusals) are exercised.
awk -v n=$((calls * 5)) -v seed="$seed" 'BEGIN {
  srand(seed)
  for (i = 0; i < n; i++) {
    wide = (i % 2 == 0)
    line = ""
    for (k = 0; k < 6; k++) {
      lo = wide ? -300 : -8; hi = wide ? 300 : 8
      line = line sprintf("%.6e ", 10 ^ (lo + (hi - lo) * rand()))
    }
    line = line sprintf("%.6e", 10 ^ (-9 + 13 * rand()))
    print line
  }
}' > sets.txt
fails=0
# The 2 s bound is checked on CPU time (user + sys of the call): on a shared CI machine the wall
# time also counts the waits for a core. A call still running after PROPERTY_WALL_LIMIT s (default
# 10) of wall time is killed and fails.
wall_limit=${PROPERTY_WALL_LIMIT:-10}
worst_cpu=0
check() {  # check NAME cmd...: time, exit code, NaN
  local name=$1; shift
  local rc cpu bad=""
  TIMEFORMAT='%R %U %S'
  set +e; { time timeout -s KILL "$wall_limit" "$@" >out.txt 2>err.txt; } 2>time.txt; rc=$?; set -e
  cpu=$(awk '{ printf "%d", ($2 + $3) * 1000 }' time.txt)
  [ "$cpu" -gt "$worst_cpu" ] && worst_cpu=$cpu
  case $rc in 0|1|2|3|4) ;; *) bad="exit $rc";; esac
  [ "$cpu" -le 2000 ] || bad="$bad took ${cpu} ms of CPU"
  if grep -qiwE 'nan' out.txt err.txt; then bad="$bad prints NaN"; fi
  if [ -n "$bad" ]; then
    echo "FAIL ($name): $bad: $*"; head -5 out.txt err.txt; fails=$((fails + 1))
  fi
  return 0
}
i=0
while read -r bm ms bs ks kp kf d; do
  sys=(--bm "$bm" --ms "$ms" --bs "$bs" --ks "$ks" --kp "$kp" --kf "$kf" --delay "$d")
  case $((i % 5)) in
    0) check stability "$TT" stability "${sys[@]}" --json ;;
    1) check transparency "$TT" transparency "${sys[@]}" --json ;;
    2) check passivity "$TT" passivity "${sys[@]}" --json ;;
    3) check sweep "$TT" sweep "${sys[@]}" --vary "ks=$ks:$(awk -v k="$ks" 'BEGIN{printf "%.6e", k*100}'):3:log" -q --threads 1 ;;
    4) check tune "$TT" tune --kp "$kp" --kf "$kf" --delay "$d" --bm-max "$bm" --ms-min "$ms" --bs-max "$bs" --json -q ;;
  esac
  i=$((i + 1))
done < sets.txt
echo "property test: $i calls, $fails failures, worst CPU time ${worst_cpu} ms"
[ "$fails" -eq 0 ]

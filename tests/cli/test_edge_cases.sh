# Numerical edge cases of the network analysis: extremely stiff or nearly massless parameters,
# delays from 1e-6 s to 100 s, kp or kf at zero. `teletune stability` must give its documented
# result (exit 0 or 4 and a consistent band) and never NaN/inf in its JSON or curve.
# Sourced by run_one.sh: $TT is the binary, $SRC the source dir; runs in a temporary directory.

# check_json FILE CODE: every number finite (JSON has null for "none"), no NaN/Infinity literal,
# and the band consistent with the exit code (4 iff early crossing or empty band).
check_json() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import json, math, sys
text = open(sys.argv[1]).read()
code = int(sys.argv[2])
for bad in ("NaN", "nan", "Infinity", "inf"):
    assert ('"' + bad) not in text.replace('"info', '') and (': ' + bad) not in text, (bad, text)
j = json.loads(text)
def walk(o, p=""):
    if isinstance(o, dict):
        for k, v in o.items(): walk(v, p + "/" + k)
    elif isinstance(o, list):
        for i, v in enumerate(o): walk(v, p + "/" + str(i))
    elif isinstance(o, float):
        assert math.isfinite(o), (p, o)
walk(j)
if "band" in j:
    w1, w2, band = j["w1"], j["w2"], j["band"]
    assert w1 is not None and w1 >= 0, w1
    assert band in ("bounded", "unbounded", "empty"), band
    if band == "bounded": assert w2 is not None and w2 >= w1, (w1, w2)
    if band == "unbounded": assert w2 is None, w2
    negative = j["early_crossing"] or band == "empty"
    assert (code == 4) == negative, (code, j["early_crossing"], band)
PY
}

B="--mm 1 --km 0"
cases=(
  # nearly massless slave, extremely stiff slave, both, and everything extreme
  "--bm 4 --ms 1e-9 --bs 10 --ks 20 --kp 1 --kf 0.3 --delay 0.1"
  "--bm 4 --ms 1 --bs 10 --ks 1e12 --kp 1 --kf 0.3 --delay 0.1"
  "--bm 4 --ms 1e-9 --bs 10 --ks 1e12 --kp 1 --kf 0.3 --delay 0.1"
  "--bm 1e-9 --ms 1e-9 --bs 1e-9 --ks 1e12 --kp 1 --kf 0.3 --delay 0.1"
  "--bm 1e12 --ms 1e-9 --bs 1e12 --ks 1e12 --kp 1 --kf 0.3 --delay 100"
  "--bm 4 --ms 1e12 --bs 10 --ks 1e-9 --kp 1 --kf 0.3 --delay 0.1"
  "--bm 4 --ms 1e-9 --bs 10 --ks 1e12 --kp 1 --kf 0.3 --delay 1e-6"
  "--bm 4 --ms 1e-9 --bs 10 --ks 1e12 --kp 1 --kf 0.3 --delay 100"
  # delays from 1e-6 s to 100 s
  "--bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0.3 --delay 1e-6"
  "--bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0.3 --delay 1e-3"
  "--bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0.3 --delay 10"
  "--bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0.3 --delay 100"
  # zero or huge scalings, zero stiffness
  "--bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0 --delay 0.1"
  "--bm 4 --ms 1 --bs 10 --ks 20 --kp 0 --kf 0.3 --delay 0.1"
  "--bm 4 --ms 1 --bs 10 --ks 20 --kp 0 --kf 0 --delay 0.1"
  "--bm 4 --ms 1 --bs 10 --ks 0 --kp 1 --kf 0.3 --delay 0.1"
  "--bm 4 --ms 1 --bs 10 --ks 20 --kp 1e12 --kf 1e12 --delay 0.1"
  "--bm 4 --ms 1 --bs 10 --ks 20 --kp 1e-12 --kf 1e-12 --delay 100"
)
n=0
for c in "${cases[@]}"; do
  n=$((n + 1))
  set +e
  timeout 120 "$TT" stability $B $c --json --curve curve$n.csv >out.txt 2>err.txt
  rc=$?
  set -e
  if [ "$rc" != 0 ] && [ "$rc" != 4 ]; then
    echo "FAIL: stability $c exited $rc"; cat err.txt; exit 1
  fi
  check_json out.txt $rc || { echo "FAIL: stability $c"; cat out.txt; exit 1; }
  if grep -qi 'nan\|inf' curve$n.csv; then echo "FAIL: NaN/inf in the curve of $c"; grep -i 'nan\|inf' curve$n.csv | sed -n 1,5p; exit 1; fi
  # the human summary must not print nan either
  expect_exit $rc timeout 120 "$TT" stability $B $c
  if grep -qiw 'nan\|-nan' out.txt; then echo "FAIL: nan in the summary of $c"; cat out.txt; exit 1; fi
done

# documented results
# kf = 0 or kp = 0: no force/position coupling, unbounded band, ks_bound null, exit 0
for c in "--kp 1 --kf 0" "--kp 0 --kf 0.3" "--kp 0 --kf 0"; do
  expect_exit 0 "$TT" stability --bm 4 --ms 1 --bs 10 --ks 20 $c --delay 0.1 --json
  expect_grep '"band": "unbounded"' out.txt
  expect_grep '"w2": null' out.txt
  expect_grep '"ks_bound": null' out.txt
done
# ks_bound (4.19) is proportional to 1/d: d x ks_bound is the same from 1e-6 s to 100 s
for d in 1e-6 1e-3 0.1 10 100; do
  set +e; "$TT" stability --bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0.3 --delay $d --json >kb$d.json; set -e
done
/usr/bin/python3 - <<'PY'
import json
ref = None
for d in ("1e-6", "1e-3", "0.1", "10", "100"):
    j = json.load(open("kb%s.json" % d))
    v = float(d) * j["ks_bound"]
    ref = ref or v
    assert abs(v - ref) <= 1e-9 * ref, (d, v, ref)
PY
# a tiny delay: the band is bounded and w2 grows as the delay shrinks
expect_exit 0 "$TT" stability --bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0.3 --delay 1e-6 --json
expect_grep '"band": "bounded"' out.txt
# very stiff slave, ks far above ks_bound: early crossing (exit 4), the summary says so
expect_exit 4 "$TT" stability --bm 4 --ms 1 --bs 10 --ks 1e12 --kp 1 --kf 0.3 --delay 0.1
expect_grep 'ABOVE the bound' out.txt

# transparency and passivity on the same extremes: finite JSON, documented codes
for c in "--bm 4 --ms 1e-9 --bs 10 --ks 1e12 --kp 1 --kf 0.3 --delay 0.1" \
         "--bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0 --delay 0.1" \
         "--bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0.3 --delay 1e-6" \
         "--bm 4 --ms 1e-9 --bs 10 --ks 1e12 --kp 1 --kf 0.3 --delay 100"; do
  set +e; timeout 120 "$TT" transparency $B $c --json >out.txt 2>err.txt; rc=$?; set -e
  [ "$rc" = 0 ] || { echo "FAIL: transparency $c exited $rc"; cat err.txt; exit 1; }
  check_json out.txt 0 || { echo "FAIL: transparency $c"; exit 1; }
done
for c in "--bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0 --delay 0" \
         "--bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 1 --delay 0" \
         "--bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0.3 --delay 1e-6"; do
  set +e; timeout 120 "$TT" passivity $B $c --json >out.txt 2>err.txt; rc=$?; set -e
  [ "$rc" = 0 ] || [ "$rc" = 4 ] || { echo "FAIL: passivity $c exited $rc"; cat err.txt; exit 1; }
  check_json out.txt $rc || { echo "FAIL: passivity $c"; exit 1; }
done
# Known issue (reported, lib/network): passivity with ms = 1e-9, ks = 1e12 and d = 100 s scans a
# grid of ~1e13 points (no cap) and does not finish; enable once the grid is bounded:
#   timeout 120 "$TT" passivity --bm 4 --ms 1e-9 --bs 10 --ks 1e12 --kp 1 --kf 0.3 --delay 100 --json
true

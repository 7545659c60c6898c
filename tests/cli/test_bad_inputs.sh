# Bad inputs for every subcommand: documented exit code (2 command line, 3 file content), a message
# naming the file/line/column or JSON path, never a crash (exit >= 128) and never an output file
# from a failed run. Also SIGINT during a sweep: exit 130 and no partial output.
# Sourced by run_one.sh: $TT is the binary, $SRC the source dir; runs in a temporary directory.
S=$SRC/data/systems/thesis_sensitivity.json
A=$SRC/data/actuator/f2_joint1.csv
FR=$SRC/data/friction/torque_j7.csv

# fails_cleanly CODE OUTFILE cmd...: exit CODE, a message on stderr, and OUTFILE absent.
fails_cleanly() {
  local want=$1 out=$2; shift 2
  rm -f "$out"
  expect_exit "$want" "$@"
  [ -s err.txt ] || { echo "FAIL: no message on stderr: $*"; exit 1; }
  if grep -qi 'internal error\|terminate called\|what():' err.txt; then
    echo "FAIL: internal error instead of a diagnosis: $*"; cat err.txt; exit 1
  fi
  [ ! -e "$out" ] || { echo "FAIL: $out exists after a failed run: $*"; exit 1; }
  if ls "$out".tmp-* >/dev/null 2>&1; then echo "FAIL: temporary file left: $*"; ls; exit 1; fi
}

# --- JSON inputs (stability/transparency/passivity/sweep share the system loader) --------------
good='{"bm": 4, "ms": 1, "bs": 10, "ks": 20, "kp": 1, "kf": 0.3, "delay": 0.1}'
printf '\xEF\xBB\xBF%s' "$good" > bom.json
printf '%s\r\n' "$good" | sed 's/, /,\r\n /g' > crlf.json
for f in bom.json crlf.json; do
  expect_exit 0 "$TT" stability --system $f --json
  expect_grep '"w2": 10.58226994' out.txt
done
printf '%s' "${good%?}" > trunc.json
: > empty.json
printf '{"bm": 4, "bm": 5, "ms": 1, "bs": 10, "ks": 20, "kp": 1, "kf": 0.3, "delay": 0.1}' > dupkey.json
printf '{"bm": 4, "ms": 1, "bs": 10, "ks": 20, "kp": 1, "kf": 0.3, "delay": NaN}' > nan.json
printf '{"bm": 4, "ms": 1, "bs": 10, "ks": 20, "kp": 1, "kf": 0.3, "delay": 1e400}' > huge.json
printf '{"bm": 4; "ms": 1}' > semicolon.json
for cmd in stability transparency passivity; do
  fails_cleanly 3 c.csv "$TT" $cmd --system trunc.json
  expect_grep 'trunc.json:1:7[0-9]: invalid JSON' err.txt
  fails_cleanly 3 c.csv "$TT" $cmd --system empty.json
  expect_grep 'empty.json:1:1: invalid JSON' err.txt
  fails_cleanly 3 c.csv "$TT" $cmd --system dupkey.json
  expect_grep "dupkey.json at /bm: duplicated key 'bm'" err.txt
  fails_cleanly 3 c.csv "$TT" $cmd --system nan.json
  expect_grep 'nan.json:1:6[0-9]: invalid JSON' err.txt
  fails_cleanly 3 c.csv "$TT" $cmd --system huge.json
  expect_grep "huge.json:1:69: invalid JSON: number overflow parsing '1e400'" err.txt
  fails_cleanly 3 c.csv "$TT" $cmd --system semicolon.json
  expect_grep 'semicolon.json:1:' err.txt
  fails_cleanly 3 c.csv "$TT" $cmd --system /nonexistent/x.json
  expect_grep 'cannot open file' err.txt
  fails_cleanly 3 c.csv "$TT" $cmd --system .
  expect_grep 'is a directory' err.txt
  # absurd sizes and non-finite numbers on the command line: exit 2 naming the option
  fails_cleanly 2 c.csv "$TT" $cmd --system "$S" --points 1e12
  expect_grep 'points' err.txt
  fails_cleanly 2 c.csv "$TT" $cmd --system "$S" --delay nan
  expect_grep 'delay must be a finite number' err.txt
  fails_cleanly 2 c.csv "$TT" $cmd --system "$S" --ks 1e400
  expect_grep 'ks must be a finite number' err.txt
  fails_cleanly 2 c.csv "$TT" $cmd --system "$S" --wmin 10 --wmax 1
  expect_grep 'wmax.*wmin' err.txt
done
# a bad --plot extension is refused before the curve is written (was: c.csv left behind)
fails_cleanly 2 c.csv "$TT" stability --system "$S" --curve c.csv --plot x.bmp
expect_grep "unknown plot format '.bmp'" err.txt
fails_cleanly 2 c.csv "$TT" transparency --system "$S" --curve c.csv --plot x.gif
expect_grep "unknown plot format '.gif'" err.txt
# parameter scales too far apart for the general grid scan: refused at once (was: minutes)
expect_exit 2 timeout 20 "$TT" passivity --bm 4 --ms 1e-9 --bs 10 --ks 1e12 --kp 1 --kf 0.3 --delay 100
expect_grep 'give --wmin/--wmax' err.txt
expect_exit 4 "$TT" passivity --bm 4 --ms 1e-9 --bs 10 --ks 1e12 --kp 1 --kf 0.3 --delay 100 --wmax 100
# hybrid matrix file
printf '{"H11": {"num": [1], "den": [1]}, "H12": {"num": [1], "den": [1]}, "H21": {"num": [1], "den": [1]}, "H21": {"num": [1], "den": [1]}}' > duph.json
fails_cleanly 3 c.csv "$TT" stability --hybrid duph.json --curve c.csv
expect_grep "duph.json at /H21: duplicated key 'H21'" err.txt
printf '{"H11": {"num": [1, "x"], "den": [1]}}' > badh.json
fails_cleanly 3 c.csv "$TT" stability --hybrid badh.json --curve c.csv
expect_grep 'badh.json at /H11' err.txt

# --- sweep --------------------------------------------------------------------------------------
fails_cleanly 3 sw.csv "$TT" sweep --system trunc.json --vary bs=1:10:3 -o sw.csv
expect_grep 'trunc.json:1:' err.txt
fails_cleanly 2 sw.csv "$TT" sweep --system "$S" --vary bs=1:10:1e10 -o sw.csv
expect_grep 'COUNT must be an integer' err.txt
fails_cleanly 2 sw.csv "$TT" sweep --system "$S" --vary bs=1:10:100000 --vary ks=1:10:100000 --vary kf=0.1:1:2 -o sw.csv
expect_grep 'more than 1e10 points' err.txt
# a sweep whose output cannot fit on the disk is refused before anything is written (1e10 rows)
fails_cleanly 2 sw.csv "$TT" sweep --system "$S" --vary bs=1:10:100000 --vary ks=1:10:100000 -o sw.csv
expect_grep 'GB free' err.txt
fails_cleanly 2 sw.csv "$TT" sweep --system "$S" --vary bs=nan:10:3 -o sw.csv
fails_cleanly 2 sw.csv "$TT" sweep --system "$S" --vary bs=-1:10:3 -o sw.csv
expect_grep 'bs must be > 0' err.txt
fails_cleanly 2 sw.csv "$TT" sweep --system "$S" --vary bs=1:10:3 --shard 3/2 -o sw.csv
fails_cleanly 2 sw.csv "$TT" sweep --system "$S" --vary bs=1:10:3 -o "$S"
expect_grep 'refusing to overwrite' err.txt
fails_cleanly 2 sw.csv "$TT" sweep --system "$S" --vary bs=1:10:3 -o nodir/sw.csv

# SIGINT during a long sweep: exit 130, no out.csv (nor its temporary file)
rm -f out.csv
set +e
"$TT" sweep --system "$S" --vary bs=1:100:3000 --vary ks=1:100:3000 --threads 1 -q -o out.csv 2>int.err &
pid=$!
sleep 0.5
kill -INT $pid
wait $pid; rc=$?
set -e
[ "$rc" = 130 ] || { echo "FAIL: sweep interrupted by SIGINT exited $rc"; cat int.err; exit 1; }
[ ! -e out.csv ] || { echo "FAIL: out.csv exists after the interruption"; exit 1; }
if ls out.csv.tmp-* >/dev/null 2>&1; then echo "FAIL: temporary file left after SIGINT"; exit 1; fi
# ... and a previous complete out.csv survives an interrupted rerun unchanged
expect_exit 0 "$TT" sweep --system "$S" --vary bs=1:10:4 -q -o out.csv
cp out.csv prev.csv
set +e
"$TT" sweep --system "$S" --vary bs=1:100:3000 --vary ks=1:100:3000 --threads 1 -q -o out.csv 2>int.err &
pid=$!
sleep 0.5
kill -INT $pid
wait $pid; rc=$?
set -e
[ "$rc" = 130 ] || { echo "FAIL: sweep interrupted by SIGINT exited $rc"; exit 1; }
cmp out.csv prev.csv

# --- tune / check-config --------------------------------------------------------------------------
fails_cleanly 2 t.json "$TT" tune --kp 1 --kf 0.3 --delay nan -o t.json
fails_cleanly 2 t.json "$TT" tune --kp 1 --kf 0.3 --delay -1 -o t.json
fails_cleanly 2 t.json "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --global-evals 1000000000000 -o t.json
fails_cleanly 2 t.json "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --band 10:1 -o t.json
fails_cleanly 2 t.json "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --delays 0.1:1:1e10 -o t.json
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --objective envelope --global-evals 2000 -q -o good.json
# (exit 4 is documented here: d_eff = d + T puts the thesis's optimum L, tuned at d, past its band)
expect_exit 4 "$TT" check-config good.json
sed 's/good.json/X/' out.txt > good.out
(printf '\xEF\xBB\xBF'; sed 's/$/\r/' good.json) > bomcrlf.json
expect_exit 4 "$TT" check-config bomcrlf.json
sed 's/bomcrlf.json/X/' out.txt | cmp - good.out
head -c 200 good.json > cut.json
fails_cleanly 3 none "$TT" check-config cut.json
expect_grep 'cut.json:[0-9]*:[0-9]*: invalid JSON' err.txt
: > e.json
fails_cleanly 3 none "$TT" check-config e.json
expect_grep 'e.json:1:1: invalid JSON' err.txt
python3 - <<'PY'
import re
t = open("good.json").read()
k = re.search(r'"([A-Za-z_]+)":', t).group(1)  # repeat the file's first key in its object
open("dup.json", "w").write(t.replace("{", '{"%s": 0, ' % k, 1))
PY
fails_cleanly 3 none "$TT" check-config dup.json
expect_grep "dup.json at /.*: duplicated key" err.txt
sed 's/"profiles"/"profilez"/' good.json > typo.json
if ! cmp -s typo.json good.json; then
  fails_cleanly 3 none "$TT" check-config typo.json
  expect_grep 'typo.json at /' err.txt
fi
fails_cleanly 3 none "$TT" check-config /nonexistent.json
fails_cleanly 2 none "$TT" check-config

# --- synth actuator / synth friction -------------------------------------------------------------
fails_cleanly 2 s.csv "$TT" synth actuator --duration 1e12 -o s.csv
fails_cleanly 2 s.csv "$TT" synth actuator --duration -1 -o s.csv
fails_cleanly 2 s.csv "$TT" synth actuator --sample-time 0 -o s.csv
fails_cleanly 2 s.csv "$TT" synth actuator --sample-time nan -o s.csv
fails_cleanly 2 s.csv "$TT" synth actuator --joints 1..100000 --duration 1e6 -o s.csv
fails_cleanly 2 s.csv "$TT" synth actuator --digits 1000 -o s.csv
fails_cleanly 2 s.csv "$TT" synth actuator --delay -1 -o s.csv
fails_cleanly 2 s.csv "$TT" synth actuator -o nodir/s.csv
fails_cleanly 2 s.csv "$TT" synth friction --duration 1e12 -o s.csv
fails_cleanly 2 s.csv "$TT" synth friction --dt 0 -o s.csv
fails_cleanly 2 s.csv "$TT" synth friction --substeps 0 -o s.csv
fails_cleanly 2 s.csv "$TT" synth friction --substeps 1000000000 --duration 1e6 -o s.csv
fails_cleanly 2 s.csv "$TT" synth friction --experiment nope -o s.csv
fails_cleanly 2 s.csv "$TT" synth friction --inertia -1 -o s.csv
fails_cleanly 2 s.csv "$TT" synth friction --noise-tau nan -o s.csv

# --- identify actuator: CSV problems name file:line:column ----------------------------------------
head -c 100000 "$A" > trunc.csv                                  # cut inside a row
(grep '^#' "$A"; grep -v '^#' "$A" | sed 's/,/;/g') > semi.csv   # other delimiter: detected
(grep '^#' "$A"; grep -v '^#' "$A" | sed '2,$s/,/;/g') > mixed.csv  # header ',' rows ';'
(printf '\xEF\xBB\xBF'; sed 's/$/\r/' "$A") > bomcrlf.csv
(grep -v '^#' "$A" | sed -n '1,1p' | sed 's/tau$/tau_fw/'; grep -v '^#' "$A" | tail -n +2) > duph.csv
: > empty.csv
grep '^#' "$A" > onlycomments.csv
grep -v '^#' "$A" | sed -n '1,1p' > headeronly.csv
(grep -v '^#' "$A" | sed -n '1,100p'; echo "0.396,nan,0.1"; grep -v '^#' "$A" | tail -n +102) > nan.csv
(grep -v '^#' "$A" | sed -n '1,100p'; echo "0.396,1e999,0.1"; grep -v '^#' "$A" | tail -n +102) > inf.csv
(grep -v '^#' "$A" | sed -n '1,100p'; echo "0.396,,0.1"; grep -v '^#' "$A" | tail -n +102) > emptycell.csv
(grep -v '^#' "$A" | sed -n '1,100p'; echo "0.396,1,0.1,7"; grep -v '^#' "$A" | tail -n +102) > extra.csv
ident() { "$TT" identify actuator --input-col tau_fw --output-col tau --spectrum-only "$@"; }
expect_exit 0 ident --log semi.csv
expect_exit 0 ident --log bomcrlf.csv
fails_cleanly 3 m.json "$TT" identify actuator --log trunc.csv --input-col tau_fw --output-col tau -o m.json
expect_grep 'trunc.csv:[0-9]*:[0-9]* (column' err.txt
fails_cleanly 3 c.csv ident --log mixed.csv --curve c.csv
expect_grep "mixed.csv:5:1 (column 'time'): expected a number, got '0;-0.585" err.txt
fails_cleanly 3 c.csv ident --log duph.csv --curve c.csv
expect_grep "duph.csv:1:3 (column 'tau_fw'): duplicated column name" err.txt
fails_cleanly 3 c.csv ident --log empty.csv --curve c.csv
expect_grep 'empty.csv: empty file' err.txt
fails_cleanly 3 c.csv ident --log onlycomments.csv --curve c.csv
expect_grep 'onlycomments.csv: empty file' err.txt
fails_cleanly 3 c.csv ident --log headeronly.csv --curve c.csv
expect_grep 'headeronly.csv: the log has 0 data rows' err.txt
fails_cleanly 3 c.csv ident --log nan.csv --curve c.csv
expect_grep "nan.csv:101:2 (column 'tau_fw'): non-finite value 'nan'" err.txt
fails_cleanly 3 c.csv ident --log inf.csv --curve c.csv
expect_grep "inf.csv:101:2 (column 'tau_fw'): expected a number, got '1e999'" err.txt
fails_cleanly 3 c.csv ident --log emptycell.csv --curve c.csv
expect_grep "emptycell.csv:101:2 (column 'tau_fw'): empty cell" err.txt
fails_cleanly 3 c.csv ident --log extra.csv --curve c.csv
expect_grep 'extra.csv:101:4: too many fields' err.txt
fails_cleanly 3 c.csv ident --log /nonexistent.csv --curve c.csv
fails_cleanly 3 c.csv "$TT" identify actuator --log "$A" --input-col nope --output-col tau --curve c.csv
expect_grep "no column named 'nope'" err.txt
# absurd sizes and values
fails_cleanly 3 c.csv ident --log "$A" --segment 1000000000000 --curve c.csv
expect_grep 'fewer than one Welch segment' err.txt
fails_cleanly 2 c.csv ident --log "$A" --segment 0 --curve c.csv
fails_cleanly 2 m.json "$TT" identify actuator --log "$A" --input-col tau_fw --output-col tau --max-delay 1000000000 -o m.json
fails_cleanly 2 m.json "$TT" identify actuator --log "$A" --input-col tau_fw --output-col tau --fir-taps 1000000000 -o m.json
fails_cleanly 2 m.json "$TT" identify actuator --log "$A" --input-col tau_fw --output-col tau --delay -5 -o m.json
fails_cleanly 2 c.csv ident --log "$A" --joints 1..1000000000 --curve c.csv
fails_cleanly 2 c.csv ident --log "$A" --overlap 1 --curve c.csv
fails_cleanly 2 c.csv ident --log "$A" --sample-time nan --curve c.csv
fails_cleanly 2 m.json "$TT" identify actuator --log "$A" --input-col tau_fw --output-col tau -o "$A"
fails_cleanly 2 c.csv ident --log "$A" --curve c.csv --plot p.bmp
expect_grep "unknown plot format '.bmp'" err.txt

# --- identify friction ------------------------------------------------------------------------------
head -c 50000 "$FR" > ftrunc.csv
(grep -v '^#' "$FR" | sed -n '1,1p' | sed 's/tau_f$/tau/'; grep -v '^#' "$FR" | tail -n +2) > fdup.csv
(grep -v '^#' "$FR" | sed -n '1,200p'; echo "0.8,1,nan,0,0,0"; grep -v '^#' "$FR" | tail -n +202) > fnan.csv
(printf '\xEF\xBB\xBF'; grep -v '^#' "$FR" | sed 's/,/\t/g; s/$/\r/') > ftab.csv
grep -v '^#' "$FR" | sed -n '1,4p' > ftiny.csv
fric() { "$TT" identify friction --inertia 0.01 --no-refine "$@"; }
expect_exit 0 fric --log ftab.csv
fails_cleanly 3 f.json fric --log ftrunc.csv -o f.json
expect_grep 'ftrunc.csv:[0-9]*:[0-9]*: [0-9] fields where the header has 6' err.txt
fails_cleanly 3 f.json fric --log fdup.csv -o f.json
expect_grep "fdup.csv:1:6 (column 'tau'): duplicated column name" err.txt
fails_cleanly 3 f.json fric --log fnan.csv -o f.json
expect_grep "fnan.csv:201:3 (column 'qd'): non-finite value 'nan'" err.txt
fails_cleanly 3 f.json fric --log empty.csv -o f.json
expect_grep 'empty.csv: empty file' err.txt
fails_cleanly 3 f.json fric --log ftiny.csv -o f.json
expect_grep 'ftiny.csv: 3 data rows' err.txt
fails_cleanly 3 f.json fric --log "$FR" --elastic-log ftrunc.csv -o f.json
expect_grep 'ftrunc.csv:' err.txt
fails_cleanly 3 f.json fric --log "$FR" --validate fnan.csv -o f.json
expect_grep 'fnan.csv:201:3' err.txt
fails_cleanly 2 f.json fric --log "$FR" --max-iterations 1000000000000 -o f.json
fails_cleanly 2 f.json "$TT" identify friction --log "$FR" --inertia nan -o f.json
fails_cleanly 2 f.json "$TT" identify friction --log "$FR" --inertia 0.01,0.02 -o f.json
fails_cleanly 2 f.json fric --log "$FR" --min-speed -1 -o f.json
fails_cleanly 2 f.json fric --log "$FR" --lipschitz -3 -o f.json
expect_grep 'lipschitz -3 must be > 0' err.txt
fails_cleanly 2 f.json fric --log "$FR" --diff-bandwidth -1 -o f.json
fails_cleanly 2 f.json fric --log "$FR" --sample-time 0 -o f.json
fails_cleanly 2 f.json fric --log "$FR" --joints 1..1000000 -o f.json
fails_cleanly 2 fc.csv fric --log "$FR" --curve fc.csv --plot p.bmp
expect_grep "unknown plot format '.bmp'" err.txt

# no crash anywhere above
true

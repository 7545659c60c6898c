# sweep: the stable_from_zero column against stability's exit code, booleans written alike in CSV
# and JSON lines, and the --plot heat map of w2 (exactly two varied parameters, else exit 2).
S=$SRC/data/systems/thesis_sensitivity.json

# CSV and JSON lines of the same sweep agree field by field, booleans included (true/false; an
# envelope_conservative that does not apply is an empty cell and null); stable_from_zero agrees
# with `stability` (exit 0 = stable from w = 0, exit 4 = not) at every point.
expect_exit 0 "$TT" sweep --system "$S" --vary bs=1:30:4:log --vary delay=0:0.8:4 -q -o s.csv
expect_exit 0 "$TT" sweep --system "$S" --vary bs=1:30:4:log --vary delay=0:0.8:4 -q -o s.jsonl
head -1 s.csv | grep -q ',band,stable_from_zero$'
/usr/bin/python3 - "$TT" "$S" <<'PY'
import csv, json, subprocess, sys
tt, system = sys.argv[1], sys.argv[2]
rows = list(csv.DictReader(open("s.csv")))
lines = [json.loads(l) for l in open("s.jsonl")]
assert len(rows) == len(lines) == 16, (len(rows), len(lines))
seen = set()
for r, j in zip(rows, lines):
    assert set(r) == set(j), (set(r) ^ set(j))
    for k in ("early_crossing", "envelope_conservative", "stable_from_zero"):
        want = "" if j[k] is None else ("true" if j[k] else "false")
        assert r[k] == want, (k, r[k], j[k])
        assert r[k] in ("true", "false", ""), r[k]
    for k in ("w1", "w2", "bs", "delay"):
        assert (r[k] == "" and j[k] is None) or float(r[k]) == j[k], (k, r[k], j[k])
    code = subprocess.run([tt, "stability", "--system", system, "--bs", repr(j["bs"]), "--delay", repr(j["delay"])],
                          capture_output=True).returncode
    assert code in (0, 4), code
    assert (code == 0) == j["stable_from_zero"], (j, code)
    seen.add(j["stable_from_zero"])
assert seen == {True, False}, "the sweep should cover both verdicts"
PY

# --plot: a PNG and an SVG heat map; the CSV is the same with or without it
expect_exit 0 "$TT" sweep --system "$S" --vary bs=1:30:4:log --vary delay=0:0.8:4 -q -o p.csv --plot map.png
cmp p.csv s.csv
[ "$(head -c 4 map.png | tail -c 3)" = "PNG" ] || { echo "FAIL: map.png is not a PNG"; exit 1; }
expect_exit 0 "$TT" sweep --system "$S" --vary bs=1:30:5 --vary kf=0.1:0.5:3 --vary ks=20:20:1 -q --plot map.svg
expect_grep '<svg' map.svg
expect_grep 'stable_from_zero' out.txt
# not exactly two varied parameters, a shard, a bad extension: exit 2, nothing written
for args in "--vary bs=1:30:5" "--vary bs=1:30:5 --vary ks=20:20:1" "--vary bs=1:3:2 --vary ks=1:3:2 --vary kf=0.1:0.3:2" \
            "--vary bs=1:30:5 --vary ks=1:30:5 --shard 1/2"; do
  # shellcheck disable=SC2086
  expect_exit 2 "$TT" sweep --system "$S" $args -q -o never.csv --plot never.png
  expect_grep 'teletune sweep: error: --plot' err.txt
  [ ! -e never.csv ] && [ ! -e never.png ] || { echo "FAIL: output written by a refused --plot ($args)"; exit 1; }
done
expect_grep 'cannot be combined with --shard' err.txt
expect_exit 2 "$TT" sweep --system "$S" --vary bs=1:30:5 --vary ks=1:30:5 -q -o never.csv --plot never.bmp
[ ! -e never.csv ]
expect_exit 2 "$TT" sweep --system "$S" --vary bs=1:30:1000 --vary ks=1:30:1000 -q -o never.csv --plot never.png
expect_grep 'at most 250000' err.txt
[ ! -e never.csv ]

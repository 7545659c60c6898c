# CLI: stability, transparency, passivity, sweep — outputs, exit codes, error messages, no partial files.
S=$SRC/data/systems/thesis_sensitivity.json

expect_exit 0 "$TT" stability --system "$S" --json
expect_grep '"w2": 10.58226994' out.txt
expect_grep '"band": "bounded"' out.txt
expect_grep '"early_crossing": false' out.txt

# flags override the file; d = 0 gives an unbounded band with null w2 and ks_bound
expect_exit 0 "$TT" stability --system "$S" --delay 0 --json
expect_grep '"w2": null' out.txt
expect_grep '"ks_bound": null' out.txt
expect_grep '"band": "unbounded"' out.txt

# early crossing: exit 4 (not absolutely stable from w = 0)
expect_exit 4 "$TT" stability --bm 1 --ms 1 --bs 2 --ks 20 --kp 1 --kf 0.5 --delay 0.2 --json
expect_grep '"early_crossing": true' out.txt
expect_grep '"w1": 3.40531716' out.txt

# curve and plot
expect_exit 0 "$TT" stability --system "$S" --curve c.csv --plot c.png --points 500
head -1 c.csv | grep -q '^w,Lambda,Lambda_min$'
[ "$(wc -l < c.csv)" -eq 501 ]
[ -s c.png ]
expect_exit 0 "$TT" stability --system "$S" --plot c.svg
grep -q '<svg' c.svg
# PDF by the extension (any case), through pdfcairo
expect_exit 0 "$TT" stability --system "$S" --plot c.PDF
[ "$(head -c 5 c.PDF)" = "%PDF-" ] || { echo "FAIL: c.PDF is not a PDF"; exit 1; }
expect_exit 0 "$TT" transparency --system "$S" --plot t.pdf
[ "$(head -c 5 t.pdf)" = "%PDF-" ] && [ "$(wc -c < t.pdf)" -gt 5000 ] || { echo "FAIL: t.pdf"; exit 1; }

# bad command lines: code 2, naming the option
expect_exit 2 "$TT" stability --system "$S" --bs -1
expect_grep 'bs must be > 0' err.txt
expect_exit 2 "$TT" stability --bm 1
expect_grep 'missing system parameter' err.txt
expect_exit 2 "$TT" stability --system "$S" --no-such-option
expect_exit 2 "$TT" stability --system "$S" --plot x.bmp
[ ! -e x.bmp ]
expect_grep "unknown plot format '.bmp' (expected .png, .svg or .pdf)" err.txt

# bad files: code 3, naming the JSON path or line/column
printf '{"bm": 4, "ms": "heavy"}' > bad.json
expect_exit 3 "$TT" stability --system bad.json
expect_grep 'bad.json at /ms: expected a number' err.txt
printf '{"bm": 4,\n "ms": }' > broken.json
expect_exit 3 "$TT" stability --system broken.json
expect_grep 'broken.json:2:' err.txt
printf '{"bm": -4, "ms": 1, "bs": 1, "ks": 1, "kp": 1, "kf": 1, "delay": 0.1}' > neg.json
expect_exit 3 "$TT" stability --system neg.json
expect_grep 'neg.json at /bm: bm must be > 0' err.txt

# general hybrid matrix: the PF-F matrix written as rational entries agrees with the PF-F path
cat > h.json <<'J'
{"H11": {"num": [1, 4, 0], "den": [1, 0]},
 "H12": {"num": [0.3], "den": [1], "delay": 0.1},
 "H21": {"num": [-1], "den": [1], "delay": 0.1},
 "H22": {"num": [1, 0], "den": [1, 10, 20]}}
J
expect_exit 0 "$TT" stability --hybrid h.json --json
expect_grep '"w2": 10.58226994' out.txt
expect_grep '"ks_bound": null' out.txt
printf '{"H11": {"num": [1], "den": [0, 0]}, "H12": {"num": [1], "den": [1]}, "H21": {"num": [1], "den": [1]}, "H22": {"num": [1], "den": [1]}}' > z.json
expect_exit 3 "$TT" stability --hybrid z.json
expect_grep 'at /H11: all-zero denominator' err.txt
printf '{"H11": {"num": [1, 0, 0, 0], "den": [1, 1]}, "H12": {"num": [1], "den": [1]}, "H21": {"num": [1], "den": [1]}, "H22": {"num": [1], "den": [1]}}' > imp.json
expect_exit 3 "$TT" stability --hybrid imp.json
expect_grep 'improper' err.txt

# transparency and passivity
expect_exit 0 "$TT" transparency --system "$S" --json --curve t.csv --plot t.png
expect_grep '"z_width"' out.txt
head -1 t.csv | grep -q '^w,Zt_mag'
expect_exit 0 "$TT" passivity --bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 1 --delay 0 --json
expect_grep '"passive": true' out.txt
expect_exit 4 "$TT" passivity --system "$S" --json
expect_grep '"passive": false' out.txt

# sweep: rows, shards concatenate to the full result, JSON lines, bad specs
expect_exit 0 "$TT" sweep --system "$S" --vary bs=1:100:7:log --vary delay=0.01:1:3 -o full.csv -q
[ "$(wc -l < full.csv)" -eq 22 ]
expect_exit 0 "$TT" sweep --system "$S" --vary bs=1:100:7:log --vary delay=0.01:1:3 --shard 1/3 -o s1.csv -q
expect_exit 0 "$TT" sweep --system "$S" --vary bs=1:100:7:log --vary delay=0.01:1:3 --shard 2/3 -o s2.csv -q
expect_exit 0 "$TT" sweep --system "$S" --vary bs=1:100:7:log --vary delay=0.01:1:3 --shard 3/3 -o s3.csv -q --threads 1
cat s1.csv s2.csv s3.csv | cmp - full.csv
expect_exit 0 "$TT" sweep --system "$S" --vary delay=0:0.2:3 -o d.csv -q
# d = 0 row: w2 and ks_bound are empty cells
sed -n 2p d.csv | grep -q '^1,4,0,1,10,20,1,0.3,0,0,,8.2096578201719,,false,true,unbounded,true$'
expect_exit 0 "$TT" sweep --system "$S" --vary ks=10:20:2 -o j.jsonl -q
[ "$(wc -l < j.jsonl)" -eq 2 ]
grep -q '"w2":' j.jsonl
expect_exit 2 "$TT" sweep --system "$S" --vary bs=1:100
expect_grep 'malformed range' err.txt
expect_exit 2 "$TT" sweep --system "$S" --vary zz=1:2:3
expect_grep "unknown parameter 'zz'" err.txt
expect_exit 2 "$TT" sweep --system "$S" --vary bs=-1:2:3 -o never.csv
[ ! -e never.csv ]
# never overwrite an input
cp "$S" sys.json
expect_exit 2 "$TT" sweep --system sys.json --vary bs=1:2:2 -o sys.json
cmp sys.json "$S"

# --version and --help
expect_exit 0 "$TT" --version
expect_grep '^teletune [0-9]' out.txt
expect_exit 0 "$TT" --help
expect_grep 'Exit codes' out.txt

# a near-tangency of the curve (it dips to -7e-11 near w = 0.181) met the search's evaluation cap
# before the second-order certificate; now it is answered (the cap's exit 1, a numerical limit, is
# tested in tests/network/test_pff_bounded.cpp with the first-order search alone); unrepresentable
# parameters stay exit 2
expect_exit 0 "$TT" stability --bm 4 --ms 1 --bs 7.16425574 --ks 9.7248065181492276 --kp 1 --kf 0.303 --delay 1
expect_grep 'w2  *0.18033' out.txt
expect_exit 2 "$TT" stability --bm 1e200 --ms 1 --bs 1e-200 --ks 1 --kp 1 --kf 1 --delay 1
expect_grep 'double precision' err.txt

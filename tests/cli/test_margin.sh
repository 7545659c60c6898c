# CLI: teletune margin (issue 16) — JSON fields, the W = 0 closed form, the band case checked against
# `stability` on either side of d*, no delay margin (null), errors with exit 2, the stability map.
S=$SRC/data/systems/thesis_sensitivity.json
sys=(--bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0.3)

# W = 0: d* = sqrt(bm bs / (kp kf)) / ks = sqrt(40 / 0.3) / 20, lost by an early crossing at w = 0
expect_exit 0 "$TT" margin "${sys[@]}" --json
want=$(awk 'BEGIN { printf "%.9f", sqrt(40 / 0.3) / 20 }')
got=$(sed -n 's/.*"delay_margin": \([0-9][0-9.e+-]*\).*/\1/p' out.txt)
awk -v g="$got" -v w="$want" 'BEGIN { exit !(g > 0 && (g - w) / w < 1e-9 && (w - g) / w < 1e-9) }' ||
  { echo "FAIL: delay_margin $got, closed form $want"; exit 1; }
expect_grep '"mechanism": "early_crossing"' out.txt
expect_grep '"frequency": 0' out.txt
expect_grep '"band": 0' out.txt
expect_grep '"units"' out.txt
expect_grep '"kf": 0.3' out.txt

# W = 10 rad/s: below d* the band from 0 covers W (stability exits 0, w2 >= 10); just above, not
expect_exit 0 "$TT" margin "${sys[@]}" --band 10 --json
expect_grep '"mechanism": "band_end"' out.txt
ds=$(sed -n 's/.*"delay_margin": \([0-9][0-9.e+-]*\).*/\1/p' out.txt)
below=$(awk -v d="$ds" 'BEGIN { printf "%.12g", d * (1 - 1e-6) }')
above=$(awk -v d="$ds" 'BEGIN { printf "%.12g", d * (1 + 1e-4) }')
expect_exit 0 "$TT" stability "${sys[@]}" --delay "$below" --json
w2=$(sed -n 's/.*"w2": \([0-9][0-9.e+-]*\).*/\1/p' out.txt)
awk -v w="$w2" 'BEGIN { exit !(w >= 10) }' || { echo "FAIL: w2 = $w2 < 10 below d*"; exit 1; }
set +e; "$TT" stability "${sys[@]}" --delay "$above" --json > out.txt; rc=$?; set -e
w2=$(sed -n 's/.*"w2": \([0-9][0-9.e+-]*\).*/\1/p' out.txt)
awk -v w="$w2" -v rc="$rc" 'BEGIN { exit !(rc == 4 || w < 10) }' || { echo "FAIL: w2 = $w2 >= 10 above d*"; exit 1; }

# the system file works like in `stability` (its delay is not an input here)
expect_exit 0 "$TT" margin --system "$S" --band 10 --json
expect_grep "\"delay_margin\": $ds" out.txt

# text output
expect_exit 0 "$TT" margin "${sys[@]}" --band 10
expect_grep 'delay margin d\*' out.txt
expect_grep 'band end falling below W' out.txt

# no spring and a large damping ratio: no delay breaks the band [0, 1] (null margin)
expect_exit 0 "$TT" margin --bm 4 --ms 1 --bs 1 --ks 0 --kp 1 --kf 0.3 --band 1 --json
expect_grep '"delay_margin": null' out.txt
expect_grep '"mechanism": null' out.txt

# stability map
expect_exit 0 "$TT" margin "${sys[@]}" --band 10 --plot map.svg
grep -q '<svg' map.svg

# errors: exit 2 naming the option, no output file
expect_exit 2 "$TT" margin "${sys[@]}" --band -1
expect_grep 'band must be' err.txt
expect_exit 2 "$TT" margin "${sys[@]}" --delay 0.1
expect_grep 'delay' err.txt
expect_exit 2 "$TT" margin --bm 4
expect_grep 'missing system parameter' err.txt
expect_exit 2 "$TT" margin "${sys[@]}" --plot map.bmp
[ ! -e map.bmp ]
expect_exit 2 "$TT" margin --bm 1e200 --ms 1 --bs 1e-200 --ks 1 --kp 1 --kf 1 --band 1
expect_grep 'double precision' err.txt

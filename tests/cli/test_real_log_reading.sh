# Real-log reading through the CLI (issue 15): trailing empty-named columns, --nan error|drop|
# interpolate with counts, one default time column ('time', else 't').
A=$SRC/data/actuator/f2_joint1.csv
F=$SRC/data/friction/torque_j7.csv

# --- identify actuator: the reference result on the clean log
expect_exit 0 $TT identify actuator --log $A --input-col tau_fw --output-col tau --json
cp out.txt ref.json

# Header ending in two empty names (a spreadsheet export), each row with two trailing empty fields.
awk 'BEGIN{h=0} /^#/ {print; next} { if (!h) { print $0 ",,"; h=1 } else print $0 ",," }' $A > trailing.csv
expect_exit 0 $TT identify actuator --log trailing.csv --input-col tau_fw --output-col tau --json
expect_grep "ignored 2 trailing column(s) with an empty name" err.txt
/usr/bin/python3 - ref.json out.txt <<'PY'
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
assert json.dumps(a["joints"], sort_keys=True) == json.dumps(b["joints"], sort_keys=True), "trailing empty columns changed the result"
PY

# Holes: 3 empty cells and one NaN in the output column (data rows 100-103 of the log).
awk 'BEGIN{n=0} /^#/ {print; next} { n++; if (n >= 101 && n <= 104) { split($0, c, ","); if (n == 104) c[3] = "NaN"; else c[3] = ""; print c[1] "," c[2] "," c[3] } else print }' $A > holes.csv
# default: refused with the line, the column and the hint
expect_exit 3 $TT identify actuator --log holes.csv --input-col tau_fw --output-col tau
expect_grep "holes.csv:" err.txt
expect_grep "column 'tau'" err.txt
expect_grep "\-\-nan drop" err.txt
# drop: the rows go, so the time grid has a gap: refused with the hint to interpolate
expect_exit 3 $TT identify actuator --log holes.csv --input-col tau_fw --output-col tau --nan drop
expect_grep "dropped 4 of" err.txt
expect_grep "nan interpolate keeps the grid" err.txt
# interpolate: 4 cells filled, the model stays the reference's (poles within 1 %)
expect_exit 0 $TT identify actuator --log holes.csv --input-col tau_fw --output-col tau --nan interpolate --json
expect_grep "4 cells interpolated linearly in time" err.txt
/usr/bin/python3 - ref.json out.txt <<'PY'
import json, sys
a, b = (json.load(open(f))["joints"][0] for f in sys.argv[1:3])
assert a["delay_samples"] == b["delay_samples"], (a["delay_samples"], b["delay_samples"])
for k in ("bandwidth_3db", "dc_gain"):
    va, vb = a["second_order"][k], b["second_order"][k]
    assert abs(vb - va) <= 0.01 * abs(va), (k, va, vb)
assert b["second_order"]["fit_percent"] > 95, b["second_order"]["fit_percent"]
PY
expect_exit 2 $TT identify actuator --log holes.csv --input-col tau_fw --output-col tau --nan skip
expect_grep "expected error, drop or interpolate" err.txt

# --- identify friction: the log's time column is 't'; renamed 'time' it is found by default too
sed 's/^t,q,qd/time,q,qd/' $F > time_named.csv
expect_exit 0 $TT identify friction --log $F --inertia 0.01 --json
cp out.txt fref.json
expect_exit 0 $TT identify friction --log time_named.csv --inertia 0.01 --json
/usr/bin/python3 -c "import json,sys; a,b=(json.load(open(f))['joints'] for f in sys.argv[1:3]); assert a==b, 'time column named time gave another fit'" fref.json out.txt
# NaN rows in a friction log with qd and qdd logged: --nan drop and the fit goes on
awk 'BEGIN{n=0} /^#/ {print; next} { n++; if (n % 500 == 0) { split($0, c, ","); print c[1] "," c[2] ",nan," c[4] "," c[5] "," c[6] } else print }' $F > fholes.csv
expect_exit 3 $TT identify friction --log fholes.csv --inertia 0.01
expect_grep "non-finite value 'nan'" err.txt
expect_exit 0 $TT identify friction --log fholes.csv --inertia 0.01 --nan drop --json
expect_grep "\-\-nan drop: dropped" err.txt
/usr/bin/python3 - fref.json out.txt <<'PY'
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
ja, jb = a["joints"][0], b["joints"][0]
for side in ("positive", "negative"):
    for k in ("tau_c", "tau_s"):
        assert abs(ja[side][k] - jb[side][k]) <= 0.02 * abs(ja[side][k]), (side, k, ja[side][k], jb[side][k])
PY

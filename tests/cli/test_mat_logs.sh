# CLI integration test of MATLAB .mat logs (lib/core's CsvReader reads them for every --log).
# Sourced by run_one.sh: $TT is the binary, $SRC the source dir; runs in a temporary directory.
# data/actuator/f2_joint1.mat is f2_joint1.csv saved by Octave as the vectors time, tau_fw, tau.

# --- identify actuator: the same identified model from the .mat as from the CSV
expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.csv" --input-col tau_fw --output-col tau \
  --validate "$SRC/data/actuator/f2_joint1_validation.csv" --json
cp out.txt csv.json
expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.mat" --input-col tau_fw --output-col tau \
  --validate "$SRC/data/actuator/f2_joint1_validation.csv" --json
cp out.txt mat.json
/usr/bin/python3 - <<'PY'
import json, math
a, b = json.load(open("csv.json")), json.load(open("mat.json"))
assert a["log"].endswith("f2_joint1.csv") and b["log"].endswith("f2_joint1.mat"), (a["log"], b["log"])
del a["log"], b["log"]
count = 0
def same(x, y, path):
    global count
    if isinstance(x, dict):
        assert isinstance(y, dict) and x.keys() == y.keys(), path
        for k in x: same(x[k], y[k], path + "/" + k)
    elif isinstance(x, list):
        assert isinstance(y, list) and len(x) == len(y), path
        for i, (u, v) in enumerate(zip(x, y)): same(u, v, f"{path}/{i}")
    elif isinstance(x, float) and isinstance(y, (int, float)):
        assert math.isclose(x, y, rel_tol=1e-12, abs_tol=1e-300), (path, x, y)
        count += 1
    else:
        assert x == y, (path, x, y)
same(a, b, "")
assert count > 10, count
j = b["joints"][0]
assert j["samples"] == 15001 and j["delay_samples"] == 1, (j["samples"], j["delay_samples"])
PY

# --- human summary names the same model; --sample-time skips the time vector
expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.mat" --input-col tau_fw --output-col tau
expect_grep 'dead time     1 sample' out.txt
expect_exit 0 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.mat" --input-col tau_fw --output-col tau --sample-time 0.004

# --- bad .mat input: exit 3, naming the file (and the variables / columns)
expect_exit 3 "$TT" identify actuator --log "$SRC/data/actuator/f2_joint1.mat" --input-col tau_fw --output-col torque
expect_grep "f2_joint1.mat: no column named 'torque' (columns: time, tau_fw, tau)" err.txt
head -5 "$SRC/data/actuator/f2_joint1.csv" > text.mat
expect_exit 3 "$TT" identify actuator --log text.mat --input-col tau_fw --output-col tau
expect_grep 'text.mat: not a MATLAB MAT-file' err.txt
: > empty.MAT
expect_exit 3 "$TT" identify actuator --log empty.MAT --input-col tau_fw --output-col tau
expect_grep 'empty.MAT: empty file' err.txt
head -c 20000 "$SRC/data/actuator/f2_joint1.mat" > cut.mat
expect_exit 3 "$TT" identify actuator --log cut.mat --input-col tau_fw --output-col tau
expect_grep 'cut.mat' err.txt
expect_exit 3 "$TT" identify actuator --log missing.mat --input-col tau_fw --output-col tau
expect_grep 'missing.mat: cannot open file' err.txt
echo "MAT logs CLI: all checks passed"

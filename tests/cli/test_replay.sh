# CLI integration test of `teletune replay` (passivity observers, two-state logic and momentum
# observer offline on a log). Sourced by run_one.sh: $TT is the binary, $SRC the source dir;
# runs in a temporary directory.
LOG="$SRC/data/replay/teleop_log.csv"
TUNING="$SRC/data/replay/tuning.json"

# --- the example: summary, every output, exit 0 although the network was active
expect_exit 0 "$TT" replay --log "$LOG" --tuning "$TUNING" --profile H --slave-mass 1.2 --slave-damping 2.6 \
  -o series.csv --plot replay.png
expect_grep 'total energy E < -E0 (4.32)' out.txt
expect_grep 'H -> L' out.txt
expect_grep 'momentum observer' out.txt
expect_grep '^verdict: the network was active' out.txt
expect_grep '^t,E_m,E_s,E,trend,E_obs,trend_obs,E_stored,E_nc,trend_nc,E_in_m,E_out_m,E_in_s,E_out_s,W_m,W_s,' series.csv
expect_grep ',active,contact,profile,f_e_hat$' series.csv
[ "$(wc -l < series.csv)" = 5001 ] || { echo "FAIL: series rows"; wc -l series.csv; exit 1; }
test -s replay.png || { echo "FAIL: no plot"; exit 1; }
expect_exit 0 "$TT" replay --log "$LOG" --tuning "$TUNING" --plot replay.svg --no-two-state --observers total
test -s replay.svg || { echo "FAIL: no svg"; exit 1; }

# --- --json keys and values (d from design_delay, T from sample_time, the active episodes)
expect_exit 0 "$TT" replay --log "$LOG" --tuning "$TUNING" --profile H --slave-mass 1.2 --slave-damping 2.6 --json
cp out.txt replay.json
/usr/bin/python3 - <<'PY'
import json
j = json.load(open("replay.json"))
for k in ("log", "samples", "sample_time", "duration", "delay", "delay_samples", "config", "network_active",
          "energy_final", "detectors", "intervals", "two_state", "momentum", "units"):
    assert k in j, k
assert j["samples"] == 5000 and j["sample_time"] == 0.004 and j["delay"] == 0.2 and j["delay_samples"] == 50, j
assert j["network_active"] is True
assert set(j["detectors"]) == {"total", "total_trend", "slave_observer_trend", "non_conservative",
                               "non_conservative_trend", "two_sided_master", "two_sided_slave"}, j["detectors"].keys()
tot = j["detectors"]["total"]
for k in ("quantity", "active", "active_time", "first_active", "intervals", "min", "t_min"):
    assert k in tot, k
assert tot["active"] and 2.0 < tot["first_active"] < 3.0 and tot["min"] < -0.5, tot
# passive before the first contact (first impact at 1.40 s)
assert all(i["start"] > 1.4 for i in j["intervals"]), j["intervals"][:3]
assert all(set(i) == {"detector", "start", "end", "open", "min", "t_min"} for i in j["intervals"])
ts = j["two_state"]
assert ts["source"] == "slave" and ts["count"] == len(ts["switches"]) >= 2, ts
s0 = ts["switches"][0]
assert s0["from"] == "H" and s0["to"] == "L" and s0["contact"] and s0["trend"] < -0.05, s0
m = j["momentum"]
for k in ("slave_mass", "slave_damping", "gain", "settle_time", "samples", "rms_error", "rms_error_filtered",
          "max_abs_error", "rms_f_e"):
    assert k in m, k
assert m["rms_error"] < 0.5 * m["rms_f_e"], m
PY

# --- --fail-on-active: exit 4 on the active example, 0 on a passive log (the first second)
expect_exit 4 "$TT" replay --log "$LOG" --tuning "$TUNING" --fail-on-active
head -254 "$LOG" > passive.csv
expect_exit 0 "$TT" replay --log passive.csv --tuning "$TUNING" --fail-on-active --json
expect_grep '"network_active": false' out.txt

# --- the switches of the online two-state logic are reproduced from its own trace
expect_exit 0 "$TT" simulate "$SRC/data/scenarios/two_state.json" -o trace.csv
expect_exit 0 "$TT" replay --log trace.csv --x-m xm --v-m vm --f-h fh --x-s xs --v-s vs --f-e fe \
  --sample-time 0.004 --delay 1 -o replayed.csv --json
/usr/bin/python3 - <<'PY'
import csv
sim = list(csv.DictReader(open("trace.csv")))
rep = list(csv.DictReader(open("replayed.csv")))
assert len(sim) == len(rep) == 10000, (len(sim), len(rep))
bad = [k for k in range(len(sim)) if sim[k]["profile"] != rep[k]["profile"] or sim[k]["E_obs"] != rep[k]["E_obs"]]
assert not bad, bad[:5]
switches = sum(1 for k in range(1, len(sim)) if sim[k]["profile"] != sim[k - 1]["profile"])
assert switches >= 2, switches
PY

# --- bad input: missing column (exit 3, named with its option), irregular time (exit 3, line),
#     missing file, sample time disagreeing with the tuning file; no partial output
echo "previous" > keep.csv
expect_exit 3 "$TT" replay --log "$LOG" --f-e force -o keep.csv --plot keep.png
expect_grep "no column named 'force'" err.txt
expect_grep "set the column with --f-e" err.txt
grep -q '^previous$' keep.csv || { echo "FAIL: output overwritten on error"; exit 1; }
test ! -e keep.png || { echo "FAIL: plot written on error"; exit 1; }
expect_exit 3 "$TT" replay --log "$LOG" --slave-mass 1 --u-s tau -o new.csv
expect_grep "'tau'" err.txt
test ! -e new.csv || { echo "FAIL: partial output"; exit 1; }
awk -F, 'NR == 104 { $1 = $1 + 0.002 } { print }' OFS=, "$LOG" > irregular.csv
expect_exit 3 "$TT" replay --log irregular.csv -o new.csv
expect_grep "irregular.csv:104" err.txt
expect_grep "irregular sampling" err.txt
expect_grep "column 't'" err.txt
test ! -e new.csv || { echo "FAIL: partial output"; exit 1; }
ls new.csv.tmp-* 2>/dev/null && { echo "FAIL: temporary file left"; exit 1; }
awk -F, 'NR == 104 { $1 = 0 } { print }' OFS=, "$LOG" > backwards.csv
expect_exit 3 "$TT" replay --log backwards.csv
expect_grep "time does not increase" err.txt
expect_exit 3 "$TT" replay --log no_such_log.csv
expect_grep "no_such_log.csv" err.txt
expect_exit 3 "$TT" replay --log "$LOG" --sample-time 0.001
expect_grep "sample time 0.001 s" err.txt
printf '{"format": "teletune-tuning", "version": 1, "sample_time": 0.001}\n' > t1ms.json
expect_exit 3 "$TT" replay --log "$LOG" --tuning t1ms.json
expect_grep "t1ms.json" err.txt
printf 't,x_m,v_m,f_h,x_s,v_s,f_e\n0,0,0,0,0,0,0\n0.004,0,0,0,0,0,abc\n' > badcell.csv
expect_exit 3 "$TT" replay --log badcell.csv
expect_grep "badcell.csv:3" err.txt

# --- bad command line (exit 2, the option named)
expect_exit 2 "$TT" replay
expect_exit 2 "$TT" replay --log "$LOG" --observers total,foo
expect_grep "foo" err.txt
expect_exit 2 "$TT" replay --log "$LOG" --switch-on central
expect_grep "switch-on" err.txt
expect_exit 2 "$TT" replay --log "$LOG" --observers two_sided
expect_grep "switch-on" err.txt
expect_exit 2 "$TT" replay --log "$LOG" --delay -1
expect_grep "delay" err.txt
expect_exit 2 "$TT" replay --log "$LOG" --slave-mass 1 --momentum-gain 600
expect_grep "momentum-gain 600 times the sample time" err.txt
expect_exit 2 "$TT" replay --log "$LOG" --plot out.bmp
cp "$LOG" in.csv
expect_exit 2 "$TT" replay --log in.csv -o in.csv
cmp -s in.csv "$LOG" || { echo "FAIL: input overwritten"; exit 1; }

# CLI: zwidth — the Colgate-Brown number, JSON/CSV/plot outputs, --tuning actuator section, errors.
expect_exit 0 "$TT" zwidth --mass 0.1 --damping 1 --sample-time 0.001 --json --points 5
python3 - <<'PY'
import json
j = json.load(open("out.txt"))
assert abs(j["k_max_at_b0"] - 2000) < 1e-9 * 2000, j["k_max_at_b0"]
assert abs(j["b_max_at_k0"] - 1) < 1e-12, j["b_max_at_k0"]
assert 2003.3 < j["stability_k_max_at_b0"] < 2003.4, j["stability_k_max_at_b0"]
b = j["boundary"]
assert len(b) == 5 and all(abs(K - 2 * (1 - B) / 0.001) < 1e-6 for B, K in b), b
assert j["parameters"]["mass"] == 0.1 and j["parameters"]["criterion"] == "passivity"
assert j["units"]["k_max_at_b0"] == "N/m"
c = j["best_velocity_cutoff"]
assert c["at_range_bound"] is True and abs(c["k"] - 1000) < 1e-6
PY
# stability criterion, CSV and plot
expect_exit 0 "$TT" zwidth --mass 0.1 --damping 1 --sample-time 0.001 --criterion stability -o zw.csv --plot zw.png --points 7
head -1 zw.csv | grep -q '^B,K_max$'
[ "$(wc -l < zw.csv)" -eq 8 ]
[ -s zw.png ]
expect_grep 'k_max at B = 0       2003.33' out.txt
# one sample of computation delay: 2 b / (3 T)
expect_exit 0 "$TT" zwidth --mass 0.1 --damping 1 --sample-time 0.001 --compute-delay 1 --json
expect_grep '"k_max_at_b0": 666.66666666' out.txt
# dirty derivative: b_max at K = 0 is 2 b / (wc T)
expect_exit 0 "$TT" zwidth --mass 0.1 --damping 1 --sample-time 0.001 --velocity-cutoff 400 --json
expect_grep '"b_max_at_k0": 5' out.txt
expect_grep '"velocity": "dirty_derivative"' out.txt

# --tuning: the actuator section's filter and dead time at the file's sample time
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --ks-margin 0.9 -o t.json -q
python3 - <<'PY'
import json
t = json.load(open("t.json"))
T = t["sample_time"]
t["actuator"] = {"model": "first_order", "log_sample_time": T,
                 "joints": [{"joint": 1, "dead_time_s": T, "dead_time_samples": 1, "log_dead_time_samples": 1,
                             "numerator": [200.0], "denominator": [1.0, 200.0]}]}
json.dump(t, open("ta.json", "w"))
PY
expect_exit 0 "$TT" check-config ta.json
expect_exit 0 "$TT" zwidth --tuning ta.json --mass 1 --damping 2 --json
expect_grep '"actuator_dead_time_samples": 1' out.txt
expect_grep 'first_order of joint 1' out.txt
# the file's clock is the analysis clock
expect_exit 2 "$TT" zwidth --tuning ta.json --mass 1 --damping 2 --sample-time 0.00123
expect_grep 'differs from' err.txt
# no actuator section: exit 3 naming the file
expect_exit 3 "$TT" zwidth --tuning t.json --mass 1 --damping 2
expect_grep 't.json' err.txt

# bad command lines: exit 2, no output file
expect_exit 2 "$TT" zwidth --mass 0.1 --damping 1
expect_grep 'sample-time is required' err.txt
expect_exit 2 "$TT" zwidth --mass -1 --damping 1 --sample-time 0.001 -o bad.csv
expect_grep 'mass must be > 0' err.txt
[ ! -e bad.csv ]
expect_exit 2 "$TT" zwidth --mass 0.1 --damping 1 --sample-time 0.001 --criterion fast
expect_exit 2 "$TT" zwidth --mass 0.1 --damping 1 --sample-time 0.001 --plot z.bmp
[ ! -e z.bmp ]
expect_exit 2 "$TT" zwidth --mass 0.1 --damping 1 --sample-time 0.001 --cutoff-range 10:1

# CLI (issue 16): transparency --frd (CSV and MAT, the identify actuator format), the JSON echo
# (parameters, units) of the network commands, tune's w2 / w2_envelope / w2_objective, and zwidth's
# encoder quantisation (Abbott-Okamura closed form) with a decimal B grid.
SYS="$SRC/data/systems/thesis_sensitivity.json"
expect_exit 0 "$TT" transparency --system "$SYS" --points 50 --frd zt.csv --curve curve.csv --json
cp out.txt tr.json
expect_exit 0 "$TT" transparency --system "$SYS" --points 50 --frd zt.mat
python3 - <<'PY'
import csv, json, math
j = json.load(open("tr.json"))
assert j["model"] == "pff" and j["parameters"]["be"] == 100 and j["parameters"]["points"] == 50, j["parameters"]
assert j["units"]["ke"] == "N/m" and j["units"]["bm"] == "N s/m" and j["units"]["z_width"] == "decades"
rows = [r for r in csv.reader(l for l in open("zt.csv") if not l.startswith("#"))]
head, data = rows[0], rows[1:]
assert head[:5] == ["omega_rad_s", "real", "imag", "magnitude", "phase_deg"], head
assert "coherence" not in head and "Kt_real" in head and "Ze_imag" in head, head
curve = list(csv.DictReader(open("curve.csv")))
assert len(data) == len(curve) == 50
for r, c in zip(data, curve):
    d = dict(zip(head, map(float, r)))
    assert d["omega_rad_s"] == float(c["w"])
    zt = complex(d["real"], d["imag"])
    assert abs(abs(zt) - float(c["Zt_mag"])) <= 1e-12 * float(c["Zt_mag"]), (abs(zt), c["Zt_mag"])
    assert abs(abs(complex(d["Kt_real"], d["Kt_imag"])) - float(c["Kt_mag"])) <= 1e-12 * float(c["Kt_mag"])
try:
    import scipy.io
except ImportError:
    raise SystemExit(0)
s = scipy.io.loadmat("zt.mat")
w, resp, kt = s["frequency"].ravel(), s["response"].ravel(), s["Kt"].ravel()
assert float(s["Ts"].ravel()[0]) == 0.0 and "coherence" not in s
for k, r in enumerate(data):
    d = dict(zip(head, map(float, r)))
    assert w[k] == d["omega_rad_s"] and resp[k] == complex(d["real"], d["imag"]) and kt[k] == complex(d["Kt_real"], d["Kt_imag"])
PY
# JSON echo and units objects
expect_exit 0 "$TT" stability --system "$SYS" --json
python3 -c '
import json; j = json.load(open("out.txt"))
assert isinstance(j["units"], dict) and j["units"]["w2"] == "rad/s" and j["units"]["delay"] == "s"
assert j["parameters"]["kf"] == 0.3'
expect_exit 0 "$TT" passivity --bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 1 --delay 0 --json
python3 -c '
import json; j = json.load(open("out.txt"))
assert j["parameters"]["b0"] == 1 and j["units"]["b0"] == "N s/m", j'
expect_exit 0 "$TT" margin --bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0.3 --band 5 --json
python3 -c '
import json; j = json.load(open("out.txt"))
assert j["parameters"]["band"] == 5 and j["units"]["delay_margin"] == "s" and "delay" not in j["units"]'
# tune: w2 is the actual band end (the verdict's), w2_objective the optimised value
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --objective envelope --json -q
python3 -c '
import json; j = json.load(open("out.txt"))
assert j["w2"] == j["verdict"]["actual"]["w2"], (j["w2"], j["verdict"]["actual"]["w2"])
assert j["w2_objective"] == j["w2_envelope"] and j["w2"] >= j["w2_envelope"]
assert j["parameters"]["delay"] == 0.1 and j["parameters"]["objective"] == "envelope" and j["units"]["w2"] == "rad/s"'
# zwidth: quantisation DELTA = 1e-5 m/count, fc = 0.008 N: k_max_at_b0 = min(2b/T, 2 fc/DELTA) = 1600
expect_exit 0 "$TT" zwidth --mass 0.1 --damping 1 --sample-time 0.001 --quantum 1e-5 --coulomb 0.008 --b-max 1 --points 11 --json
python3 -c '
import json; j = json.load(open("out.txt"))
assert abs(j["k_max_at_b0"] - 1600) < 1e-9 * 1600, j["k_max_at_b0"]
assert j["parameters"]["quantum"] == 1e-5 and j["units"]["quantum"] == "m per count"
b = j["boundary"]
assert [B for B, K in b] == [i / 10 for i in range(11)], b
assert all(abs(K - max(0, min(2 * (1 - B) / 0.001, 1600 - 2 * B / 0.001))) < 1e-6 * 2000 for B, K in b), b'
expect_grep '"quantum": 1e-05' out.txt
! grep -q '0000000000000' out.txt || { echo "FAIL: float noise in the boundary"; exit 1; }
# without Coulomb friction no stiffness is passive with quantisation: exit 4
expect_exit 4 "$TT" zwidth --mass 0.1 --damping 1 --sample-time 0.001 --quantum 1e-5 --json

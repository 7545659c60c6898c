#!/usr/bin/python3
"""Cut and convert the public real robot logs shipped under data/real/ (see data/real/README.md).

Run with the original files fetched from their repositories (commits in the READMEs):

  convert-real-logs.py tiago EFFORT.csv POSITION.csv VELOCITY.csv OUTDIR
      figaroh-examples examples/tiago/data/identification/dynamic/tiago_{effort,position,velocity}.csv
      -> OUTDIR/arm1_fit.csv (t < 37 s) and OUTDIR/arm1_validation.csv (t >= 37 s):
         time [s], q [rad], qd [rad/s], tau [N m] of joint arm_1 (values as published, not rounded)
  convert-real-logs.py bam OUTDIR NAME=LOG.json ...
      Rhoban/bam bam/data.bak/raw/<date>.json (commit af22604) -> OUTDIR/NAME.csv:
         time [s], goal_position [rad], position [rad], speed [rad/s], load [register, signed 16 bit], torque_enable [0/1]

Only the standard library; time stamps are kept as logged (no resampling, no filtering).
"""
import csv
import json
import sys

CUT_S = 37.0  # TIAGo: arm_1 is at rest near its upper turning point (q ~ 1.21 rad) at about 37 s


def read_csv(path):
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r]
    return rows[0], rows[1:]


def column(header, name):
    for i, h in enumerate(header):
        if h.strip().lstrip("-").strip() == name:
            return i
    raise SystemExit(f"{name}: no such column in {header}")


def tiago(effort, position, velocity, outdir):
    he, e = read_csv(effort)
    hp, p = read_csv(position)
    hv, v = read_csv(velocity)
    if not (len(e) == len(p) == len(v)):
        raise SystemExit("the three TIAGo files have different lengths")
    ie, ip, iv = column(he, "arm_1_joint_effort"), column(hp, "arm_1_joint_position"), column(hv, "arm_1_joint_velocity")
    fit = open(f"{outdir}/arm1_fit.csv", "w", newline="")
    val = open(f"{outdir}/arm1_validation.csv", "w", newline="")
    for f in (fit, val):
        f.write("# TIAGo arm_1_joint (shoulder, vertical axis), figaroh-examples tiago_{position,velocity,effort}.csv\n")
        f.write("time,q,qd,tau\n")
    for a, b, c in zip(e, p, v):
        if not (a[0] == b[0] == c[0]):
            raise SystemExit(f"time stamps differ: {a[0]} {b[0]} {c[0]}")
        out = fit if float(a[0]) < CUT_S else val
        out.write(f"{a[0]},{b[ip]},{c[iv]},{a[ie]}\n")
    fit.close()
    val.close()


def signed16(v):
    """The servo's present-load register as the signed 16-bit value it is (65527 -> -9)."""
    return v - 65536 if v >= 32768 else v


def bam(outdir, specs):
    for spec in specs:
        name, path = spec.split("=", 1)
        with open(path) as f:
            d = json.load(f)
        with open(f"{outdir}/{name}.csv", "w", newline="") as f:
            f.write(f"# Rhoban/bam {path.split('/')[-1]}: motor {d['motor']}, trajectory {d['trajectory']}, "
                    f"kp {d['kp']}, pendulum mass {d['mass']} kg, length {d['length']} m, vin {d['vin']} V\n")
            f.write("time,goal_position,position,speed,load,torque_enable\n")
            for x in d["entries"]:
                f.write(f"{x['timestamp']!r},{x['goal_position']!r},{x['position']!r},{x['speed']!r},"
                        f"{signed16(x['load'])},{int(bool(x['torque_enable']))}\n")


if __name__ == "__main__":
    if len(sys.argv) == 6 and sys.argv[1] == "tiago":
        tiago(*sys.argv[2:6])
    elif len(sys.argv) >= 4 and sys.argv[1] == "bam":
        bam(sys.argv[2], sys.argv[3:])
    else:
        raise SystemExit(__doc__)

"""The module's results are the CLI's --json dicts: each call against the executable's output."""
import os
import shutil

import numpy as np
import pytest

import teletune
from conftest import cli, cli_json

PFF = dict(bm=4, ms=1, bs=10, ks=20, kp=1, kf=0.3, delay=0.1)


def argv(d):
    out = []
    for k, v in d.items():
        out += ["--" + k.replace("_", "-"), str(v)]
    return out


@pytest.mark.parametrize("command,extra", [
    ("stability", {}),
    ("transparency", {"be": 50, "ke": 1e4}),
    ("passivity", {}),
])
def test_network_commands_equal_cli(command, extra):
    kw = dict(PFF, **extra)
    rc, expected = cli_json(command, *argv(kw))
    assert getattr(teletune, command)(**kw) == expected


def test_negative_verdict_is_a_result_equal_to_cli():
    # A delay of 1 s with these gains is unstable from w = 0: exit 4, and the dict says why.
    kw = dict(PFF, delay=1.0, ks=2000)
    rc, expected = cli_json("stability", *argv(kw))
    assert rc == 4
    got = teletune.stability(**kw)
    assert got == expected
    assert got["early_crossing"] or got["band"] == "empty" or got["w1"] > 0


def test_margin_equal_cli():
    kw = {k: v for k, v in PFF.items() if k != "delay"}
    rc, expected = cli_json("margin", *argv(kw))
    assert teletune.margin(**kw) == expected


def without_wall_time(d):
    """Drops optimisation.seconds (the wall time of the run; everything else must be identical)."""
    d = dict(d, optimisation=dict(d["optimisation"]))
    assert d["optimisation"].pop("seconds") >= 0
    return d


def test_tune_and_check_config_equal_cli(tmp_path):
    kw = dict(kp=1, kf=0.3, delay=0.1, global_evals=200, global_evals_min=100)
    rc, expected = cli_json("tune", *argv(kw), "-q")
    got = teletune.tune(quiet=True, **kw)
    assert without_wall_time(got) == without_wall_time(expected)
    # The tuning file written in-process is the CLI's, byte for byte apart from provenance.
    teletune.tune(quiet=True, out=tmp_path / "py.json", **kw)
    assert cli("tune", *argv(kw), "-q", "-o", tmp_path / "cli.json")[0] == 0
    rc, expected = cli_json("check-config", tmp_path / "cli.json")
    got = teletune.check_config(tmp_path / "cli.json")
    assert got == expected and rc == 0
    a, b = teletune.check_config(tmp_path / "py.json"), expected
    assert {k: v for k, v in a.items() if k != "file"} == {k: v for k, v in b.items() if k != "file"}


def strip_files(d):
    """Drops what names the input file (its path and hash): the rest must be identical."""
    if isinstance(d, dict):
        return {k: strip_files(v) for k, v in d.items()
                if k not in ("file", "log", "sha256", "input_sha256", "inputs", "provenance", "command_line")}
    if isinstance(d, list):
        return [strip_files(x) for x in d]
    return d


def read_log(path):
    with open(path) as f:
        lines = [ln for ln in f if not ln.startswith("#")]
    header = lines[0].strip().split(",")
    data = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
    return {h: data[:, i] for i, h in enumerate(header)}


def test_identify_actuator_file_and_arrays_equal_cli(src):
    log = os.path.join(src, "data", "actuator", "f1_joint1.csv")
    kw = dict(input_col="tau_fw", output_col="tau")
    rc, expected = cli_json("identify", "actuator", "--log", log, *argv(kw))
    assert rc == 0
    assert teletune.identify_actuator(log, **kw) == expected
    # From numpy arrays (a temporary CSV at 17 digits: the same doubles, so the same fit).
    got = teletune.identify_actuator(read_log(log), **kw)
    assert strip_files(got) == strip_files(expected)


def test_identify_friction_equal_cli(src):
    log = os.path.join(src, "data", "friction", "torque_arm.csv")
    kw = dict(joints=1, q="q_{i}", qd="qd_{i}", qdd="qdd_{i}", tau="tau_{i}", inertia=0.137085)
    rc, expected = cli_json("identify", "friction", "--log", log, *argv(kw))
    assert rc == 0
    assert teletune.identify_friction(log, **kw) == expected

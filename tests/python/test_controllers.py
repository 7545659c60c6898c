"""The runtime controllers of a tuning file (tuning_file::build_controllers) stepped from Python."""
import json
import math

import pytest

import teletune

TUNE = dict(kp=1, kf=0.3, delay=0.1, global_evals=200, global_evals_min=100, quiet=True)


@pytest.fixture(scope="module")
def tuning(tmp_path_factory):
    d = tmp_path_factory.mktemp("ctl")
    teletune.tune(out=d / "t.json", **TUNE)
    rc, out, err = teletune.run("smc-gains", "--tuning", d / "t.json", "-o", d / "s.json", "--m-hat", "1.2",
                                "--b-hat", "2.6", "--zeta-min", "0.8", "--zeta-max", "1.25", "-q")
    assert rc == 0, err
    return d / "s.json"


def test_targets_are_the_files(tuning):
    doc = json.loads(tuning.read_text())
    for profile in ("L", "H"):
        c = teletune.load_controllers(tuning, slave_profile=profile)
        p = doc["profiles"][profile]
        assert c.slave.target() == (p["ms"], p["bs"], p["ks"])
        m = doc["master"]
        assert c.master.target() == (m["mm"], m["bm"], m["km"])


def test_step_nan_contract_and_reset(tuning):
    c = teletune.load_controllers(tuning)
    xs = [(0.01 * k, 0.1, 1.0, 0.5) for k in range(50)]
    f1 = []
    for x in xs:
        assert c.master.step(*x) in (teletune.StepStatus.ok, teletune.StepStatus.saturated)
        f1.append(c.master.force())
    assert all(math.isfinite(f) for f in f1) and any(f != 0 for f in f1)
    # NaN input: the safe zero command, state untouched (the next valid sample continues).
    assert c.master.step(math.nan, 0, 0, 0) == teletune.StepStatus.non_finite_input
    assert c.master.force() == 0.0
    c.master.reset()
    f2 = []
    for x in xs:
        c.master.step(*x)
        f2.append(c.master.force())
    assert f2 == f1  # reset returns the controller to its initial state: the same commands
    # A fresh load of the same file gives the same commands (no hidden state in the module).
    d = teletune.load_controllers(tuning)
    f3 = []
    for x in xs:
        d.master.step(*x)
        f3.append(d.master.force())
    assert f3 == f1


def test_scheduler_retargets_slave(tuning):
    c = teletune.load_controllers(tuning, slave_profile="H", scheduler_mode="fixed")
    doc = json.loads(tuning.read_text())
    st = c.scheduler.step(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, slave=c.slave)
    assert st == teletune.StepStatus.ok
    H = doc["profiles"]["H"]
    assert c.scheduler.target() == (H["ms"], H["bs"], H["ks"])
    assert c.slave.step(0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.0) in (teletune.StepStatus.ok, teletune.StepStatus.saturated)
    assert math.isfinite(c.slave.force())
    assert c.passivity.step(1.0, 0.1, 0.5, 0.1) == teletune.StepStatus.ok


def test_gate_and_errors(tuning, tmp_path):
    doc = json.loads(tuning.read_text())
    doc["profiles"]["L"]["ks"] = doc["profiles"]["L"]["ks"] * 1e3  # far past the stability bound
    bad = tmp_path / "unstable.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(teletune.NegativeVerdict) as e:
        teletune.load_controllers(bad)
    assert e.value.code == 4 and "unstable.json" in str(e.value)
    assert teletune.load_controllers(bad, unchecked=True).slave is not None
    with pytest.raises(teletune.UsageError):
        teletune.load_controllers(tuning, slave_profile="X")
    (tmp_path / "broken.json").write_text("{")
    with pytest.raises(teletune.InputError):
        teletune.load_controllers(tmp_path / "broken.json")


def test_friction_feed_forward_with_velocity_lag(tuning, tmp_path):
    # A friction section with frictional memory: step() is the static curve (B.4) at the velocity
    # through the lag v <- a v + (1 - a) qd, a = exp(-T / T_L), written out here independently.
    doc = json.loads(tuning.read_text())
    pos = dict(kappa=0.02, tau_c=0.14, tau_s=0.17, alpha=4.0, eta=0.0)
    neg = dict(kappa=0.025, tau_c=-0.10, tau_s=-0.19, alpha=4.0, eta=0.0)
    doc["friction"] = {"model": "B.7", "joints": [{"joint": 1, "positive": pos, "negative": neg, "q_o": 0,
                                                    "qd_threshold": 0.0, "velocity_lag": {"time_constant": 0.03}}]}
    path = tmp_path / "lag.json"
    path.write_text(json.dumps(doc))
    f = teletune.load_controllers(path).friction[0]
    assert f.memory_time == 0.03
    T = doc["sample_time"]
    a = math.exp(-T / 0.03)

    def curve(qd):
        s = pos if qd >= 0 else neg
        return s["tau_c"] + (s["tau_s"] - s["tau_c"]) * math.exp(-s["alpha"] * abs(qd)) + s["kappa"] * qd

    v = None
    for k in range(300):
        qd = math.sin(0.05 * k)
        v = qd if v is None else a * v + (1 - a) * qd
        assert f.step(0.0, qd) == pytest.approx(curve(v), abs=1e-12)
        assert f.torque(0.0, qd) == pytest.approx(curve(qd), abs=1e-12)  # the curve without the lag
    assert f.step(math.nan, 0.5) == 0.0  # non-finite input: no feed-forward
    f.reset()
    assert f.step(0.0, 0.7) == pytest.approx(curve(0.7), abs=1e-12)  # primed again by the first sample

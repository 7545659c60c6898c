"""Vectorised calls (numpy arguments, looped in C++) equal the loop of scalar calls."""
import numpy as np
import pytest

import teletune

PFF = dict(bm=4, ms=1, ks=20, kp=1, kf=0.3)


def as_number(v):
    return np.inf if v is None else v


def test_stability_broadcast_equals_loop():
    bs = np.array([1.0, 10.0, 100.0])
    delay = np.array([[0.01], [0.1]])
    got = teletune.stability(bs=bs, delay=delay, **PFF)
    assert got["w2"].shape == (2, 3)
    assert got["parameters.bs"].shape == (2, 3)
    for i in range(2):
        for j in range(3):
            one = teletune.stability(bs=bs[j], delay=delay[i, 0], **PFF)
            for key in ("w1", "w2", "ks_bound", "band_width"):
                assert got[key][i, j] == as_number(one[key]), key
            assert got["band"][i, j] == one["band"]
            assert bool(got["early_crossing"][i, j]) == one["early_crossing"]
            assert got["parameters.delay"][i, j] == one["parameters"]["delay"]
    assert got["early_crossing"].dtype == bool and got["w2"].dtype == float


def test_margin_vectorised_equals_loop():
    ks = np.array([5.0, 20.0, 80.0])
    got = teletune.margin(ks=ks, bm=4, ms=1, bs=10, kp=1, kf=0.3)
    for j, k in enumerate(ks):
        one = teletune.margin(ks=k, bm=4, ms=1, bs=10, kp=1, kf=0.3)
        for key, v in one.items():
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                assert got[key][j] == v, key


def test_error_names_the_element():
    with pytest.raises(teletune.UsageError) as e:
        teletune.stability(bs=np.array([10.0, -1.0]), delay=0.1, **PFF)
    assert e.value.code == 2
    assert "(1,)" in str(e.value) and "bs=-1.0" in str(e.value)


def test_transparency_vectorised_equals_loop():
    ke = np.array([1e3, 1e5])
    got = teletune.transparency(ke=ke, bs=10, delay=0.1, **PFF)
    for j, k in enumerate(ke):
        one = teletune.transparency(ke=k, bs=10, delay=0.1, **PFF)
        flat = {}
        def walk(d, p=""):
            for kk, v in d.items():
                if isinstance(v, dict):
                    walk(v, p + kk + ".")
                elif not isinstance(v, list):
                    flat[p + kk] = v
        walk(one)
        assert set(flat) == set(got)
        for kk, v in flat.items():
            if isinstance(v, bool) or isinstance(v, str):
                assert got[kk][j] == v, kk
            else:
                assert got[kk][j] == as_number(v), kk

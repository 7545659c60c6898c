"""teletune.sweep: the CLI's CSV as arrays, whole and sharded over a Dask LocalCluster of two
worker processes (identical arrays)."""
import csv
import io

import numpy as np
import pytest

import teletune
from conftest import cli

VARY = {"bs": (1, 100, 7, "log"), "delay": (0.01, 1, 5)}
FIXED = {"bm": 4, "ms": 1, "ks": 20, "kp": 1, "kf": 0.3}


def cli_columns():
    """The CLI's CSV read with Python's csv module (an independent parser)."""
    rc, out, err = cli("sweep", "--vary", "bs=1:100:7:log", "--vary", "delay=0.01:1:5",
                       *[a for k, v in FIXED.items() for a in ("--" + k, str(v))], "--quiet")
    assert rc == 0, err
    rows = list(csv.reader(io.StringIO(out)))
    header, rows = rows[0], rows[1:]
    return {h: [r[i] for r in rows] for i, h in enumerate(header)}


def same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].dtype == b[k].dtype, k
        if a[k].dtype == float:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)
        else:
            assert list(a[k]) == list(b[k]), k


def test_sweep_equals_cli_csv():
    got = teletune.sweep(vary=VARY, fixed=FIXED)
    ref = cli_columns()
    assert list(got) == list(ref)
    assert len(got["w2"]) == 35
    for k, cells in ref.items():
        for x, c in zip(got[k], cells):
            if got[k].dtype == float:
                assert x == (float(c) if c else np.inf), k
            elif c in ("true", "false"):
                assert bool(x) == (c == "true"), k
            elif c == "":
                assert x is None, k
            else:
                assert x == c, k
    assert got["stable_from_zero"].dtype == bool


def test_sweep_shards_concatenate(monkeypatch):
    # Uneven shards (35 points in 4) concatenated in order: the whole sweep.
    class SerialClient:  # the two calls of a Client that sweep uses, run here
        def scheduler_info(self):
            return {"workers": {"a": {}}}

        def map(self, f, *its, pure=False):
            return [f(*a) for a in zip(*its)]

        def gather(self, fs):
            return fs
    same(teletune.sweep(vary=VARY, fixed=FIXED, client=SerialClient(), shards=4),
         teletune.sweep(vary=VARY, fixed=FIXED))


def test_sweep_on_dask_local_cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        got = teletune.sweep(vary=VARY, fixed=FIXED, client=client)
        with pytest.raises(teletune.UsageError) as e:  # a worker's error reaches the caller typed
            teletune.sweep(vary={"bs": (1, 100, 3)}, fixed=dict(FIXED, kp=-1), client=client)
        assert e.value.code == 2
    same(got, teletune.sweep(vary=VARY, fixed=FIXED))

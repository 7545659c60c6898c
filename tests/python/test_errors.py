"""Exit codes map to teletune.Error subclasses carrying the code and the CLI's message."""
import pickle

import pytest

import teletune
from conftest import cli


def test_bad_option_is_usage_error_with_cli_message():
    rc, out, err = cli("stability", "--bm", "4", "--sytem", "x", "--json")
    with pytest.raises(teletune.UsageError) as e:
        teletune.stability(bm=4, sytem="x")
    assert rc == 2 and e.value.code == 2
    assert e.value.message == err
    assert "did you mean --system" in str(e.value)
    assert isinstance(e.value, ValueError)


def test_bad_file_is_input_error(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{ not json")
    rc, out, err = cli("check-config", bad, "--json")
    with pytest.raises(teletune.InputError) as e:
        teletune.check_config(bad)
    assert rc == 3 and e.value.code == 3 and e.value.message == err


def test_missing_required_option():
    with pytest.raises(teletune.UsageError) as e:
        teletune.tune(kf=0.3, delay=0.1)
    assert "--kp" in str(e.value)


def test_error_pickles():  # raised in a Dask worker, re-raised by the client
    e = teletune.InputError(3, "x.json: bad")
    f = pickle.loads(pickle.dumps(e))
    assert type(f) is teletune.InputError and f.code == 3 and f.message == "x.json: bad"


def test_run_returns_code_and_streams():
    rc, out, err = teletune.run("--version")
    rc2, out2, err2 = cli("--version")
    assert rc == rc2 == 0 and out.decode() == out2


def test_in_process_call_installs_no_signal_handler():
    # The executable's interrupt watchdog (sigaction on SIGINT/SIGTERM) is main()'s only: a call
    # from Python leaves the interpreter's handlers as they were.
    import ctypes
    import signal
    libc = ctypes.CDLL(None)
    libc.signal.restype = ctypes.c_void_p
    libc.signal.argtypes = [ctypes.c_int, ctypes.c_void_p]
    before = libc.signal(signal.SIGTERM, None)  # None = SIG_DFL; returns the handler it replaces
    libc.signal(signal.SIGTERM, before)
    teletune.stability(bm=4, ms=1, bs=10, ks=20, kp=1, kf=0.3, delay=0.1)
    after = libc.signal(signal.SIGTERM, before)
    assert after == before
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler

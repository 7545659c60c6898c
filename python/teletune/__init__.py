"""teletune from Python: the CLI's commands in-process, and the runtime controllers.

Keyword arguments are the CLI's options (``bm_max=4`` is ``--bm-max 4``; ``True`` gives a flag,
``False``/``None`` leaves the option out, a tuple or list is joined with ':' as in ``band=(0.1, 10)``).
Results are the dicts of the command's ``--json`` (the same command code runs: teletune._core calls
``teletune::cli::run``). A negative verdict (exit 4, e.g. an unstable system) is a result: the dict
says why. Any other non-zero exit raises a subclass of :class:`teletune.Error` carrying ``code`` and
the CLI's message.

Vectorised: when a numeric argument of :func:`stability`, :func:`transparency` or :func:`margin`
is a numpy array, the arguments are broadcast and the command runs once per element in C++; the
result is a dict of numpy arrays of the broadcast shape, one per scalar field of the JSON (nested
objects flattened as ``"parameters.bm"``; a null number, the CLI's infinite, is ``inf``).
"""
import os
import sys

from . import _core

# The import is light (issue 17): _core has the light commands (stability, transparency, passivity,
# sweep, margin); the other commands and plotting (Ceres, NLopt, FFTW, KDL, PLplot) are in
# _commands, the runtime controllers in _controllers, each imported by the first call that needs
# it; numpy is imported by the functions that return or take arrays (a numpy argument means numpy
# is already imported).


def __getattr__(name):  # Controllers, StepStatus: from _controllers on first use
    if name in ("Controllers", "StepStatus"):
        from . import _controllers
        return getattr(_controllers, name)
    raise AttributeError(f"module 'teletune' has no attribute '{name}'")

__all__ = [
    "Error", "ComputationError", "UsageError", "InputError", "NegativeVerdict", "Interrupted",
    "run", "stability", "transparency", "passivity", "margin", "sweep", "tune", "check_config",
    "identify_actuator", "identify_friction", "load_controllers", "Controllers", "StepStatus",
]


class Error(Exception):
    """A teletune command failed: ``code`` is its exit code, ``message`` what it wrote on stderr."""

    def __init__(self, code, message):
        super().__init__(message.strip() or f"teletune exited with {code}")
        self.code = code
        self.message = message

    def __reduce__(self):  # picklable (raised in a Dask worker, re-raised by the client)
        return (self.__class__, (self.code, self.message))


class ComputationError(Error):
    """Exit 1: numerical failure (no convergence, singular problem)."""


class UsageError(Error, ValueError):
    """Exit 2: bad command line (unknown option, bad or out-of-range value)."""


class InputError(Error):
    """Exit 3: bad file content (CSV, JSON)."""


class NegativeVerdict(Error):
    """Exit 4 without a result: ran correctly, the verdict is negative (e.g. an unstable tuning file)."""


class Interrupted(Error):
    """Exit 128 + N: interrupted by signal N."""


_BY_CODE = {1: ComputationError, 2: UsageError, 3: InputError, 4: NegativeVerdict}


def _error(code, message):
    cls = _BY_CODE.get(code, Interrupted if code >= 128 else Error)
    return cls(code, message)


def _raise(code, message):  # called by _controllers
    raise _error(code, message)


def _numpy():
    """numpy if it is imported (else no argument can be a numpy object)."""
    return sys.modules.get("numpy")


def _value(v):
    np = _numpy()
    if isinstance(v, bool) or (np is not None and isinstance(v, np.bool_)):
        raise TypeError("a boolean is a flag, not a value")
    if isinstance(v, float) or (np is not None and isinstance(v, np.floating)):
        return repr(float(v))  # shortest round trip: the CLI parses the same double
    if isinstance(v, int) or (np is not None and isinstance(v, np.integer)):
        return str(int(v))
    if isinstance(v, (tuple, list)):
        return ":".join(_value(x) for x in v)
    return os.fspath(v) if isinstance(v, os.PathLike) else str(v)


def _option(name):
    return "--" + name.rstrip("_").replace("_", "-")


def _argv(command, kwargs):
    args = list(command)
    for k, v in kwargs.items():
        if v is None or v is False:
            continue
        if v is True:
            args.append(_option(k))
        else:
            args += [_option(k), _value(v)]
    return args


def _run(args):
    """(exit code, stdout bytes, stderr text) of ``teletune args...`` in-process, in _core or, for a
    command it does not have, in _commands. Ctrl-C stops the command at its next check and raises
    KeyboardInterrupt (no output file is left)."""
    if _core.needs_commands(args):
        from . import _commands
        return _commands.run(args)
    return _core.run(args)


def run(*args):
    """Runs ``teletune args...`` in-process; returns (exit code, stdout bytes, stderr text)."""
    return _run([os.fspath(a) if isinstance(a, os.PathLike) else str(a) for a in args])


def _json(command, kwargs):
    import json
    rc, out, err = _run(_argv(command, kwargs) + ["--json"])
    if rc != 0 and not (rc == 4 and out.strip()):
        raise _error(rc, err)
    return json.loads(out)


def _vectorised(command, kwargs):
    np = _numpy()
    arrays = {k: v for k, v in kwargs.items() if np is not None and isinstance(v, np.ndarray)}
    if not arrays:
        return _json(command, kwargs)
    if kwargs.get("plot") not in (None, False):
        raise UsageError(2, f"{command[0]}: plot is not vectorised (one call per plot)")
    scalars = {k: v for k, v in kwargs.items() if k not in arrays}
    names = list(arrays)
    bc = np.broadcast_arrays(*[np.asarray(arrays[k], dtype=float) for k in names])
    shape = bc[0].shape
    values = np.stack([b.reshape(-1) for b in bc], axis=1) if bc[0].size else np.zeros((0, len(names)))
    cols, failure = _core.run_json_grid(_argv(command, scalars) + ["--json"], [_option(k) for k in names], values)
    if failure is not None:
        i, rc, err = failure
        at = ", ".join(f"{k}={values[i, j]!r}" for j, k in enumerate(names))
        raise _error(rc, f"at element {np.unravel_index(i, shape) if shape else ()} ({at}): {err}")
    return {k: v.reshape(shape) for k, v in cols.items()}


def stability(**kwargs):
    """``teletune stability --json``: the absolute stability band (e.g. bm, ms, bs, ks, kp, kf, delay)."""
    return _vectorised(["stability"], kwargs)


def transparency(**kwargs):
    """``teletune transparency --json``: transmitted impedance, force fidelity, Z-width."""
    return _vectorised(["transparency"], kwargs)


def passivity(**kwargs):
    """``teletune passivity --json``."""
    return _vectorised(["passivity"], kwargs)


def margin(**kwargs):
    """``teletune margin --json``: the delay margin."""
    return _vectorised(["margin"], kwargs)


def tune(**kwargs):
    """``teletune tune --json`` (``out="tuning.json"`` also writes the tuning file)."""
    return _json(["tune"], kwargs)


def check_config(file, **kwargs):
    """``teletune check-config FILE --json``: the tuning file's validation and stability re-check."""
    return _json(["check-config", os.fspath(file)], kwargs)


def _with_log(command, log, kwargs):
    """Runs a command reading --log from a file, or from a mapping of column name -> 1-D array
    written to a temporary CSV (17 significant digits: every double read back exactly)."""
    if isinstance(log, (str, os.PathLike)):
        return _json(command, dict(log=log, **kwargs))
    import tempfile

    import numpy as np
    cols = {str(k): np.asarray(v, dtype=float).reshape(-1) for k, v in dict(log).items()}
    n = {len(v) for v in cols.values()}
    if len(n) != 1:
        raise UsageError(2, f"log: the columns have different lengths {sorted(n)}")
    with tempfile.TemporaryDirectory(prefix="teletune-") as d:
        path = os.path.join(d, "log.csv")
        np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",", fmt="%.17g",
                   header=",".join(cols), comments="")
        return _json(command, dict(log=path, **kwargs))


def identify_actuator(log, **kwargs):
    """``teletune identify actuator --json``; ``log`` is a CSV/.mat path or a dict of numpy columns
    (e.g. ``{"t": t, "tau_fw": u, "tau": y}`` with ``input_col="tau_fw", output_col="tau"``)."""
    return _with_log(["identify", "actuator"], log, kwargs)


def identify_friction(log, **kwargs):
    """``teletune identify friction --json``; ``log`` is a path or a dict of numpy columns."""
    return _with_log(["identify", "friction"], log, kwargs)


def load_controllers(path, slave_profile="L", unchecked=False, scheduler_mode="two_state",
                     scheduler_observer="slave_received", energy_trend_tau=1.0, contact_force=0.5,
                     contact_release_time=1.0):
    """The runtime controllers a tuning file configures (tuning_file::build_controllers): ``master``,
    ``slave`` (None without an "smc" entry), ``scheduler``, ``passivity`` and ``friction``, each with
    a scalar ``step(...)``. The file passes the stability gate of ``load_tuning`` unless ``unchecked``
    (NegativeVerdict otherwise; InputError for a bad file)."""
    from . import _controllers
    return _controllers.load_controllers(os.fspath(path), slave_profile, unchecked, scheduler_mode,
                                         scheduler_observer, energy_trend_tau, contact_force, contact_release_time)


from ._sweep import sweep  # noqa: E402

"""teletune.sweep: the CLI's sweep, whole or in shards over a Dask cluster."""
from . import _core


def _vary(name, spec):
    if isinstance(spec, str):
        return f"{name}={spec}"
    from . import _value
    return f"{name}=" + ":".join(_value(x) for x in spec)


def _sweep_args(vary, fixed, kwargs):
    from . import _argv
    if not vary:
        from . import UsageError
        raise UsageError(2, "sweep: vary is empty (a dict NAME: (START, STOP, COUNT[, 'log']))")
    args = ["sweep"]
    for name, spec in vary.items():
        args += ["--vary", _vary(name, spec)]
    return _argv(args, dict(fixed or {}, **kwargs)) + ["--format", "csv", "--quiet"]


def _shard(args, k, n):
    """One shard's CSV text (the CLI's --shard K/N): run in a Dask worker."""
    from . import _run
    rc, out, err = _run(args + ["--shard", f"{k}/{n}"])
    if rc != 0:
        from . import _error
        raise _error(rc, err)
    return out


def sweep(vary, fixed=None, client=None, shards=None, **kwargs):
    """``teletune sweep``: a dict of numpy arrays, one per column of the CLI's CSV (numbers float64
    with an empty cell, the CLI's infinite, as inf; true/false bool, or an object array with None
    where the CLI leaves the cell empty; band as str objects), rows in the CLI's order.

    vary: {NAME: (START, STOP, COUNT[, "log"]) or "START:STOP:COUNT[:log]"} (the --vary options);
    fixed: the other system options ({"bm": 4, ...}, or system="file.json"); kwargs: further
    options (threads=...). client: a dask.distributed.Client: the grid is split into `shards`
    parts (default 4 per worker) by the CLI's --shard K/N, mapped over the cluster and
    concatenated: the same arrays as client=None.
    """
    args = _sweep_args(vary, fixed, kwargs)
    if client is None:
        text = _shard(args, 1, 1)
    else:
        n = shards or 4 * max(1, len(client.scheduler_info()["workers"]))
        futures = client.map(_shard, [args] * n, range(1, n + 1), [n] * n, pure=False)
        text = b"".join(client.gather(futures))
    return _core.csv_columns(text)

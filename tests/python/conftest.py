"""Shared helpers: the built CLI (TELETUNE_CLI) run as a process, to compare the module with."""
import json
import os
import subprocess

import pytest

CLI = os.environ.get("TELETUNE_CLI", "teletune")
SRC = os.environ.get("TELETUNE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))


def cli(*args):
    p = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def cli_json(*args):
    rc, out, err = cli(*args, "--json")
    assert out.strip(), f"no JSON (exit {rc}): {err}"
    return rc, json.loads(out)


@pytest.fixture
def src():
    return SRC

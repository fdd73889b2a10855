"""Shared fixtures: the real `handwheel` binary (HANDWHEEL_BIN, set by tests/python_package.rs),
run as a user would run it, is the reference every Python result is compared with."""

import csv
import json
import os
import subprocess
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def cli():
    """Run `handwheel ARGS...`; returns the CompletedProcess (text)."""
    exe = os.environ.get("HANDWHEEL_BIN")
    if not exe or not Path(exe).is_file():
        pytest.fail("HANDWHEEL_BIN must name the handwheel binary (cargo xtask test sets it)")

    def call(*args, check=True):
        p = subprocess.run([exe, *map(str, args)], capture_output=True, text=True, timeout=600)
        if check and p.returncode != 0:
            raise AssertionError(f"handwheel {' '.join(map(str, args))}: {p.stderr}")
        return p

    return call


def read_csv(path):
    """A CSV file as (header, rows of strings)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def read_json(path):
    with open(path) as f:
        return json.load(f)

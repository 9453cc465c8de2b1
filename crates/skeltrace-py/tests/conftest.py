"""Shared fixtures of the Python package's tests: the command-line binary, random volumes."""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[3]


def cli_path():
    """The `skeltrace` binary: $SKELTRACE_BIN, else the workspace's debug or release build."""
    if "SKELTRACE_BIN" in os.environ:
        return Path(os.environ["SKELTRACE_BIN"])
    for profile in ["debug", "release"]:
        candidate = REPO / "target" / profile / "skeltrace"
        if candidate.exists():
            return candidate
    found = shutil.which("skeltrace")
    return Path(found) if found else None


@pytest.fixture(scope="session")
def cli():
    """Runs the command line; the tests that compare with it fail (not skip) without it."""
    binary = cli_path()
    if binary is None or not binary.exists():
        pytest.fail(
            "the skeltrace binary is needed to compare with the command line: "
            "`cargo build -p skeltrace-cli`, or set SKELTRACE_BIN"
        )

    def run(*args):
        done = subprocess.run(
            [str(binary), *map(str, args)], capture_output=True, text=True, timeout=600
        )
        assert done.returncode == 0, done.stderr
        return done

    return run


def smooth_noise(shape, seed, fill=0.5, passes=2):
    """Seeded random blobs: white noise box-blurred `passes` times, cut at its `fill`
    quantile, so that the object has thick parts, holes and tunnels."""
    rng = np.random.default_rng(seed)
    field = rng.random(shape)
    for _ in range(passes):
        for axis in range(3):
            field = (np.roll(field, 1, axis) + field + np.roll(field, -1, axis)) / 3
    return field > np.quantile(field, 1 - fill)

"""Shared helpers of the skeleton scripts (bench-skeleton, compare-variants).

Reads DGtal ``.vol`` volumes, builds and runs the ``skeltrace`` binary, and runs child
processes while measuring their wall time and peak resident memory (``os.wait4``).
"""

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import zlib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHARED_VOLUMES = (
    Path(os.environ.get("SKELTRACE_SHARED", Path(__file__).resolve().parents[2] / "shared"))
    / "volumes"
)
# Grey-level volumes need a threshold (object = value > threshold); the others are binary.
THRESHOLDS = {"lobsterCroped.vol": 40}


def build_cli():
    """Builds ``skeltrace`` in release and returns the path of the binary; the environment
    variable ``SKELTRACE`` names another binary to use instead (no build then)."""
    if os.environ.get("SKELTRACE"):
        return Path(os.environ["SKELTRACE"])
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "-p", "skeltrace-cli"],
        cwd=ROOT,
        check=True,
    )
    return ROOT / "target" / "release" / "skeltrace"


def shared_volumes():
    """The ``.vol`` files of the shared volume folder, sorted by name."""
    return sorted(SHARED_VOLUMES.glob("*.vol"))


def read_vol(path):
    """Reads a DGtal ``.vol`` file into a boolean array indexed ``[x, y, z]``.

    The header is ``Key: value`` lines ending with a line ``.``; the X·Y·Z voxel bytes follow,
    x fastest, zlib-compressed when ``Version: 3``. Object voxels are the values above the
    volume's threshold in ``THRESHOLDS`` (0 by default).
    """
    import numpy as np

    data = Path(path).read_bytes()
    header = {}
    pos = 0
    while True:
        end = data.index(b"\n", pos)
        line = data[pos:end].decode("ascii").strip()
        pos = end + 1
        if line == ".":
            break
        key, _, value = line.partition(":")
        header[key.strip()] = value.strip()
    shape = tuple(int(header[k]) for k in ("X", "Y", "Z"))
    body = data[pos:]
    if header.get("Version") == "3":
        body = zlib.decompress(body)
    voxels = np.frombuffer(body, dtype=np.uint8, count=shape[0] * shape[1] * shape[2])
    # x fastest: the flat array is C order over (z, y, x).
    grid = voxels.reshape(shape[::-1]).transpose(2, 1, 0)
    return grid > THRESHOLDS.get(Path(path).name, 0)


def run_measured(argv, timeout=None):
    """Runs ``argv``; returns (exit status, wall seconds, peak RSS in MiB, stdout text).

    Peak memory is read by GNU time (``/usr/bin/time -f %M``), whose own child starts small:
    the rusage of a child forked straight from this (large) Python process would count the
    pages it shared with us before ``exec``. A child still running after ``timeout`` seconds
    is killed and reported with status ``None``.
    """
    with tempfile.TemporaryDirectory() as tmp:
        peak_file = Path(tmp) / "peak"
        out_file, err_file = Path(tmp) / "out", Path(tmp) / "err"
        timed = ["/usr/bin/time", "-f", "%M", "-o", str(peak_file), *map(str, argv)]
        start = time.perf_counter()
        with open(out_file, "wb") as out, open(err_file, "wb") as err:
            # Own process group, so that a timeout kills the measured program too.
            child = subprocess.Popen(timed, stdout=out, stderr=err, start_new_session=True)
            try:
                code = child.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(child.pid, signal.SIGKILL)
                child.wait()
                return None, time.perf_counter() - start, float("nan"), ""
        wall = time.perf_counter() - start
        if code != 0:
            sys.stderr.write(err_file.read_text(errors="replace"))
        peak_kib = int(peak_file.read_text().split()[-1])
        return code, wall, peak_kib / 1024.0, out_file.read_text()


def skeletonize(binary, source, variant, extra=(), timeout=None):
    """Runs ``skeltrace skeletonize`` on ``source`` (a path or ``builtin:NAME[:SIZE]``).

    Returns (JSON record or None on failure, wall seconds, peak RSS in MiB).
    """
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "skeleton.json"
        argv = [str(binary), "skeletonize", str(source), "-o", str(out), "--variant", variant]
        argv += list(extra)
        name = Path(str(source)).name
        if name in THRESHOLDS:
            argv += ["--threshold", str(THRESHOLDS[name])]
        argv.append("--quiet")
        status, wall, rss, _ = run_measured(argv, timeout)
        if status != 0:
            return None, wall, rss
        return json.loads(out.read_text()), wall, rss

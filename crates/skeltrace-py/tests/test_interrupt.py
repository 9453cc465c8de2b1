"""Ctrl-C stops a long call with KeyboardInterrupt, and the package works afterwards."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import skeltrace
from conftest import smooth_noise


def interrupted_after(delay, call):
    """Sends SIGINT to this process `delay` seconds into `call`; returns how long `call`
    took to raise KeyboardInterrupt after the signal."""
    timer = threading.Timer(delay, os.kill, (os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
    finally:
        timer.cancel()
    return time.perf_counter() - start - delay


def test01_ctrl_c_stops_a_skeletonization():
    small = smooth_noise((64, 64, 64), seed=1)
    start = time.perf_counter()
    skeltrace.skeletonize(small)
    small_time = time.perf_counter() - start
    # 4³ = 64 times the voxels: a run many times longer than the wait below.
    large = smooth_noise((256, 256, 256), seed=1, passes=1)
    latency = interrupted_after(0.2, lambda: skeltrace.skeletonize(large))
    # The run stops at the pipeline's next progress report, well before its end.
    assert latency < 0.5 + 16 * small_time, (latency, small_time)
    assert skeltrace.skeletonize(small).components >= 1


def test02_ctrl_c_stops_a_render():
    defines = {"resx": "64", "resy": "64"}
    start = time.perf_counter()
    skeltrace.render("cornell", spp=16, defines=defines)
    # 16 spp of 64² pixels: 2^16 samples, an eighth of the longest pass from Python.
    pass_time = 8 * (time.perf_counter() - start)
    latency = interrupted_after(
        0.3, lambda: skeltrace.render("cornell", spp=100000, defines=defines)
    )
    # The whole render would take about 100000 / 128 passes.
    assert latency < 0.5 + 2 * pass_time, (latency, pass_time)
    image, info = skeltrace.render("cornell", spp=1, defines=defines)
    assert info["spp"] == 1 and image.shape == (64, 64, 3)

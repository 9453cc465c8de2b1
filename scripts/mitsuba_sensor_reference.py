#!/usr/bin/env python3
"""Mitsuba 3 references for skeltrace's sensor agreement test (crates/skeltrace-render/tests/
sensors_mitsuba.rs): a cropped perspective camera, a thin lens and an orthographic camera
looking at the small scene of crates/skeltrace-render/tests/data/sensors/objects.xml.

For each sensor scene, renders `--seeds` independent images (Mitsuba seeds 0, 1, ...) and
writes beside the scene:
  <name>.exr   the mean of those images (linear RGB, float32);
  <name>.json  the settings, and for every tile of TILE x TILE pixels and every channel the
               standard error of the tile's average (sample standard deviation of the
               per-seed tile averages / sqrt(seeds)), with the tile means for reference.

Usage: scripts/mitsuba_sensor_reference.py [--variant llvm_ad_rgb|scalar_rgb] [--seeds N]
"""

import argparse
import os
import pathlib
import sys

os.environ.setdefault("DRJIT_LIBLLVM_PATH", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")

import mitsuba as mi  # noqa: E402
from mitsuba_tiles import add_reference_args, scene_reference  # noqa: E402

DATA = pathlib.Path(__file__).resolve().parent.parent / "crates/skeltrace-render/tests/data/sensors"
SCENES = ["crop", "thinlens", "orthographic"]
SPP = 256
TILE = 8


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_reference_args(parser)
    args = parser.parse_args()
    mi.set_variant(args.variant)
    for name in SCENES:
        scene_reference(DATA, name, SPP, TILE, args.seeds, args.variant)
    return 0


if __name__ == "__main__":
    sys.exit(main())

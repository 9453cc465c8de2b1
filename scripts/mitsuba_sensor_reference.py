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
from mitsuba_tiles import render_seeds, write_reference  # noqa: E402

DATA = pathlib.Path(__file__).resolve().parent.parent / "crates/skeltrace-render/tests/data/sensors"
SCENES = ["crop", "thinlens", "orthographic"]
SPP = 256
TILE = 8


def reference(name, seeds, variant):
    scene = mi.load_file(str(DATA / f"{name}.xml"))
    images, elapsed = render_seeds(scene, SPP, seeds)
    write_reference(DATA, name, images, SPP, TILE, elapsed, variant, {"scene": f"{name}.xml"})


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--variant", default="llvm_ad_rgb", choices=["llvm_ad_rgb", "scalar_rgb"])
    parser.add_argument("--seeds", type=int, default=16)
    args = parser.parse_args()
    mi.set_variant(args.variant)
    for name in SCENES:
        reference(name, args.seeds, args.variant)
    return 0


if __name__ == "__main__":
    sys.exit(main())

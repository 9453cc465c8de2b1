#!/usr/bin/env python3
"""Mitsuba 3 references for skeltrace's plugin agreement test (crates/skeltrace-render/tests/
plugins_mitsuba.rs): one small scene per plugin of issue 3 (directional, spot, null,
cylinder, shapegroup + instance) in crates/skeltrace-render/tests/data/plugins.

For each scene, renders `--seeds` independent images (Mitsuba seeds 0, 1, ...) and writes
beside the scene `<name>.exr` (their mean) and `<name>.json` (settings and per-tile standard
errors), as scripts/mitsuba_tiles.py describes.

Usage: scripts/mitsuba_plugin_reference.py [--variant llvm_ad_rgb|scalar_rgb] [--seeds N]
                                           [scene ...]
"""

import argparse
import os
import pathlib
import sys

os.environ.setdefault("DRJIT_LIBLLVM_PATH", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")

import mitsuba as mi  # noqa: E402
from mitsuba_tiles import render_seeds, write_reference  # noqa: E402

DATA = pathlib.Path(__file__).resolve().parent.parent / "crates/skeltrace-render/tests/data/plugins"
SCENES = ["directional", "spot", "null", "cylinder", "instance"]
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
    parser.add_argument("scenes", nargs="*", help=f"some of {', '.join(SCENES)} (default all)")
    args = parser.parse_args()
    unknown = set(args.scenes) - set(SCENES)
    if unknown:
        parser.error(f"unknown scenes {sorted(unknown)} (known: {', '.join(SCENES)})")
    mi.set_variant(args.variant)
    for name in args.scenes or SCENES:
        reference(name, args.seeds, args.variant)
    return 0


if __name__ == "__main__":
    sys.exit(main())

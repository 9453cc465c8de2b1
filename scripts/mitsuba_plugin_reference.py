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
from mitsuba_tiles import add_reference_args, scene_reference  # noqa: E402

DATA = pathlib.Path(__file__).resolve().parent.parent / "crates/skeltrace-render/tests/data/plugins"
SCENES = ["directional", "spot", "null", "cylinder", "instance"]
SPP = 256
TILE = 8


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_reference_args(parser)
    parser.add_argument("scenes", nargs="*", help=f"some of {', '.join(SCENES)} (default all)")
    args = parser.parse_args()
    unknown = set(args.scenes) - set(SCENES)
    if unknown:
        parser.error(f"unknown scenes {sorted(unknown)} (known: {', '.join(SCENES)})")
    mi.set_variant(args.variant)
    for name in args.scenes or SCENES:
        scene_reference(DATA, name, SPP, TILE, args.seeds, args.variant)
    return 0


if __name__ == "__main__":
    sys.exit(main())

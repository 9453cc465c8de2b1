#!/usr/bin/env python3
"""Reference renders of the test scenes with Mitsuba 3, for skeltrace's agreement tests.

For each scene, renders `--seeds` independent images (Mitsuba seeds 0, 1, ...) and writes to
tests/references/:
  <scene>.exr   the mean of those images (linear RGB, float32);
  <scene>.json  the settings, and for every tile of TILE x TILE pixels and every channel the
                mean over the seeds of the tile's average, and its standard error
                (sample standard deviation of the per-seed tile averages / sqrt(seeds)).

The corridor is rendered with Mitsuba's particle tracer (`ptracer`): the camera sees only
light that bounced around the corner, which plain path tracing cannot converge on. Its
expectation is the same as the path tracer's.

Usage: scripts/mitsuba-reference.py [--variant llvm_ad_rgb|scalar_rgb] [--seeds N] [scene...]
"""

import argparse
import os
import pathlib
import sys

os.environ.setdefault("DRJIT_LIBLLVM_PATH", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")

import mitsuba as mi  # noqa: E402
from mitsuba_tiles import add_reference_args, render_seeds, write_reference  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
SCENES = pathlib.Path(os.environ.get("SKELTRACE_SHARED", ROOT.parent / "shared")) / "scenes"

# name -> (scene file, defines, spp per seed, integrator override, tile size)
CONFIG = {
    "cornell-box": (
        "cornell-box/scene.xml",
        {"resx": "64", "resy": "64", "max_depth": "30"},
        1024,
        None,
        8,
    ),
    "corridor": ("corridor/scene.xml", {"res": "64", "max_depth": "16"}, 2048, "ptracer", 8),
    "veach-ajar": (
        "veach-ajar/scene.xml",
        {"resx": "128", "resy": "72", "max_depth": "13"},
        512,
        None,
        8,
    ),
}


def render_scene(name, seeds, variant):
    path, defines, spp, integrator, tile = CONFIG[name]
    defines = dict(defines, spp=str(spp))
    if integrator is not None:
        defines["integrator"] = integrator
    scene = mi.load_file(str(SCENES / path), **defines)
    images, elapsed = render_seeds(scene, spp, seeds)
    settings = {"scene": path, "defines": defines, "integrator": integrator or "path"}
    write_reference(
        ROOT / "tests" / "references", name, images, spp, tile, elapsed, variant, settings
    )


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("scenes", nargs="*", default=list(CONFIG), choices=list(CONFIG))
    add_reference_args(parser)
    args = parser.parse_args()
    mi.set_variant(args.variant)
    for name in args.scenes or list(CONFIG):
        render_scene(name, args.seeds, args.variant)
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Mitsuba 3 references for skeltrace's samplers and filters
(crates/skeltrace-render/tests/samplers_mitsuba.rs), in crates/skeltrace-render/tests/data/samplers:

  filters.json  Mitsuba's own evaluations (`ReconstructionFilter.eval`, the function its JIT
                variants splat with) of mitchell (default and B = 0.5, C = 0.25), catmullrom and
                lanczos (1 to 4 lobes) on a grid of offsets past their radius, with the radii and
                border sizes Mitsuba reports;
  mitchell.exr/.json  the mean of `--seeds` renders of mitchell.xml (a mitchell filter and the
                stratified sampler) and the standard error of every 8 x 8 tile, as
                scripts/mitsuba_sensor_reference.py writes them.

Usage: scripts/mitsuba_sampler_reference.py [--variant llvm_ad_rgb|scalar_rgb] [--seeds N]
"""

import argparse
import json
import os
import pathlib
import sys

os.environ.setdefault("DRJIT_LIBLLVM_PATH", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")

import mitsuba as mi  # noqa: E402
import numpy as np  # noqa: E402
from mitsuba_tiles import add_reference_args, scene_reference  # noqa: E402

DATA = (
    pathlib.Path(__file__).resolve().parent.parent / "crates/skeltrace-render/tests/data/samplers"
)
SPP = 256
TILE = 8
FILTERS = [
    {"type": "mitchell"},
    {"type": "mitchell", "B": 0.5, "C": 0.25},
    {"type": "catmullrom"},
    {"type": "lanczos", "lobes": 1},
    {"type": "lanczos", "lobes": 2},
    {"type": "lanczos"},
    {"type": "lanczos", "lobes": 4},
]
STEP = 0.0625


def filter_values():
    """Writes filters.json."""
    out = []
    for desc in FILTERS:
        f = mi.load_dict(desc)
        r = f.radius()
        n = int((r + 0.5) / STEP)
        # Offset by 0.01 so that the grid misses the knots and zeros; plus 0 itself.
        xs = [i * STEP + 0.01 for i in range(-n, n + 1)] + [0.0]
        out.append(
            {
                "filter": desc,
                "radius": r,
                "border_size": f.border_size(),
                "x": xs,
                "value": [float(v) for v in np.array(f.eval(mi.Float(xs)))],
            }
        )
    path = DATA / "filters.json"
    path.write_text(json.dumps({"mitsuba": mi.__version__, "filters": out}, indent=1) + "\n")


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_reference_args(parser)
    args = parser.parse_args()
    mi.set_variant(args.variant)
    filter_values()
    scene_reference(DATA, "mitchell", SPP, TILE, args.seeds, args.variant)
    return 0


if __name__ == "__main__":
    sys.exit(main())

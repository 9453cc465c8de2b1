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
import json
import os
import pathlib
import sys
import time

os.environ.setdefault("DRJIT_LIBLLVM_PATH", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")

import mitsuba as mi  # noqa: E402
import numpy as np  # noqa: E402

DATA = pathlib.Path(__file__).resolve().parent.parent / "crates/skeltrace-render/tests/data/sensors"
SCENES = ["crop", "thinlens", "orthographic"]
SPP = 256
TILE = 8


def tile_means(img):
    """Average of each TILE x TILE block (partial blocks at the edges included), per channel,
    row-major."""
    h, w, _ = img.shape
    return np.array(
        [
            img[y : y + TILE, x : x + TILE].reshape(-1, 3).mean(axis=0)
            for y in range(0, h, TILE)
            for x in range(0, w, TILE)
        ]
    )


def reference(name, seeds, variant):
    scene = mi.load_file(str(DATA / f"{name}.xml"))
    start = time.time()
    images = np.stack(
        [
            np.array(mi.render(scene, spp=SPP, seed=seed), dtype=np.float64)[:, :, :3]
            for seed in range(seeds)
        ]
    )
    elapsed = time.time() - start
    per_seed = np.stack([tile_means(img) for img in images])
    mean = per_seed.mean(axis=0)
    stderr = per_seed.std(axis=0, ddof=1) / np.sqrt(seeds)
    h, w = images.shape[1:3]
    mi.util.write_bitmap(str(DATA / f"{name}.exr"), images.mean(axis=0).astype(np.float32))
    meta = {
        "scene": f"{name}.xml",
        "mitsuba": mi.__version__,
        "variant": variant,
        "width": int(w),
        "height": int(h),
        "spp_per_seed": SPP,
        "seeds": seeds,
        "tile": TILE,
        "tile_mean": np.round(mean, 7).tolist(),
        "tile_stderr": np.round(stderr, 7).tolist(),
        "seconds": round(elapsed, 2),
    }
    (DATA / f"{name}.json").write_text(json.dumps(meta, indent=1) + "\n")
    print(
        f"{name}: {w}x{h}, {seeds} x {SPP} spp in {elapsed:.1f} s, "
        f"median relative stderr {np.median(stderr / np.maximum(mean, 1e-6)):.4f}"
    )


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

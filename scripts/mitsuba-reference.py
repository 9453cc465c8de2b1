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
import json
import os
import pathlib
import sys
import time

os.environ.setdefault("DRJIT_LIBLLVM_PATH", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")

import mitsuba as mi  # noqa: E402
import numpy as np  # noqa: E402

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


def tile_means(img, tile):
    """Average of each tile x tile block (partial blocks at the edges included), per channel."""
    h, w, _ = img.shape
    rows = []
    for y in range(0, h, tile):
        for x in range(0, w, tile):
            rows.append(img[y : y + tile, x : x + tile].reshape(-1, 3).mean(axis=0))
    return np.array(rows)


def render_scene(name, seeds, variant):
    path, defines, spp, integrator, tile = CONFIG[name]
    defines = dict(defines, spp=str(spp))
    if integrator is not None:
        defines["integrator"] = integrator
    scene = mi.load_file(str(SCENES / path), **defines)
    start = time.time()
    images = []
    for seed in range(seeds):
        img = np.array(mi.render(scene, spp=spp, seed=seed), dtype=np.float64)[:, :, :3]
        images.append(img)
    elapsed = time.time() - start
    images = np.stack(images)
    per_seed = np.stack([tile_means(img, tile) for img in images])
    mean = per_seed.mean(axis=0)
    stderr = per_seed.std(axis=0, ddof=1) / np.sqrt(seeds)
    h, w = images.shape[1:3]
    out = ROOT / "tests" / "references"
    out.mkdir(parents=True, exist_ok=True)
    mi.util.write_bitmap(str(out / f"{name}.exr"), images.mean(axis=0).astype(np.float32))
    meta = {
        "scene": path,
        "defines": defines,
        "integrator": integrator or "path",
        "mitsuba": mi.__version__,
        "variant": variant,
        "width": int(w),
        "height": int(h),
        "spp_per_seed": spp,
        "seeds": seeds,
        "tile": tile,
        "tiles_x": (w + tile - 1) // tile,
        "tiles_y": (h + tile - 1) // tile,
        "tile_mean": np.round(mean, 7).tolist(),
        "tile_stderr": np.round(stderr, 7).tolist(),
        "seconds": round(elapsed, 2),
    }
    (out / f"{name}.json").write_text(json.dumps(meta, indent=1) + "\n")
    print(
        f"{name}: {w}x{h}, {seeds} x {spp} spp in {elapsed:.1f} s, "
        f"median relative stderr {np.median(stderr / np.maximum(mean, 1e-6)):.4f}"
    )


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("scenes", nargs="*", default=list(CONFIG), choices=list(CONFIG))
    parser.add_argument("--variant", default="llvm_ad_rgb", choices=["llvm_ad_rgb", "scalar_rgb"])
    parser.add_argument("--seeds", type=int, default=16)
    args = parser.parse_args()
    mi.set_variant(args.variant)
    for name in args.scenes or list(CONFIG):
        render_scene(name, args.seeds, args.variant)
    return 0


if __name__ == "__main__":
    sys.exit(main())

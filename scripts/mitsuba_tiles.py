"""Tile statistics of Mitsuba 3 reference renders, shared by the scripts that write the
references of skeltrace's agreement tests (scripts/mitsuba-reference.py and the
mitsuba_*_reference.py scripts).

A reference is a mean image (`<name>.exr`, linear RGB, float32) and `<name>.json`: the
settings, and for every tile of `tile x tile` pixels (row-major, partial tiles at the edges
included) and every channel, the mean over the seeds of the tile's average and its standard
error (sample standard deviation of the per-seed tile averages / sqrt(seeds)).
"""

import json
import time

import mitsuba as mi
import numpy as np


def tile_means(img, tile):
    """Average of each tile x tile block of `img` (partial blocks included), per channel."""
    h, w, _ = img.shape
    rows = []
    for y in range(0, h, tile):
        for x in range(0, w, tile):
            rows.append(img[y : y + tile, x : x + tile].reshape(-1, 3).mean(axis=0))
    return np.array(rows)


def render_seeds(scene, spp, seeds):
    """`seeds` independent renders of `scene` (Mitsuba seeds 0, 1, ...), and the seconds taken."""
    start = time.time()
    images = np.stack(
        [
            np.array(mi.render(scene, spp=spp, seed=seed), dtype=np.float64)[:, :, :3]
            for seed in range(seeds)
        ]
    )
    return images, time.time() - start


def write_reference(out, name, images, spp, tile, elapsed, variant, settings):
    """Writes `<name>.exr` and `<name>.json` into the folder `out`; `settings` (scene,
    defines, ...) open the JSON."""
    seeds = len(images)
    per_seed = np.stack([tile_means(img, tile) for img in images])
    mean = per_seed.mean(axis=0)
    stderr = per_seed.std(axis=0, ddof=1) / np.sqrt(seeds)
    h, w = images.shape[1:3]
    out.mkdir(parents=True, exist_ok=True)
    mi.util.write_bitmap(str(out / f"{name}.exr"), images.mean(axis=0).astype(np.float32))
    meta = {
        **settings,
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


def add_reference_args(parser):
    """The options every reference script takes: the Mitsuba variant and the seed count."""
    parser.add_argument("--variant", default="llvm_ad_rgb", choices=["llvm_ad_rgb", "scalar_rgb"])
    parser.add_argument("--seeds", type=int, default=16)


def scene_reference(data, name, spp, tile, seeds, variant):
    """Renders the scene `data/<name>.xml` with `seeds` seeds and writes its reference
    beside it."""
    scene = mi.load_file(str(data / f"{name}.xml"))
    images, elapsed = render_seeds(scene, spp, seeds)
    write_reference(data, name, images, spp, tile, elapsed, variant, {"scene": f"{name}.xml"})

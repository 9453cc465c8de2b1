"""Benchmark of skeltrace's Alg. 2 against scikit-image's 3D skeletonize (Lee 1994).

Both run as child processes on the same volumes, in the same run: seeded smooth-noise volumes
(written as .npy) and the shared DGtal volumes. For each, prints the algorithm time (without
reading the input), the child's wall time and peak resident memory, the throughput in grid
voxels per second, and the ratios scikit-image / skeltrace.

    scripts/bench-skeleton [--sizes 128,256,512] [--variant paper] [--timeout 1800]
                           [--repeat N] [--skip-skimage] [--native]

With ``--native``, the build of scripts/build-native (target-cpu=native) runs too, in the
same rounds, and the last column is the portable default build's time over the native one's.

Child mode (used by the benchmark itself): ``bench_skeleton.py skimage VOLUME`` prints
``{"seconds": ..., "skeleton_voxels": ...}`` for scikit-image's skeletonize of VOLUME.
"""

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import skeltrace_tools as tools


def noise_volume(size, seed, fill=0.5, sigma=2.4):
    """A seeded smooth random volume: white noise blurred by a Gaussian of ``sigma`` voxels,
    thresholded so that a fraction ``fill`` is object (the shape of skeltrace's
    ``smooth_noise``, drawn with NumPy's generator)."""
    import numpy as np
    from scipy.ndimage import gaussian_filter

    field = np.random.default_rng(seed).random((size,) * 3, dtype=np.float32)
    field = gaussian_filter(field, sigma, mode="nearest", output=field)
    return field > np.quantile(field, 1.0 - fill)


def load(path):
    """A volume file as a boolean array indexed [x, y, z] (.npy or DGtal .vol)."""
    import numpy as np

    path = Path(path)
    return np.load(path) != 0 if path.suffix == ".npy" else tools.read_vol(path)


def skimage_child(path):
    """Child mode: scikit-image's skeletonize of one volume, timed without the loading."""
    from skimage.morphology import skeletonize

    volume = load(path)
    start = time.perf_counter()
    skeleton = skeletonize(volume)
    seconds = time.perf_counter() - start
    print(json.dumps({"seconds": seconds, "skeleton_voxels": int(skeleton.sum())}))


def bench(args):
    import numpy as np

    binary = tools.build_cli()
    native = None
    if args.native:
        built = subprocess.run(
            [str(tools.ROOT / "scripts" / "build-native")],
            cwd=tools.ROOT,
            check=True,
            stdout=subprocess.PIPE,
            text=True,
        )
        native = tools.ROOT / built.stdout.strip().splitlines()[-1]
    sizes = [int(s) for s in args.sizes.split(",") if s]
    with tempfile.TemporaryDirectory(prefix="skeltrace-bench-") as tmp:
        inputs = []
        for size in sizes:
            path = Path(tmp) / f"noise-{size}.npy"
            np.save(path, noise_volume(size, seed=size).astype(np.uint8))
            inputs.append(path)
        inputs += tools.shared_volumes()
        header = (
            f"{'volume':<18} {'voxels':>11} | {'skeltrace s':>11} {'wall':>7} {'MiB':>7} "
            f"{'Mvox/s':>7} | {'skimage s':>10} {'wall':>7} {'MiB':>7} {'Mvox/s':>7} | "
            f"{'time x':>6} {'mem x':>6}"
        )
        if native:
            header += f" | {'native s':>8} {'port/nat':>8}"
        print(f"variant {args.variant}; ratios are scikit-image / skeltrace")
        print(header)
        print("-" * len(header))
        for path in inputs:
            print(row(binary, native, path, args), flush=True)


def mvox(voxels, seconds):
    """Millions of grid voxels per second (NaN when the run failed)."""
    return voxels / seconds / 1e6 if seconds > 0 else float("nan")


def timed_skeltrace(binary, path, args):
    """skeltrace's algorithm seconds (the sum of its stage timings), wall seconds and peak
    MiB on one volume (NaN when the run failed)."""
    record, wall, rss = tools.skeletonize(binary, path, args.variant, timeout=args.timeout)
    return (sum(record["timings_s"].values()) if record else float("nan")), wall, rss


def timed_skimage(path, args):
    """scikit-image's skeletonize seconds (loading excluded), wall seconds and peak MiB."""
    status, wall, rss, out = tools.run_measured(
        [sys.executable, __file__, "skimage", str(path)], args.timeout
    )
    return (json.loads(out)["seconds"] if status == 0 else float("nan")), wall, rss


def fastest(a, b):
    """The run of (seconds, wall, MiB) with fewer seconds; a failed (NaN) run loses."""
    return min(a, b, key=lambda run: (math.isnan(run[0]), run[0]))


def row(binary, native, path, args):
    """One table line: both tools (and the ``native`` build of skeltrace, unless None) on
    one volume, alternating for ``--repeat`` rounds; each one's fastest round counts (the
    machine is shared, and interference only slows)."""
    voxels = load(path).size
    nan = (float("nan"),) * 3
    st, sk, nat = nan, nan, nan
    for _ in range(args.repeat):
        st = fastest(st, timed_skeltrace(binary, path, args))
        if native:
            nat = fastest(nat, timed_skeltrace(native, path, args))
        if not args.skip_skimage:
            sk = fastest(sk, timed_skimage(path, args))
    (st_time, st_wall, st_rss), (sk_time, sk_wall, sk_rss) = st, sk
    line = (
        f"{path.name:<18} {voxels:>11} | {st_time:>11.3f} {st_wall:>7.2f} {st_rss:>7.0f} "
        f"{mvox(voxels, st_time):>7.2f} | {sk_time:>10.3f} {sk_wall:>7.2f} {sk_rss:>7.0f} "
        f"{mvox(voxels, sk_time):>7.2f} | {sk_time / st_time:>6.2f} {sk_rss / st_rss:>6.2f}"
    )
    if native:
        line += f" | {nat[0]:>8.3f} {st_time / nat[0]:>8.3f}"
    return line


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "skimage":
        skimage_child(sys.argv[2])
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="128,256,512", help="noise volume sizes (N for N³)")
    parser.add_argument("--variant", default="one-pass", choices=["paper", "one-pass"])
    parser.add_argument("--timeout", type=float, default=1800, help="seconds per run")
    parser.add_argument("--skip-skimage", action="store_true", help="time skeltrace only")
    parser.add_argument(
        "--repeat", type=int, default=1, help="rounds per volume; the fastest of each tool counts"
    )
    parser.add_argument(
        "--native",
        action="store_true",
        help="also time the build of scripts/build-native, against the portable default build",
    )
    bench(parser.parse_args())


if __name__ == "__main__":
    main()

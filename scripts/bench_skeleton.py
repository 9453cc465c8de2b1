"""Benchmark of skeltrace's Alg. 2 against scikit-image's 3D skeletonize (Lee 1994).

Both run as child processes on the same volumes, in the same run: seeded smooth-noise volumes
(written as .npy) and the shared DGtal volumes. For each, prints the algorithm time (without
reading the input), the child's wall time and peak resident memory, the throughput in grid
voxels per second, and the ratios scikit-image / skeltrace.

    scripts/bench-skeleton [--sizes 128,256,512] [--variant pruned,one-pass] [--timeout 1800]
                           [--repeat N] [--skip-skimage] [--native]

With several variants (comma-separated), each round runs them one after the other on each
volume, so that their times are measured under the same load; the columns t/first and
m/first are each variant's time and memory over the first one's. With ``--native``, the
build of scripts/build-native (target-cpu=native) runs too, in the same rounds, and the last
column is the portable default build's time over the native one's.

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
            f"{'time x':>6} {'mem x':>6} | {'variant':<9} {'t/first':>7} {'m/first':>7}"
        )
        if native:
            header += f" | {'native s':>8} {'port/nat':>8}"
        print(f"variants {args.variant}; ratios are scikit-image / skeltrace")
        print(header)
        print("-" * len(header))
        for path in inputs:
            for line in rows(binary, native, path, args):
                print(line, flush=True)


def mvox(voxels, seconds):
    """Millions of grid voxels per second (NaN when the run failed)."""
    return voxels / seconds / 1e6 if seconds > 0 else float("nan")


def timed_skeltrace(binary, path, variant, args):
    """skeltrace's algorithm seconds (the sum of its stage timings), wall seconds and peak
    MiB on one volume (NaN when the run failed)."""
    record, wall, rss = tools.skeletonize(binary, path, variant, timeout=args.timeout)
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


def rows(binary, native, path, args):
    """One table line per variant: skeltrace's variants (and the ``native`` build's, unless
    None) and scikit-image on one volume, alternating for ``--repeat`` rounds; each one's
    fastest round counts (the machine is shared, and interference only slows)."""
    voxels = load(path).size
    nan = (float("nan"),) * 3
    variants = args.variant.split(",")
    st = {variant: nan for variant in variants}
    nat = dict(st)
    sk = nan
    for _ in range(args.repeat):
        for variant in variants:
            st[variant] = fastest(st[variant], timed_skeltrace(binary, path, variant, args))
            if native:
                nat[variant] = fastest(nat[variant], timed_skeltrace(native, path, variant, args))
        if not args.skip_skimage:
            sk = fastest(sk, timed_skimage(path, args))
    sk_time, sk_wall, sk_rss = sk
    first_time, _, first_rss = st[variants[0]]
    lines = []
    for variant in variants:
        st_time, st_wall, st_rss = st[variant]
        line = (
            f"{path.name:<18} {voxels:>11} | {st_time:>11.3f} {st_wall:>7.2f} {st_rss:>7.0f} "
            f"{mvox(voxels, st_time):>7.2f} | {sk_time:>10.3f} {sk_wall:>7.2f} {sk_rss:>7.0f} "
            f"{mvox(voxels, sk_time):>7.2f} | {sk_time / st_time:>6.2f} {sk_rss / st_rss:>6.2f} | "
            f"{variant:<9} {st_time / first_time:>7.3f} {st_rss / first_rss:>7.3f}"
        )
        if native:
            line += f" | {nat[variant][0]:>8.3f} {st_time / nat[variant][0]:>8.3f}"
        lines.append(line)
    return lines


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "skimage":
        skimage_child(sys.argv[2])
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="128,256,512", help="noise volume sizes (N for N³)")
    parser.add_argument(
        "--variant",
        default="pruned,one-pass",
        help="variants to time, comma-separated (pruned, one-pass, paper); ratios to the first",
    )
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

"""Benchmark: `skeltrace.skeletonize` from Python against the command line, same volume.

Both run Alg. 2 on seeded smooth noise (bench-skeleton's volumes), alternating, `--repeat`
times each; the algorithm time is the sum of the pipeline's stage timings, which both
report (the command line in its JSON, Python in `Skeleton.timings`). Python's extra cost,
the array's conversion to a volume and the graph's construction, is its call's wall time
minus its algorithm time. The fastest run of each counts.
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import skeltrace
import skeltrace_tools as tools
from bench_skeleton import noise_volume


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=256, help="noise volume size (N for N³)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--variant", default=skeltrace.DEFAULT_VARIANT)
    args = parser.parse_args()
    binary = tools.build_cli()
    volume = noise_volume(args.size, seed=args.size)
    cli_alg, py_alg, py_call = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "noise.npy"
        np.save(path, volume.astype(np.uint8))
        for _ in range(args.repeat):
            record, _, _ = tools.skeletonize(binary, path, args.variant)
            cli_alg.append(sum(record["timings_s"].values()))
            start = time.perf_counter()
            s = skeltrace.skeletonize(volume, variant=args.variant)
            py_call.append(time.perf_counter() - start)
            py_alg.append(sum(s.timings.values()))
            assert s.edges.tolist() == record["edges"], "the two results differ"
    print(f"noise {args.size}³, {args.variant}, fastest of {args.repeat} alternating runs:")
    print(f"  command line algorithm  {min(cli_alg):.3f} s")
    print(f"  Python algorithm        {min(py_alg):.3f} s  ({min(py_alg) / min(cli_alg):.3f}×)")
    print(
        f"  Python call (wall)      {min(py_call):.3f} s  "
        f"(+{min(py_call) - min(py_alg):.3f} s conversion and graph)"
    )


if __name__ == "__main__":
    main()

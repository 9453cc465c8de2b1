"""Compares the variants of Alg. 2 (NOTES §5; pruned, the default, is one-pass without its
spurs, docs/skeleton-vs-authors.md) on the generated shapes and the shared volumes: for each, the components and independent cycles of the skeleton graph, the squares
left, the endpoints and junctions, the mean decenterness (the CLI's JSON ``stats``), and the
time. For the generated shapes the expected cycle count (the shape's number of tunnels) is
shown beside it.

    scripts/compare-variants [--size 64] [--threads N]
"""

import argparse
from pathlib import Path

import skeltrace_tools as tools

VARIANTS = ["paper", "one-pass", "pruned"]
# Generated shapes (shapes::NAMES) with their number of tunnels; None when not known.
SHAPES = {
    "tube": 0,
    "l_corridor": 0,
    "solid_torus": 1,
    "hand": 0,
    "sphere_with_tunnels": 3,
    "furnished_room_void": 9,
    "noise": None,
}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=64, help="size of the generated shapes")
    parser.add_argument("--threads", type=int, help="threads of each run")
    args = parser.parse_args()
    binary = tools.build_cli()
    extra = ["--threads", str(args.threads)] if args.threads else []
    sources = [(f"builtin:{name}:{args.size}", name, tunnels) for name, tunnels in SHAPES.items()]
    sources += [(str(p), p.name, None) for p in tools.shared_volumes()]
    header = (
        f"{'input':<22} {'variant':<8} {'comp':>4} {'cycles':>6} {'expect':>6} {'squares':>7} "
        f"{'ends':>5} {'junct':>5} {'branch':>6} {'mean DC':>7} {'time s':>7}"
    )
    print(header)
    print("-" * len(header))
    for source, name, tunnels in sources:
        for variant in VARIANTS:
            record, wall, _ = tools.skeletonize(binary, source, variant, extra)
            print(line(name, variant, record, wall, tunnels), flush=True)


def line(name, variant, record, wall, tunnels):
    """One table line, or the failure."""
    if record is None:
        return f"{name:<22} {variant:<8} failed (see the error above)"
    stats = record["stats"]
    mean_dc = stats["mean_decenterness"]
    mean_dc = float("nan") if mean_dc is None else mean_dc
    expect = "" if tunnels is None else str(tunnels)
    return (
        f"{name:<22} {variant:<8} {record['components']:>4} {record['cycles']:>6} "
        f"{expect:>6} {stats['squares']:>7} {stats['endpoints']:>5} {stats['junctions']:>5} "
        f"{stats['branches']:>6} {mean_dc:>7.3f} {wall:>7.2f}"
    )


if __name__ == "__main__":
    main()

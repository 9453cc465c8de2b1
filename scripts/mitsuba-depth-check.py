#!/usr/bin/env python3
"""Image-mean agreement with Mitsuba 3, path depth by path depth.

Renders SCENE with Mitsuba 3 (llvm_ad_rgb) and with skeltrace (release build) for each
requested max_depth, with --seeds independent seeds of --spp samples each on both sides, and
prints the relative difference of the image means and its z-score (seed-to-seed standard
errors). A difference that appears only past some depth points at a BSDF whose energy is a
little off, compounding per bounce; one at depth 2 points at direct lighting.

Seeds --first-seed, --first-seed + 1, ... on both sides: a later run with a new first seed adds
independent samples (the seed-to-seed spread of this scene's images is heavy-tailed, so a
z-score from 8 seeds is weak evidence). Each side's seed-to-seed relative standard deviation
is printed too: the two estimators should have the same variance as well as the same mean.

Usage: scripts/mitsuba-depth-check.py SCENE [--depths 2,3,5,13] [--spp 512] [--seeds 8]
                                      [--first-seed 0] [-D name=value]...
"""

import argparse
import os
import pathlib
import subprocess
import tempfile

os.environ.setdefault("DRJIT_LIBLLVM_PATH", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")

import mitsuba as mi  # noqa: E402
import numpy as np  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent


def mitsuba_means(scene, defines, spp, seeds):
    loaded = mi.load_file(scene, **defines, spp=str(spp))
    return np.array([np.array(mi.render(loaded, spp=spp, seed=s))[:, :, :3].mean() for s in seeds])


def skeltrace_means(binary, scene, defines, spp, seeds):
    means = []
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "depth.exr"
        for s in seeds:
            cmd = [str(binary), "render", scene, "-o", str(out), "--spp", str(spp)]
            cmd += ["--seed", str(s)]
            for k, v in defines.items():
                cmd += ["-D", f"{k}={v}"]
            subprocess.run(cmd, check=True, stderr=subprocess.DEVNULL)
            means.append(np.array(mi.Bitmap(str(out)))[:, :, :3].mean())
    return np.array(means)


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("scene")
    parser.add_argument("--depths", default="2,3,5,13")
    parser.add_argument("--spp", type=int, default=512)
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("-D", action="append", default=[], metavar="NAME=VALUE")
    args = parser.parse_args()
    subprocess.run(
        ["cargo", "build", "--release", "-q", "-p", "skeltrace-cli"], cwd=ROOT, check=True
    )
    binary = ROOT / "target" / "release" / "skeltrace"
    mi.set_variant("llvm_ad_rgb")
    base = dict(d.split("=", 1) for d in args.D)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    for depth in args.depths.split(","):
        defines = dict(base, max_depth=depth)
        m = mitsuba_means(args.scene, defines, args.spp, seeds)
        o = skeltrace_means(binary, args.scene, defines, args.spp, seeds)
        se = np.sqrt(m.var(ddof=1) / len(m) + o.var(ddof=1) / len(o))
        print(
            f"max_depth {depth:>3}: mitsuba {m.mean():.5f}  skeltrace {o.mean():.5f}  "
            f"relative {o.mean() / m.mean() - 1:+.4f} ± {se / m.mean():.4f}  "
            f"z {(o.mean() - m.mean()) / se:+.2f}  seed sd mitsuba {m.std(ddof=1) / m.mean():.4f} "
            f"skeltrace {o.std(ddof=1) / o.mean():.4f}",
            flush=True,
        )


if __name__ == "__main__":
    main()

"""Samples per second of Mitsuba 3 on a scene at 256x256 (the counterpart of
crates/skeltrace-render/examples/render_speed.rs).

    DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1 \
        python3 scripts/mitsuba_speed.py SCENE.xml SPP [VARIANT] [RES]

The scene is rendered twice; the second render is timed, so that loading and JIT
compilation are excluded.
"""

import sys
import time

import mitsuba as mi


def main():
    path, spp = sys.argv[1], int(sys.argv[2])
    variant = sys.argv[3] if len(sys.argv) > 3 else "llvm_ad_rgb"
    res = int(sys.argv[4]) if len(sys.argv) > 4 else 256
    mi.set_variant(variant)
    scene = mi.load_file(path, resx=res, resy=res, spp=spp)
    image = mi.render(scene, spp=spp)
    mean = float(mi.TensorXf(image).numpy().mean())
    start = time.perf_counter()
    image = mi.render(scene, spp=spp, seed=1)
    if hasattr(image, "numpy"):
        image.numpy()  # forces evaluation of the JIT variants
    secs = time.perf_counter() - start
    print(
        f"{path}: mitsuba {variant} {res}x{res} at {spp} spp, render {secs:.3f} s, "
        f"{res * res * spp / secs / 1e6:.3f} Msamples/s, mean {mean:.5f}"
    )


if __name__ == "__main__":
    main()

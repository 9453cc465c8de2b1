#!/usr/bin/env python3
"""libjpeg-turbo decodes of two JPEG files, for image_io's test that skeltrace reads JPEGs as
Mitsuba 3 does (crates/skeltrace-render/src/image_io.rs, `jpegs_decode_as_libjpeg_turbo`).

Writes into crates/skeltrace-render/tests/data/jpeg/ a noisy colour image encoded with 4:2:0
and with 4:4:4 chroma (`c420.jpg`, `c444.jpg`) and Pillow's decode of each as a PNG
(`c420_libjpeg.png`, `c444_libjpeg.png`). Pillow decodes with libjpeg-turbo, as Mitsuba 3's
Bitmap does; with --check-mitsuba, the script also checks that Mitsuba's decode is the same,
byte for byte.

Usage: scripts/jpeg_reference.py [--check-mitsuba]
"""

import argparse
import os
import pathlib
import sys

import numpy as np
from PIL import Image

OUT = pathlib.Path(__file__).resolve().parent.parent / "crates/skeltrace-render/tests/data/jpeg"


def source_image():
    """Smooth colour waves plus seeded noise: strong chroma detail, where upsampling shows."""
    rng = np.random.default_rng(1)
    y, x = np.mgrid[0:64, 0:96]
    waves = np.stack(
        [np.sin(x / 3.0) * 0.5 + 0.5, np.cos(y / 4.0 + x / 7.0) * 0.5 + 0.5, (x + y) % 17 / 16],
        -1,
    )
    noisy = waves * 255 * 0.7 + rng.integers(0, 77, size=waves.shape)
    return Image.fromarray(noisy.clip(0, 255).astype(np.uint8))


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--check-mitsuba", action="store_true")
    args = parser.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    img = source_image()
    for name, subsampling in (("c420", 2), ("c444", 0)):
        jpg = OUT / f"{name}.jpg"
        img.save(jpg, quality=90, subsampling=subsampling)
        decoded = np.array(Image.open(jpg).convert("RGB"))
        Image.fromarray(decoded).save(OUT / f"{name}_libjpeg.png")
        if args.check_mitsuba:
            os.environ.setdefault("DRJIT_LIBLLVM_PATH", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")
            import mitsuba as mi

            mi.set_variant("scalar_rgb")
            if not np.array_equal(np.array(mi.Bitmap(str(jpg))), decoded):
                sys.exit(f"{jpg}: Mitsuba's decode differs from Pillow's")
        print(f"{jpg}: {img.width}x{img.height}, written with its libjpeg-turbo decode")
    return 0


if __name__ == "__main__":
    sys.exit(main())

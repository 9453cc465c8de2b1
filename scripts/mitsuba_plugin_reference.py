#!/usr/bin/env python3
"""Mitsuba 3 references for skeltrace's plugin agreement test (crates/skeltrace-render/tests/
plugins_mitsuba.rs): small scenes in crates/skeltrace-render/tests/data/plugins, one per
plugin of issue 3 (directional, spot, null, cylinder, shapegroup + instance) and three that
combine the plugins no whole render compared before: envmap (an environment map with plastic,
rough plastic and rough conductor spheres), glass (point and sphere lights, rough, smooth and
thin dielectrics), blend (constant and disk lights, blendbsdf, mask, bitmap textures,
two-sided with two BSDFs) and mesh (an OBJ with normals and texture coordinates, smooth and
rough conductors, an HDR environment map mirrored by a to_world matrix).

First writes the files those scenes read (`sky.exr`, `sky.hdr`, `tiles.png`, `mask.png`,
`torus.obj`; procedural and deterministic, see `write_inputs`), then, for each scene, renders
`--seeds` independent images (Mitsuba seeds 0, 1, ...) and writes beside the scene
`<name>.exr` (their mean) and `<name>.json` (settings and per-tile standard errors), as
scripts/mitsuba_tiles.py describes. Some scenes are rendered with DEFINES.

Usage: scripts/mitsuba_plugin_reference.py [--variant llvm_ad_rgb|scalar_rgb] [--seeds N]
                                           [scene ...]
"""

import argparse
import os
import pathlib
import sys

os.environ.setdefault("DRJIT_LIBLLVM_PATH", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")

import mitsuba as mi  # noqa: E402
import numpy as np  # noqa: E402
from mitsuba_tiles import add_reference_args, render_seeds, write_reference  # noqa: E402

DATA = pathlib.Path(__file__).resolve().parent.parent / "crates/skeltrace-render/tests/data/plugins"
SCENES = [
    "directional",
    "spot",
    "null",
    "cylinder",
    "instance",
    "envmap",
    "glass",
    "blend",
    "mesh",
]
SPP = 256
# Scenes whose noise (caustics through glass, a small sun) needs more samples per seed for the
# reference's standard errors to stay well below skeltrace's.
SPP_OF = {"envmap": 1024, "glass": 1024, "blend": 512, "mesh": 1024}
TILE = 8
# Scene parameters Mitsuba renders with instead of the scene's defaults. Mitsuba 3.9's
# checkerboard answers eval_1 (what blendbsdf reads its weight with) with the colours swapped
# (color1 where its eval gives color0); skeltrace does not copy that, so the reference swaps
# them back to show the scene as written.
DEFINES = {"blend": {"weight0": "0.8", "weight1": "0.1"}}


def envmap_directions(width, height):
    """Unit directions (height x width x 3) of the texels of a `width x height` map in the
    envmap's local frame, at Mitsuba's texel positions: u = (i + 1/2) / width,
    v = j / (height - 1); theta = v pi, phi = 2 pi u, d = (sin th sin ph, cos th, -sin th cos ph).
    """
    u = (np.arange(width) + 0.5) / width
    v = np.arange(height) / (height - 1)
    phi, theta = np.meshgrid(2 * np.pi * u, np.pi * v)
    return np.stack(
        [np.sin(theta) * np.sin(phi), np.cos(theta), -np.sin(theta) * np.cos(phi)], axis=-1
    )


def sky(width=64, height=32):
    """A sky: a gradient from a pale horizon to a blue zenith above a dark ground, and a sun
    of radiance 40 and 12 degrees' radius at 35 degrees' elevation, so that most of the light
    comes from a few texels (a smaller, brighter sun makes the smooth plastic's highlight a
    rare event within a pixel, too noisy for the test's 128 samples per pixel)."""
    d = envmap_directions(width, height)
    up = np.clip(d[..., 1:2], 0, 1)
    horizon, zenith = np.array([1.0, 0.9, 0.75]), np.array([0.2, 0.4, 0.9])
    img = horizon + (zenith - horizon) * np.sqrt(up)
    img[d[..., 1] < 0] = [0.12, 0.1, 0.08]
    elevation, azimuth = np.radians(35), np.radians(160)
    sun = np.array(
        [
            np.cos(elevation) * np.sin(azimuth),
            np.sin(elevation),
            -np.cos(elevation) * np.cos(azimuth),
        ]
    )
    img[d @ sun > np.cos(np.radians(12))] = [40.0, 37.0, 32.0]
    return img.astype(np.float32)


def tiles(width=16, height=8, seed=3):
    """An 8-bit sRGB colour texture: random colours in 2 x 2 texel blocks, with a dark-to-light
    ramp in the bottom rows (so that sRGB decoding shows)."""
    rng = np.random.default_rng(seed)
    blocks = rng.integers(20, 256, size=(height // 2, width // 2, 3))
    img = np.repeat(np.repeat(blocks, 2, axis=0), 2, axis=1)
    img[-2:] = np.linspace(0, 255, width)[None, :, None]
    return img.astype(np.uint8)


def mask(size=32):
    """An 8-bit grey opacity: opaque and transparent rings on the left half, a left-to-right
    ramp on the right half (sRGB-decoded when read, as the opacity of an 8-bit image)."""
    y, x = (np.mgrid[0:size, 0:size] + 0.5) / size
    rings = (np.floor(np.hypot(x - 0.5, y - 0.5) * 10) % 2 == 0) * 255.0
    ramp = (x - 0.5) * 2 * 255
    return np.where(x < 0.5, rings, ramp).round().astype(np.uint8)


def torus_obj(major=0.55, minor=0.22, segments=32, rings=12):
    """An OBJ torus around the y axis with smooth vertex normals and texture coordinates
    (u around the axis, v around the tube; seam vertices duplicated), as exporters write
    meshes: `v`, `vt`, `vn` and `f a/a/a` faces."""
    lines = ["# Torus written by scripts/mitsuba_plugin_reference.py"]
    for i in range(segments + 1):
        phi = 2 * np.pi * i / segments
        for j in range(rings + 1):
            theta = 2 * np.pi * j / rings
            n = np.array([np.cos(theta) * np.cos(phi), np.sin(theta), np.cos(theta) * np.sin(phi)])
            p = np.array([major * np.cos(phi), 0, major * np.sin(phi)]) + minor * n
            lines.append("v {:.6f} {:.6f} {:.6f}".format(*p))
            lines.append("vt {:.6f} {:.6f}".format(i / segments, j / rings))
            lines.append("vn {:.6f} {:.6f} {:.6f}".format(*n))
    for i in range(segments):
        for j in range(rings):
            a, b = i * (rings + 1) + j + 1, (i + 1) * (rings + 1) + j + 1
            for f in ([a, a + 1, b + 1], [a, b + 1, b]):
                lines.append("f " + " ".join(f"{k}/{k}/{k}" for k in f))
    return "\n".join(lines) + "\n"


def write_inputs():
    """Writes the images and the mesh the scenes read into DATA."""
    mi.Bitmap(sky()).write(str(DATA / "sky.exr"))
    # The same sky as Radiance HDR: Mitsuba writes it with the "#?RGBE" signature.
    mi.Bitmap(sky()).write(str(DATA / "sky.hdr"))
    (DATA / "torus.obj").write_text(torus_obj())
    mi.Bitmap(tiles(), pixel_format=mi.Bitmap.PixelFormat.RGB).write(str(DATA / "tiles.png"))
    mi.Bitmap(mask(), pixel_format=mi.Bitmap.PixelFormat.Y).write(str(DATA / "mask.png"))


def reference(name, spp, seeds, variant):
    """Renders scene `name` (with its DEFINES) with `seeds` seeds and writes its reference
    beside it."""
    defines = DEFINES.get(name, {})
    scene = mi.load_file(str(DATA / f"{name}.xml"), **defines)
    images, elapsed = render_seeds(scene, spp, seeds)
    settings = {"scene": f"{name}.xml", **({"defines": defines} if defines else {})}
    write_reference(DATA, name, images, spp, TILE, elapsed, variant, settings)


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_reference_args(parser)
    parser.add_argument("scenes", nargs="*", help=f"some of {', '.join(SCENES)} (default all)")
    args = parser.parse_args()
    unknown = set(args.scenes) - set(SCENES)
    if unknown:
        parser.error(f"unknown scenes {sorted(unknown)} (known: {', '.join(SCENES)})")
    mi.set_variant(args.variant)
    write_inputs()
    for name in args.scenes or SCENES:
        reference(name, SPP_OF.get(name, SPP), args.seeds, args.variant)
    return 0


if __name__ == "__main__":
    sys.exit(main())

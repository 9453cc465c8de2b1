#!/usr/bin/env python3
"""Mitsuba 3 references for skeltrace's mesh, texture and material agreement test
(crates/skeltrace-render/tests/materials_mitsuba.rs), scenes in
crates/skeltrace-render/tests/data/materials:
- meshes: binary PLY and OBJ meshes with vertex normals and uvs, with and without
  `face_normals`; an OBJ of non-planar quads without normals; `cube`, `disk`; one-sided
  area lights turned by `flip_normals` (a `rectangle` and an OBJ mesh), and a coarse PLY
  lamp with vertex normals;
- groups: an OBJ without normals in three groups, which Mitsuba loads as one mesh;
- winding: meshes whose triangles wind against their (outward) vertex normals, a lamp
  among them;
- textures: `bitmap` wrap modes, filters, `raw`, PNG and JPEG; `checkerboard` with `to_uv`;
  a `roughconductor` with a textured `alpha`;
- metals: named conductor presets, rough and anisotropic conductors, dielectrics with named
  IORs, a textured `plastic`, a `twosided` with two different BSDFs;
- anisotropic: an anisotropic rough conductor on a PLY, an OBJ and a sphere (shading frames
  that follow dp_du).

First writes the generated inputs beside the scenes (meshes and images, so that they can be
regenerated), then for each scene renders `--seeds` independent images and writes
`<name>.exr` (their mean) and `<name>.json` (settings and per-tile standard errors), as
scripts/mitsuba_tiles.py describes.

Usage: scripts/mitsuba_materials_reference.py [--variant llvm_ad_rgb|scalar_rgb] [--seeds N]
                                              [--inputs-only] [scene ...]
"""

import argparse
import os
import pathlib
import struct
import sys

os.environ.setdefault("DRJIT_LIBLLVM_PATH", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")

import mitsuba as mi  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402
from mitsuba_tiles import add_reference_args, scene_reference  # noqa: E402

DATA = (
    pathlib.Path(__file__).resolve().parent.parent / "crates/skeltrace-render/tests/data/materials"
)
SCENES = ["meshes", "groups", "winding", "textures", "metals", "anisotropic"]
SPP = 1024
TILE = 8


def blob(nu=10, nv=6):
    """A low-poly bumpy sphere (radius 1 ± 0.15): positions, vertex normals (see
    `vertex_normals`), longitude-latitude uvs, and counter-clockwise triangles. The seam and
    the poles repeat vertices so that uvs are continuous on every triangle."""
    theta = np.linspace(0, np.pi, nv + 1)
    phi = np.linspace(0, 2 * np.pi, nu + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    r = 1 + 0.15 * np.cos(3 * p) * np.sin(t)
    pos = np.stack([r * np.sin(t) * np.cos(p), r * np.cos(t), -r * np.sin(t) * np.sin(p)], -1)
    uv = np.stack([p / (2 * np.pi), 1 - t / np.pi], -1)
    idx = np.arange((nv + 1) * (nu + 1)).reshape(nv + 1, nu + 1)
    tris = []
    for i in range(nv):
        for j in range(nu):
            a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
            if i > 0:
                tris.append((a, b, d))
            if i < nv - 1:
                tris.append((b, c, d))
    pos, uv, tris = pos.reshape(-1, 3), uv.reshape(-1, 2), np.array(tris)
    return pos, vertex_normals(pos, tris), uv, tris


def torus(nu=14, nv=8, big=1.0, small=0.4):
    """A torus around y: positions, exact normals, uvs and counter-clockwise triangles."""
    u = np.linspace(0, 2 * np.pi, nu + 1)
    v = np.linspace(0, 2 * np.pi, nv + 1)
    pu, pv = np.meshgrid(u, v, indexing="ij")
    n = np.stack([np.cos(pv) * np.cos(pu), np.sin(pv), -np.cos(pv) * np.sin(pu)], -1)
    centre = np.stack([big * np.cos(pu), 0 * pu, -big * np.sin(pu)], -1)
    pos = centre + small * n
    uv = np.stack([pu / (2 * np.pi), pv / (2 * np.pi)], -1)
    idx = np.arange((nu + 1) * (nv + 1)).reshape(nu + 1, nv + 1)
    tris = []
    for i in range(nu):
        for j in range(nv):
            a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
            tris += [(a, b, c), (a, c, d)]
    return pos.reshape(-1, 3), n.reshape(-1, 3), uv.reshape(-1, 2), np.array(tris)


def vertex_normals(pos, tris):
    """Area-weighted averages of the face normals around each point (vertices repeated at
    the seam and the poles share theirs; a vertex no triangle uses gets its position's
    direction)."""
    _, point = np.unique(np.round(pos, 6), axis=0, return_inverse=True)
    point = point.reshape(-1)
    n = np.zeros((point.max() + 1, 3))
    face = np.cross(pos[tris[:, 1]] - pos[tris[:, 0]], pos[tris[:, 2]] - pos[tris[:, 0]])
    for k in range(3):
        np.add.at(n, point[tris[:, k]], face)
    n = n[point]
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def write_ply(path, pos, normals, uv, tris):
    """A binary little-endian PLY with float positions, normals and `u v`."""
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {len(pos)}\n"
        + "".join(f"property float {c}\n" for c in ["x", "y", "z", "nx", "ny", "nz", "u", "v"])
        + f"element face {len(tris)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    vertices = np.hstack([pos, normals, uv]).astype("<f4")
    with open(path, "wb") as f:
        f.write(header.encode())
        f.write(vertices.tobytes())
        for t in tris:
            f.write(struct.pack("<B3i", 3, *t))


def write_obj(path, pos, faces, normals=None, uv=None, groups=1):
    """An OBJ with `v`, and `vt` (v flipped, since Mitsuba flips OBJ texture coordinates by
    default) and `vn` when given; faces (any vertex count) index all three alike, in
    `groups` runs of equal length, each opened by `g` and `usemtl` when there are several
    (Mitsuba's `obj` shape loads them as one mesh)."""
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in pos]
    lines += [f"vt {u:.6f} {1 - v:.6f}" for u, v in ([] if uv is None else uv)]
    lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in ([] if normals is None else normals)]
    slashes = {(False, False): "{0}", (False, True): "{0}/{0}", (True, True): "{0}/{0}/{0}"}
    corner = slashes[(normals is not None, uv is not None)]
    run = -(-len(faces) // groups)
    for k, f in enumerate(faces):
        if groups > 1 and k % run == 0:
            lines += [f"g part{k // run}", f"usemtl m{k // run}"]
        lines.append("f " + " ".join(corner.format(i + 1) for i in f))
    path.write_text("\n".join(lines) + "\n")


def twisted_quads(pos, nu, nv):
    """The torus grid of `torus(nu, nv)` as quads, its vertices pushed along y by a twist so
    that the quads are not planar (their fan triangulation shows)."""
    pos = pos.copy()
    pos[:, 1] += 0.12 * np.sin(3 * np.arctan2(-pos[:, 2], pos[:, 0]))
    idx = np.arange((nu + 1) * (nv + 1)).reshape(nu + 1, nv + 1)
    quads = [
        (idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1])
        for i in range(nu)
        for j in range(nv)
    ]
    return pos, quads


def hexagon():
    """A unit hexagon in the y = 0 plane, facing +y (counter-clockwise seen from above)."""
    a = np.linspace(0, 2 * np.pi, 7)[:-1]
    pos = np.vstack([[0, 0, 0], np.stack([np.cos(a), 0 * a, -np.sin(a)], -1)])
    tris = np.array([(0, 1 + i, 1 + (i + 1) % 6) for i in range(6)])
    return pos, tris


def write_images():
    """tiles.png: 4 x 4 sRGB colours; photo.jpg: a smooth 16 x 16 sRGB image; roughness.png:
    8 x 8 grey stripes for `alpha`. The JPEG is 4:4:4: chroma upsampling (4:2:0) is tested
    apart, against libjpeg-turbo's decode, by image_io's `jpegs_decode_as_libjpeg_turbo`
    (scripts/jpeg_reference.py); the image crate's decoder, which skeltrace used when this
    scene was made, was a third of a code off there."""
    rng = np.random.default_rng(3)
    tiles = rng.integers(20, 236, size=(4, 4, 3), dtype=np.uint8)
    Image.fromarray(tiles, "RGB").save(DATA / "tiles.png")
    y, x = np.mgrid[0:16, 0:16] / 15
    photo = np.stack([0.2 + 0.7 * x, 0.5 + 0.4 * np.sin(6 * y), 0.9 - 0.6 * x * y], -1)
    Image.fromarray(np.round(255 * photo).astype(np.uint8), "RGB").save(
        DATA / "photo.jpg", quality=92, subsampling=0
    )
    stripes = np.tile(np.array([10, 60, 130, 200, 250, 130, 60, 10], dtype=np.uint8), (8, 1))
    Image.fromarray(stripes, "L").save(DATA / "roughness.png")


def write_inputs():
    """The meshes and images the scenes read."""
    for name, (pos, normals, uv, tris) in [("blob", blob()), ("lamp", blob(5, 3))]:
        write_ply(DATA / f"{name}.ply", pos, normals, uv, tris)
        write_ply(DATA / f"{name}_reversed.ply", pos, normals, uv, tris[:, ::-1])
    pos, normals, uv, tris = torus()
    write_obj(DATA / "torus.obj", pos, tris, normals, uv)
    write_obj(DATA / "torus_reversed.obj", pos, tris[:, ::-1], normals, uv)
    write_obj(DATA / "torus_quads.obj", *twisted_quads(pos, 14, 8), uv=uv, groups=3)
    write_obj(DATA / "hexagon.obj", *hexagon())
    write_images()


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_reference_args(parser)
    parser.add_argument("--inputs-only", action="store_true", help="write the inputs only")
    parser.add_argument("scenes", nargs="*", help=f"some of {', '.join(SCENES)} (default all)")
    args = parser.parse_args()
    unknown = set(args.scenes) - set(SCENES)
    if unknown:
        parser.error(f"unknown scenes {sorted(unknown)} (known: {', '.join(SCENES)})")
    write_inputs()
    if args.inputs_only:
        return 0
    mi.set_variant(args.variant)
    for name in args.scenes or SCENES:
        scene_reference(DATA, name, SPP, TILE, args.seeds, args.variant)
    return 0


if __name__ == "__main__":
    sys.exit(main())

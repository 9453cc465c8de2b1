"""Reference values from Mitsuba 3.9 (scalar_rgb) for skeltrace's bumpmap and normalmap.

Writes, in crates/skeltrace-render/src/bsdfs/testdata/:
- height.png (32x32 grey) and normals.png (32x32 RGB): small smooth test textures, and
  normals_flipy.png (the same normals with y negated, the render test's wrong variant);
- mitsuba_bump_reference.json: for each wrapper configuration (a Mitsuba dict, which the
  Rust test turns into a scene object), eval and pdf at random surface points. Each point
  gives the surface frame (geometric = shading normal n, dp_du, dp_dv, uv) and both
  directions in world space, since Mitsuba's shading tangent (dp_du made orthogonal to n)
  differs from skeltrace's. `wo` is the direction toward the viewer (Mitsuba's si.wi), `wi`
  the light direction (Mitsuba's wo).

With --renders, also renders the scenes of crates/skeltrace-render/tests/data/bump
(`<name>.exr` and `<name>.json` beside each, as scripts/mitsuba_tiles.py describes) for
tests/bump_mitsuba.rs, in the llvm_ad_rgb variant.

Usage: nice -n 10 python3 scripts/mitsuba_bump_reference.py [--renders]
"""

import json
import os
import pathlib
import sys

import drjit as dr
import mitsuba as mi
import numpy as np
from mitsuba_bsdf_reference import to_mitsuba

mi.set_variant("scalar_rgb")
OUT = os.path.join(
    os.path.dirname(__file__), "..", "crates", "skeltrace-render", "src", "bsdfs", "testdata"
)
rng = np.random.default_rng(7)
N = 32


def write_textures():
    """A sum of a few sines: smooth, so that bilinear gradients are moderate."""
    y, x = np.mgrid[0:N, 0:N] / N
    h = 0.5 + 0.25 * np.sin(2 * np.pi * (x + 0.3 * y)) + 0.2 * np.cos(2 * np.pi * 2 * y)
    mi.Bitmap(np.round(255 * np.clip(h, 0, 1)).astype(np.uint8)[:, :, None]).write(
        os.path.join(OUT, "height.png")
    )
    nx = 0.5 * np.sin(2 * np.pi * x)
    ny = 0.4 * np.cos(2 * np.pi * (y + 0.5 * x))
    nz = np.sqrt(np.maximum(1 - nx**2 - ny**2, 0.05))
    n = np.stack([nx, ny, nz], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    for name, sign in [("normals.png", 1), ("normals_flipy.png", -1)]:
        m = n * np.array([1, sign, 1])
        rgb = np.round(255 * (m + 1) / 2).astype(np.uint8)
        mi.Bitmap(rgb, mi.Bitmap.PixelFormat.RGB).write(os.path.join(OUT, name))


HEIGHT = {"type": "bitmap", "filename": "height.png", "raw": True}
NORMALS = {"type": "bitmap", "filename": "normals.png", "raw": True}
ANISO = {"type": "roughconductor", "distribution": "ggx", "alpha_u": 0.1, "alpha_v": 0.4}
CONFIGS = [
    {"type": "bumpmap", "height": HEIGHT, "bsdf": {"type": "diffuse"}},
    {"type": "bumpmap", "height": HEIGHT, "scale": 0.05, "bsdf": ANISO},
    {
        "type": "bumpmap",
        "height": {**HEIGHT, "raw": False, "to_uv": "trs"},
        "scale": 0.02,
        "flip_invalid_normals": False,
        "bsdf": {"type": "diffuse", "reflectance": [0.2, 0.5, 0.8]},
    },
    {
        "type": "bumpmap",
        "height": HEIGHT,
        "scale": 0.1,
        "use_shadowing_function": False,
        "bsdf": {"type": "roughconductor", "distribution": "beckmann", "alpha": 0.3},
    },
    {"type": "normalmap", "normalmap": NORMALS, "bsdf": {"type": "diffuse"}},
    {"type": "normalmap", "normalmap": NORMALS, "bsdf": ANISO},
    {
        "type": "normalmap",
        "normalmap": NORMALS,
        "flip_invalid_normals": False,
        "use_shadowing_function": False,
        "bsdf": {"type": "roughconductor", "distribution": "ggx", "alpha": 0.2},
    },
]


# The uv transform of the configurations whose JSON has a "to_uv" entry.
TO_UV = (
    mi.ScalarTransform4f().translate([0.3, -0.2, 0])
    @ mi.ScalarTransform4f().rotate([0, 0, 1], 30)
    @ mi.ScalarTransform4f().scale([2, 3, 1])
)


def unit(v):
    return v / np.linalg.norm(v)


def random_point():
    """A surface frame: random dp_du, dp_dv (not orthogonal, not unit), n their cross."""
    dp_du = rng.normal(size=3) * rng.uniform(0.5, 2)
    dp_dv = rng.normal(size=3) * rng.uniform(0.5, 2)
    n = unit(np.cross(dp_du, dp_dv))
    uv = rng.uniform(-1, 2, size=2)
    # Mostly above the surface (where a one-sided BSDF answers), a few below.
    wo, wi = (unit(rng.normal(size=3)) for _ in range(2))
    if rng.uniform() < 0.85:
        wo *= np.sign(wo @ n)
    if rng.uniform() < 0.85:
        wi *= np.sign(wi @ n)
    return dp_du, dp_dv, n, uv, wo, wi


def mitsuba_si(dp_du, dp_dv, n, uv, wo):
    si = dr.zeros(mi.SurfaceInteraction3f)
    si.n = mi.Normal3f(*n)
    si.dp_du = mi.Vector3f(*dp_du)
    si.dp_dv = mi.Vector3f(*dp_dv)
    si.uv = mi.Point2f(*uv)
    si.sh_frame = mi.Frame3f(mi.Vector3f(*n))
    si.initialize_sh_frame()
    si.wi = si.to_local(mi.Vector3f(*wo))
    return si


def cases():
    out = []
    ctx = mi.BSDFContext()
    for d in CONFIGS:
        bsdf = mi.load_dict(to_mitsuba(d, TO_UV))
        points = []
        for _ in range(40):
            dp_du, dp_dv, n, uv, wo, wi = random_point()
            si = mitsuba_si(dp_du, dp_dv, n, uv, wo)
            wi_local = si.to_local(mi.Vector3f(*wi))
            f = bsdf.eval(ctx, si, wi_local)
            pdf = bsdf.pdf(ctx, si, wi_local)
            points.append(
                {
                    "dp_du": dp_du.tolist(),
                    "dp_dv": dp_dv.tolist(),
                    "n": n.tolist(),
                    "uv": uv.tolist(),
                    "wo": wo.tolist(),
                    "wi": wi.tolist(),
                    "eval": [float(f[0]), float(f[1]), float(f[2])],
                    "pdf": float(pdf),
                }
            )
        out.append({"bsdf": d, "points": points})
    return out


def renders():
    """References of the render test's scenes (a separate process: another variant)."""
    import subprocess

    code = (
        "import mitsuba as mi, pathlib, sys\n"
        "mi.set_variant('llvm_ad_rgb')\n"
        "from mitsuba_tiles import render_seeds, write_reference\n"
        "d = pathlib.Path(sys.argv[1])\n"
        "for n in ['bumpmap', 'normalmap']:\n"
        "    images, elapsed = render_seeds(mi.load_file(str(d / f'{n}.xml')), 256, 16)\n"
        "    write_reference(d, n, images, 256, 8, elapsed, 'llvm_ad_rgb', {'scene': f'{n}.xml'})\n"
    )
    here = pathlib.Path(__file__).resolve().parent
    data = here.parent / "crates/skeltrace-render/tests/data/bump"
    env = dict(os.environ)
    env.setdefault("DRJIT_LIBLLVM_PATH", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")
    env["PYTHONPATH"] = str(here)
    subprocess.run([sys.executable, "-c", code, str(data)], check=True, env=env)


def main():
    write_textures()
    ref = {"mitsuba": mi.__version__, "cases": cases()}
    with open(os.path.join(OUT, "mitsuba_bump_reference.json"), "w") as f:
        json.dump(ref, f, indent=0)
    if "--renders" in sys.argv[1:]:
        renders()


if __name__ == "__main__":
    main()

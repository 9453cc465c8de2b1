"""Reference values from Mitsuba 3 (scalar_rgb) for skeltrace's BSDF and texture tests.

Writes crates/skeltrace-render/src/bsdfs/testdata/mitsuba_reference.json: for each BSDF
configuration (a Mitsuba dict, which the Rust test turns into a scene object), eval and pdf at
random direction pairs, and for delta BSDFs the sampled direction and weight for given u1.
Also texture values (bitmap and checkerboard) at random uv. The sections "smooth_ext" and
"delta_ext" (transmissive and wrapper BSDFs, textured parameters) are drawn afterwards from
their own random stream, with the texture coordinates of each point, so that adding them left
the earlier sections unchanged. Conventions: `wo` is the
direction toward the viewer (Mitsuba's si.wi), `wi` the light direction (Mitsuba's wo).

Usage: python3 scripts/mitsuba_bsdf_reference.py
"""

import json
import os

import drjit as dr
import mitsuba as mi
import numpy as np

mi.set_variant("scalar_rgb")
ROOT = os.path.join(os.path.dirname(__file__), "..", "crates", "skeltrace-render", "src")
OUT = os.path.join(ROOT, "bsdfs", "testdata")
rng = np.random.default_rng(1)

AL_ETA = [1.65746, 0.880369, 0.521229]
AL_K = [9.22387, 6.26952, 4.837]

SMOOTH = [
    {"type": "diffuse", "reflectance": [0.3, 0.5, 0.7]},
    {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": [0.8, 0.6, 0.2]}},
    {"type": "roughconductor", "distribution": "ggx", "alpha": 0.1, "eta": AL_ETA, "k": AL_K},
    {
        "type": "roughconductor",
        "distribution": "beckmann",
        "alpha": 0.25,
        "eta": AL_ETA,
        "k": AL_K,
        "specular_reflectance": [0.9, 0.8, 0.7],
    },
    {
        "type": "roughconductor",
        "distribution": "ggx",
        "alpha_u": 0.05,
        "alpha_v": 0.3,
        "material": "Au",
    },
    {
        "type": "roughconductor",
        "distribution": "beckmann",
        "alpha_u": 0.4,
        "alpha_v": 0.1,
        "sample_visible": False,
        "material": "Cu",
    },
    {"type": "roughconductor", "distribution": "ggx", "alpha": 0.5, "sample_visible": False},
    {
        "type": "twosided",
        "bsdf": {"type": "roughconductor", "distribution": "ggx", "alpha": 0.2, "material": "Ag"},
    },
    {"type": "plastic", "diffuse_reflectance": [0.2, 0.4, 0.6]},
    {"type": "plastic", "diffuse_reflectance": [0.9, 0.4, 0.1], "nonlinear": True, "int_ior": 1.9},
    {"type": "roughplastic", "diffuse_reflectance": [0.2, 0.4, 0.6]},
    {
        "type": "roughplastic",
        "distribution": "ggx",
        "alpha": 0.3,
        "nonlinear": True,
        "diffuse_reflectance": [0.9, 0.4, 0.1],
        "specular_reflectance": [0.5, 0.5, 0.5],
    },
    {"type": "roughplastic", "distribution": "beckmann", "alpha": 0.05, "int_ior": "water"},
]
DELTA = [
    {"type": "conductor"},
    {"type": "conductor", "material": "Cr"},
    {"type": "conductor", "eta": AL_ETA, "k": AL_K, "specular_reflectance": [0.5, 0.7, 0.9]},
    {"type": "dielectric"},
    {
        "type": "dielectric",
        "int_ior": 1.5,
        "ext_ior": 1.0,
        "specular_transmittance": [0.9, 0.8, 0.7],
        "specular_reflectance": [0.6, 0.7, 0.8],
    },
    {"type": "dielectric", "int_ior": "diamond", "ext_ior": "water"},
    {
        "type": "plastic",
        "diffuse_reflectance": [0.2, 0.4, 0.6],
        "specular_reflectance": [0.7, 0.8, 0.9],
    },
]

TEXELS = {"type": "bitmap", "filename": "texels.png"}
SMOOTH_EXT = [
    {"type": "roughdielectric"},
    {
        "type": "roughdielectric",
        "distribution": "ggx",
        "alpha": 0.3,
        "int_ior": 1.5,
        "ext_ior": 1.0,
    },
    {
        "type": "roughdielectric",
        "distribution": "ggx",
        "alpha_u": 0.1,
        "alpha_v": 0.4,
        "int_ior": "water",
        "specular_reflectance": [0.9, 0.8, 0.7],
        "specular_transmittance": [0.6, 0.7, 0.8],
    },
    {
        "type": "roughdielectric",
        "alpha": 0.2,
        "sample_visible": False,
        "int_ior": 1.33,
        "ext_ior": 1.5,
    },
    {
        "type": "roughdielectric",
        "distribution": "ggx",
        "alpha": 0.5,
        "sample_visible": False,
        "int_ior": "diamond",
    },
    {"type": "roughdielectric", "distribution": "ggx", "alpha": TEXELS},
    {"type": "roughconductor", "distribution": "ggx", "alpha": TEXELS, "eta": AL_ETA, "k": AL_K},
    # Not a checkerboard: Mitsuba 3.9's checkerboard answers eval_1 with its colours swapped.
    {
        "type": "roughconductor",
        "alpha_u": {**TEXELS, "raw": True},
        "alpha_v": 0.2,
        "material": "Au",
    },
    {
        "type": "blendbsdf",
        "weight": 0.3,
        "bsdf_0": {"type": "diffuse", "reflectance": [0.2, 0.6, 0.4]},
        "bsdf_1": {"type": "roughconductor", "distribution": "ggx", "alpha": 0.2},
    },
    {
        "type": "blendbsdf",
        "weight": TEXELS,
        "bsdf_0": {"type": "roughplastic", "diffuse_reflectance": [0.7, 0.3, 0.1]},
        "bsdf_1": {"type": "roughdielectric", "distribution": "ggx", "alpha": 0.25},
    },
    {"type": "mask", "opacity": 0.7, "bsdf": {"type": "diffuse", "reflectance": [0.3, 0.5, 0.7]}},
    {"type": "mask", "opacity": TEXELS, "bsdf": {"type": "roughconductor", "material": "Cu"}},
]
DELTA_EXT = [
    {"type": "thindielectric"},
    {
        "type": "thindielectric",
        "int_ior": 1.7,
        "ext_ior": "water",
        "specular_reflectance": [0.6, 0.7, 0.8],
        "specular_transmittance": [0.9, 0.8, 0.7],
    },
    {"type": "thindielectric", "int_ior": 1.2, "ext_ior": 1.5},
    # Only the pass-through samples are delta; Mitsuba leaves a nested sample's pdf unscaled.
    {"type": "mask", "opacity": 0.4, "bsdf": {"type": "diffuse"}},
]


def to_mitsuba(d, to_uv=None):
    """Our JSON dict -> Mitsuba load_dict dict (colours as rgb, texture files in OUT); a
    `to_uv` entry, a marker in our JSON, becomes the transform `to_uv` when one is given."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out[k] = to_mitsuba(v, to_uv)
        elif isinstance(v, list):
            out[k] = {"type": "rgb", "value": v}
        elif k == "filename":
            out[k] = os.path.join(OUT, v)
        elif k == "to_uv" and to_uv is not None:
            out[k] = to_uv
        else:
            out[k] = v
    return out


def random_dir(upper_fraction):
    v = rng.normal(size=3)
    v /= np.linalg.norm(v)
    if rng.uniform() < upper_fraction:
        v[2] = abs(v[2])
    return v


def si_with(wo, uv=(0.5, 0.5)):
    si = dr.zeros(mi.SurfaceInteraction3f)
    si.wi = mi.Vector3f(*wo)
    si.uv = mi.Point2f(*uv)
    return si


def refracted(wo, eta):
    """Smooth refraction of wo through the plane z = 0 (relative IOR eta, inside over outside)."""
    e = eta if wo[2] > 0 else 1.0 / eta
    cos_t2 = 1.0 - (1.0 - wo[2] ** 2) / (e * e)
    if cos_t2 <= 0.0:
        return np.array([-wo[0], -wo[1], wo[2]])
    return np.array([-wo[0] / e, -wo[1] / e, -np.sign(wo[2]) * np.sqrt(cos_t2)])


def smooth_ext_cases(rng):
    """eval and pdf over the whole sphere, near the reflection and refraction peaks too."""
    cases = []
    ctx = mi.BSDFContext()
    for d in SMOOTH_EXT:
        bsdf = mi.load_dict(to_mitsuba(d))
        # One-sided BSDFs are seen from above, with light mostly from above.
        one_sided = "roughdielectric" not in json.dumps(d)
        pts = []
        for i in range(30):
            wo = rng.normal(size=3)
            wo /= np.linalg.norm(wo)
            if one_sided:
                wo[2] = abs(wo[2])
            if i % 3 == 0:
                wi = np.array([-wo[0], -wo[1], wo[2]]) + 0.15 * rng.normal(size=3)
            elif i % 3 == 1 and not one_sided:
                wi = refracted(wo, 1.5) + 0.15 * rng.normal(size=3)
            else:
                wi = rng.normal(size=3)
                if one_sided and i % 5 != 0:
                    wi[2] = abs(wi[2])
            wi /= np.linalg.norm(wi)
            uv = rng.uniform(size=2)
            si = si_with(wo, uv)
            ev = bsdf.eval(ctx, si, mi.Vector3f(*wi))
            pdf = bsdf.pdf(ctx, si, mi.Vector3f(*wi))
            pts.append(
                {
                    "wo": wo.tolist(),
                    "wi": wi.tolist(),
                    "uv": uv.tolist(),
                    "eval": list(map(float, ev)),
                    "pdf": float(pdf),
                }
            )
        cases.append({"bsdf": d, "points": pts})
    return cases


def smooth_cases():
    cases = []
    ctx = mi.BSDFContext()
    for d in SMOOTH:
        bsdf = mi.load_dict(to_mitsuba(d))
        pts = []
        for i in range(40):
            wo = random_dir(0.9)
            if i % 3 == 0:
                # Near-specular pairs exercise the lobe's peak.
                wi = np.array([-wo[0], -wo[1], wo[2]]) + 0.1 * rng.normal(size=3)
                wi /= np.linalg.norm(wi)
            else:
                wi = random_dir(0.9)
            si = si_with(wo)
            ev = bsdf.eval(ctx, si, mi.Vector3f(*wi))
            pdf = bsdf.pdf(ctx, si, mi.Vector3f(*wi))
            pts.append(
                {
                    "wo": wo.tolist(),
                    "wi": wi.tolist(),
                    "eval": list(map(float, ev)),
                    "pdf": float(pdf),
                }
            )
        cases.append({"bsdf": d, "points": pts})
    return cases


def delta_cases(configs=DELTA, two_sided=("dielectric",)):
    cases = []
    ctx = mi.BSDFContext()
    for d in configs:
        bsdf = mi.load_dict(to_mitsuba(d))
        pts = []
        for i in range(20):
            wo = random_dir(0.5 if d["type"] in two_sided else 1.0)
            u1 = float(rng.uniform())
            u2 = rng.uniform(size=2)
            si = si_with(wo)
            bs, weight = bsdf.sample(ctx, si, u1, mi.Point2f(*u2))
            if not mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta):
                continue  # plastic's diffuse lobe: a different sampling map
            pts.append(
                {
                    "wo": wo.tolist(),
                    "u1": u1,
                    "u2": u2.tolist(),
                    "wi": list(map(float, bs.wo)),
                    "weight": list(map(float, weight)),
                    "pdf": float(bs.pdf),
                    "eta": float(bs.eta),
                }
            )
        cases.append({"bsdf": d, "samples": pts})
    return cases


def texture_cases():
    # A 3x2 8-bit sRGB PNG with distinct texels.
    img = np.array(
        [
            [[10, 200, 30], [250, 0, 128], [60, 60, 60]],
            [[0, 0, 255], [128, 255, 5], [220, 180, 90]],
        ],
        dtype=np.uint8,
    )
    path = os.path.join(OUT, "texels.png")
    mi.Bitmap(img).write(path)
    cases = []
    uvs = [rng.uniform(-1.5, 2.5, size=2).tolist() for _ in range(30)]
    transform = (
        mi.ScalarTransform4f().translate([0.3, -0.2, 0])
        @ mi.ScalarTransform4f().rotate([0, 0, 1], 30)
        @ mi.ScalarTransform4f().scale([2, 3, 1])
    )
    for filt in ["bilinear", "nearest"]:
        for wrap in ["repeat", "mirror", "clamp"]:
            for raw in [False, True]:
                d = {
                    "type": "bitmap",
                    "filename": "texels.png",
                    "filter_type": filt,
                    "wrap_mode": wrap,
                    "raw": raw,
                }
                tex = mi.load_dict({**d, "filename": path})
                cases.append({"texture": d, "values": eval_texture(tex, uvs)})
    tex = mi.load_dict({"type": "bitmap", "filename": path, "to_uv": transform})
    cases.append(
        {
            "texture": {"type": "bitmap", "filename": "texels.png", "to_uv": "trs"},
            "values": eval_texture(tex, uvs),
        }
    )
    tex = mi.load_dict(
        {
            "type": "checkerboard",
            "to_uv": transform,
            "color0": {"type": "rgb", "value": [0.1, 0.2, 0.3]},
            "color1": {"type": "rgb", "value": [0.9, 0.8, 0.7]},
        }
    )
    cases.append(
        {
            "texture": {
                "type": "checkerboard",
                "to_uv": "trs",
                "color0": [0.1, 0.2, 0.3],
                "color1": [0.9, 0.8, 0.7],
            },
            "values": eval_texture(tex, uvs),
        }
    )
    tex = mi.load_dict({"type": "checkerboard"})
    cases.append({"texture": {"type": "checkerboard"}, "values": eval_texture(tex, uvs)})
    return cases


def eval_texture(tex, uvs):
    si = dr.zeros(mi.SurfaceInteraction3f)
    out = []
    for uv in uvs:
        si.uv = mi.Point2f(*uv)
        out.append({"uv": uv, "value": list(map(float, tex.eval(si)))})
    return out


def conductor_presets():
    names = sorted(
        {
            f.split(".")[0]
            for f in os.listdir(os.path.join(os.path.dirname(mi.__file__), "data", "ior"))
            if f.endswith(".eta.spd")
        }
    )
    table = {}
    for m in names:
        p = mi.traverse(mi.load_dict({"type": "conductor", "material": m}))
        table[m] = [list(map(float, p["eta.value"])), list(map(float, p["k.value"]))]
    return table


if __name__ == "__main__":
    os.makedirs(OUT, exist_ok=True)
    ref = {"smooth": smooth_cases(), "delta": delta_cases(), "textures": texture_cases()}
    ref["smooth_ext"] = smooth_ext_cases(np.random.default_rng(2))
    rng = np.random.default_rng(3)  # the module-level stream random_dir draws from
    ref["delta_ext"] = delta_cases(DELTA_EXT, ("thindielectric", "mask"))
    with open(os.path.join(OUT, "mitsuba_reference.json"), "w") as f:
        json.dump(ref, f, indent=0)
    for m, (eta, k) in conductor_presets().items():
        print(
            f'    ("{m}", [{eta[0]:.6}, {eta[1]:.6}, {eta[2]:.6}], [{k[0]:.6}, {k[1]:.6}, {k[2]:.6}]),'
        )

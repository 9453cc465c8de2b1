"""The scenes of the guiding benchmark and what scripts/make-references and
scripts/bench-guiding share: scene settings, Mitsuba 3 progressive rendering, and the
8-bit MSE computed by `skeltrace compare` (the paper's measure, NOTES §8).

Every scene renders from its shared Mitsuba 3 XML file with the same `-D` overrides in
Mitsuba and in skeltrace, so that both see the same camera, resolution and max_depth.
"""

import os
import pathlib
import re
import subprocess
import tempfile
import time
from dataclasses import dataclass

import numpy as np

os.environ.setdefault("DRJIT_LIBLLVM_PATH", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")

ROOT = pathlib.Path(__file__).resolve().parent.parent
SHARED_SCENES = pathlib.Path(os.environ.get("SKELTRACE_SHARED", ROOT.parent / "shared")) / "scenes"
REFERENCES = ROOT / "target" / "references"
# Reference batches take seeds from here on, benchmarks from 0: a benchmark image never
# shares a sample stream with the reference it is measured against.
REFERENCE_SEED = 1_000_000


@dataclass(frozen=True)
class Scene:
    """A benchmark scene: its file under the shared scenes, the `-D` overrides both
    renderers get, and the Mitsuba integrator that converges fastest on it (for the
    reference). A scene with `edits` is a variant of `file`: that file with each `(old,
    new)` text replaced, written under target/scenes/ (so that the shared folder stays as
    it is, and the guiding defaults are chosen on more than its scenes)."""

    file: str
    defines: dict
    reference_integrator: str
    edits: tuple = ()
    name: str = ""

    def path(self):
        source = SHARED_SCENES / self.file
        return write_variant(source, self.name, self.edits) if self.edits else source

    def define_args(self):
        """The overrides as `-D name=value` arguments of skeltrace."""
        return [arg for k, v in self.defines.items() for arg in ("-D", f"{k}={v}")]

    def pixels(self):
        d = self.defines
        return int(d.get("res", d.get("resx"))) * int(d.get("res", d.get("resy")))


def write_variant(source, name, edits):
    """`source` with `edits` applied, at target/scenes/<name>/scene.xml (through a temporary
    name); file names in it are made absolute, so that it finds `source`'s meshes."""
    text = source.read_text()
    for old, new in edits:
        if old not in text:
            raise SystemExit(f"{source}: expected {old!r} in it, to make the variant {name}")
        text = text.replace(old, new)
    text = re.sub(
        r'(<string name="filename" value=")([^"/][^"]*)"',
        lambda m: f'{m.group(1)}{source.parent / m.group(2)}"',
        text,
    )
    out = ROOT / "target" / "scenes" / name / "scene.xml"
    out.parent.mkdir(parents=True, exist_ok=True)
    if not out.exists() or out.read_text() != text:
        tmp = out.with_suffix(".xml.tmp")
        tmp.write_text(text)
        tmp.replace(out)
    return out


# The corridor's view is lit only around the bend: Mitsuba's particle tracer converges far
# faster there than path tracing. Resolutions are small enough for minutes-long runs on
# two cores; each scene keeps its own max_depth.
SCENES = {
    "corridor": Scene("corridor/scene.xml", {"res": "128", "max_depth": "16"}, "ptracer"),
    "cornell-box": Scene(
        "cornell-box/scene.xml", {"resx": "128", "resy": "128", "max_depth": "30"}, "path"
    ),
    "veach-ajar": Scene(
        "veach-ajar/scene.xml", {"resx": "160", "resy": "90", "max_depth": "13"}, "path"
    ),
}

# The corridor's camera, light and their placement, as the variants below change them.
_CORRIDOR_CAMERA = 'origin="0.3, 1.3, 1.0" target="10, 1.1, 1.0"'
_CORRIDOR_LIGHT = '<translate value="9, 1.25, 8.8"/>'

# Two variants of the corridor, so that the guiding's defaults are not chosen on one
# geometry of light: `corridor-reversed` looks from the far end of leg B toward the bend,
# lit by a light at the far end of leg A facing its end wall (the original, mirrored);
# `corridor-ceiling` keeps the camera, with the light on leg B's ceiling facing down,
# halfway along the leg (its light reaches the bend by more paths).
VARIANTS = {
    "corridor-reversed": Scene(
        "corridor/scene.xml",
        {"res": "128", "max_depth": "16"},
        "ptracer",
        edits=(
            (_CORRIDOR_CAMERA, 'origin="9, 1.3, 9.7" target="9, 1.1, 0"'),
            (_CORRIDOR_LIGHT, '<rotate y="1" angle="-90"/><translate value="1.2, 1.25, 1.0"/>'),
        ),
        name="corridor-reversed",
    ),
    "corridor-ceiling": Scene(
        "corridor/scene.xml",
        {"res": "128", "max_depth": "16"},
        "ptracer",
        edits=((_CORRIDOR_LIGHT, '<rotate x="1" angle="90"/><translate value="9, 2.45, 6"/>'),),
        name="corridor-ceiling",
    ),
}

# Every scene make-references knows: the benchmark's and the variants.
ALL_SCENES = {**SCENES, **VARIANTS}


def reference_path(name):
    return REFERENCES / f"{name}.exr"


def mitsuba(variant="llvm_ad_rgb"):
    """The Mitsuba 3 module set to `variant`."""
    import mitsuba as mi

    mi.set_variant(variant)
    return mi


def load(mi, scene, integrator):
    return mi.load_file(str(scene.path()), integrator=integrator, **scene.defines)


def batches(mi, loaded, spps, first_seed):
    """Renders one image per entry of `spps` (seeds first_seed, first_seed + 1, ...) and
    yields each as a float64 array with its render seconds (`.numpy()` waits for the
    result, so the time is the whole render)."""
    for i, spp in enumerate(spps):
        start = time.perf_counter()
        image = np.array(mi.render(loaded, spp=spp, seed=first_seed + i).numpy(), np.float64)
        yield image[:, :, :3], time.perf_counter() - start


def write_exr(mi, path, image):
    """Writes a linear RGB image through a temporary name in the same folder."""
    tmp = path.with_name(path.stem + ".tmp.exr")
    # Synchronously: the default writes in the background, after the rename.
    mi.util.write_bitmap(str(tmp), image.astype(np.float32), write_async=False)
    tmp.replace(path)


def compare(binary, image, reference):
    """`skeltrace compare`'s metrics of two image files: {"mse", "relmse", "srgb8_mse"}."""
    out = subprocess.run(
        [str(binary), "compare", str(image), str(reference)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return {name: float(value) for name, value in (line.split() for line in out.splitlines())}


def compare_arrays(mi, binary, image, reference):
    """`compare` of two in-memory images, through temporary EXR files."""
    with tempfile.TemporaryDirectory() as tmp:
        a, b = pathlib.Path(tmp) / "a.exr", pathlib.Path(tmp) / "b.exr"
        write_exr(mi, a, image)
        write_exr(mi, b, reference)
        return compare(binary, a, b)

"""`render(guiding="skeleton")` gives what `skeltrace render --guiding skeleton` gives: the
same image bits, the sidecar's `guiding` facts, the guide cache, its checks and fallbacks."""

import json

import numpy as np
import pytest

import skeltrace

# The corridor (a built-in scene) 8 pixels wide, its guide on a 40-voxel grid: a guided
# render in a fraction of a second.
CORRIDOR = {"defines": {"res": "8"}, "voxels": 40}

# The sidecar's structural facts of a guide: what the same scene and settings always give.
GUIDE_FACTS = [
    "method",
    "sampling",
    "guide_prob",
    "skeleton_strength",
    "voxels",
    "grid",
    "voxel_size",
    "void_voxels",
    "nodes",
    "edges",
    "squares",
    "cycles",
    "guided_nodes",
    "light_nodes",
]

# A camera at the origin looking down +z in a closed room (a cube of side 4, normals inward)
# lit by a sphere inside it: a convex void, whose every node sees the light.
ROOM = """<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 0, 0" target="0, 0, 1" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="2"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="4"/><integer name="height" value="4"/>
        </film>
    </sensor>
    <shape type="cube">
        <transform name="to_world"><scale value="2"/></transform>
        <boolean name="flip_normals" value="true"/><bsdf type="diffuse"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="1" z="0.5"/><float name="radius" value="0.3"/>
        <emitter type="area"><rgb name="radiance" value="5"/></emitter>
    </shape>
</scene>
"""


@pytest.fixture(autouse=True)
def cache_dir(tmp_path, monkeypatch):
    """The guide cache of each test (and of the command line it runs): a fresh folder, never
    the user's."""
    folder = tmp_path / "cache"
    monkeypatch.setenv("SKELTRACE_CACHE_DIR", str(folder))
    return folder


def bits(image):
    return image.view(np.uint32)


def test01_guided_render_equals_the_command_line(cli, tmp_path):
    images = []
    for settings in [{}, {"guide_prob": 0.5, "skeleton_strength": 2.0}]:
        out = tmp_path / "cli.exr"
        flags = [f"--{k.replace('_', '-')}={v}" for k, v in settings.items()]
        cli(
            "render",
            "corridor",
            "-o",
            out,
            "--spp",
            "2",
            "--seed",
            "3",
            "-D",
            "res=8",
            "--guiding",
            "skeleton",
            "--voxels",
            "40",
            *flags,
        )
        image, info = skeltrace.render(
            "corridor", spp=2, seed=3, guiding="skeleton", **CORRIDOR, **settings
        )
        assert skeltrace.compare(image, out) == {"mse": 0.0, "relmse": 0.0, "srgb8_mse": 0.0}
        sidecar = json.loads(out.with_suffix(".json").read_text())
        assert set(info["guiding"]) == set(sidecar["guiding"])
        for key in GUIDE_FACTS:
            assert info["guiding"][key] == sidecar["guiding"][key], key
        assert info["guiding"]["sampling"] == "mixture"
        assert info["guiding"]["guide_prob"] == settings.get("guide_prob", 0.25)
        assert info["guiding"]["skeleton_strength"] == settings.get("skeleton_strength", 8.0)
        assert "preprocessing_time" in sidecar and "preprocessing_time" in info
        images.append(image)
    # The settings reach the sampling: the images of the two settings differ.
    assert skeltrace.compare(images[0], images[1])["mse"] > 0


def test02_guided_renders_record_the_preprocessing_and_the_cache(cache_dir):
    first, info = skeltrace.render("corridor", spp=1, guiding="skeleton", **CORRIDOR)
    facts = info["guiding"]
    assert facts["method"] == "skeleton" and facts["voxels"] == 40
    assert facts["nodes"] > 10 and len(facts["light_nodes"]) == 1
    assert 0 < info["preprocessing_time"] <= info["time"]
    assert 0 < facts["preprocessing_s"] <= info["preprocessing_time"]
    assert "skeleton" in facts["timings_s"]
    assert facts["cache"] == "miss"
    assert [str(p) for p in cache_dir.iterdir()] == [facts["cache_file"]]
    assert info["warnings"] == []

    second, info = skeltrace.render("corridor", spp=1, guiding="skeleton", **CORRIDOR)
    hit = info["guiding"]
    assert hit["cache"] == "hit" and hit["cache_file"] == facts["cache_file"]
    assert "cache load" in hit["timings_s"] and "skeleton" not in hit["timings_s"]
    assert hit["preprocessing_s"] == pytest.approx(sum(hit["timings_s"].values()), abs=1e-9)
    for key in ["nodes", "edges", "guided_nodes", "light_nodes", "grid", "void_voxels"]:
        assert hit[key] == facts[key], key
    np.testing.assert_array_equal(bits(second), bits(first))

    # cache=False neither reads nor writes it, and builds the same guide.
    third, info = skeltrace.render("corridor", spp=1, guiding="skeleton", cache=False, **CORRIDOR)
    assert info["guiding"]["cache"] == "off" and info["guiding"]["cache_file"] is None
    assert "skeleton" in info["guiding"]["timings_s"]
    assert len(list(cache_dir.iterdir())) == 1
    np.testing.assert_array_equal(bits(third), bits(first))

    # Plain path tracing has no preprocessing to speak of, and its facts say so.
    _, info = skeltrace.render("corridor", spp=1, defines={"res": "8"})
    assert info["guiding"] == {"method": "none"}
    assert 0 <= info["preprocessing_time"] <= info["time"]


@pytest.mark.parametrize(
    "setting, message",
    [
        ({"guiding": "skeletn"}, r"^guiding: unknown method 'skeletn' \(known: none, skeleton\)"),
        ({"guiding": "Skeleton"}, r"^guiding: unknown method"),
        ({"guide_prob": 1.0}, r"^guide_prob: .*\[0, 1\)"),
        ({"guide_prob": -0.1}, r"^guide_prob: "),
        ({"guide_prob": float("nan")}, r"^guide_prob: "),
        ({"skeleton_strength": -1}, r"^skeleton_strength: .*exponent"),
        ({"skeleton_strength": float("inf")}, r"^skeleton_strength: "),
        ({"voxels": 1}, r"^voxels must be between 2 and 2048, found 1"),
        ({"voxels": 4096}, r"^voxels must be between 2 and 2048"),
        ({"voxels": -3}, r"^voxels must be between 2 and 2048, found -3"),
    ],
)
def test03_bad_guiding_settings_are_refused_before_loading(setting, message, tmp_path):
    # Checked before the scene is read: a missing file is not what is reported.
    for guiding in ["none", "skeleton"]:
        with pytest.raises(ValueError, match=message):
            skeltrace.render(tmp_path / "missing.xml", spp=1, **{"guiding": guiding, **setting})


def test04_a_scene_the_guide_cannot_guide_warns_and_renders_plain(tmp_path):
    scene = tmp_path / "room.xml"
    scene.write_text(ROOM)
    plain, info = skeltrace.render(scene)
    assert info["guiding"] == {"method": "none"} and info["warnings"] == []
    assert plain.mean() > 0
    # A 2-voxel grid leaves the camera no empty voxel: no guide, plain path tracing.
    image, info = skeltrace.render(scene, guiding="skeleton", voxels=2)
    facts = info["guiding"]
    assert facts["method"] == "none" and facts["requested"] == "skeleton"
    assert "no empty voxel" in facts["fallback_reason"]
    assert len(info["warnings"]) == 1, info["warnings"]
    warning = info["warnings"][0]
    assert warning.startswith("no skeleton guiding: ") and facts["fallback_reason"] in warning
    assert warning.endswith("rendering plain path tracing")
    np.testing.assert_array_equal(bits(image), bits(plain))


def test05_a_guide_without_importance_points_renders_the_plain_image(tmp_path):
    # In the convex room every node of the void sees the light: no node is guided, and the
    # plain integrator renders (the same numbers drawn, the same image).
    scene = tmp_path / "room.xml"
    scene.write_text(ROOM)
    plain, _ = skeltrace.render(scene)
    image, info = skeltrace.render(scene, guiding="skeleton", voxels=24)
    facts = info["guiding"]
    assert facts["method"] == "skeleton" and facts["sampling"] == "bsdf"
    assert facts["guided_nodes"] == 0 and info["warnings"] == []
    np.testing.assert_array_equal(bits(image), bits(plain))


def test06_the_preprocessing_counts_inside_the_time_budget():
    # A 128-voxel guide, built (not loaded): a quarter of a second in the test build, against
    # passes of 64 samples that take microseconds.
    budget = 0.6
    _, info = skeltrace.render(
        "corridor", time=budget, defines={"res": "8"}, guiding="skeleton", voxels=128, cache=False
    )
    pre = info["preprocessing_time"]
    assert info["guiding"]["cache"] == "off" and pre > 0.05
    # Rendering stops at the budget less the preprocessing: not a budget after it.
    assert budget <= info["time"] < budget + pre / 2

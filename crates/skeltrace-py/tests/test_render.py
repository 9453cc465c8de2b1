"""`render` and `compare` give what the command line gives."""

import json

import numpy as np

import skeltrace


def test01_render_equals_the_command_line(cli, tmp_path):
    out = tmp_path / "cli.exr"
    cli(
        "render",
        "cornell",
        "-o",
        out,
        "--spp",
        "3",
        "--seed",
        "5",
        "-D",
        "resx=24",
        "-D",
        "resy=16",
    )
    image, info = skeltrace.render("cornell", spp=3, seed=5, defines={"resx": "24", "resy": "16"})
    assert image.shape == (16, 24, 3) and image.dtype == np.float32
    assert skeltrace.compare(image, out) == {"mse": 0.0, "relmse": 0.0, "srgb8_mse": 0.0}
    sidecar = json.loads(out.with_suffix(".json").read_text())
    for key in ["spp", "seed", "integrator", "max_depth", "accel", "sampler"]:
        assert info[key] == sidecar[key], key
    assert list(info["resolution"]) == sidecar["resolution"]
    # Another seed gives another image, and compare sees it.
    other, _ = skeltrace.render("cornell", spp=3, seed=6, defines={"resx": "24", "resy": "16"})
    assert skeltrace.compare(other, out)["mse"] > 0


def test02_images_do_not_depend_on_threads():
    defines = {"resx": "20", "resy": "20"}
    one, _ = skeltrace.render("cornell", spp=2, threads=1, defines=defines)
    two, _ = skeltrace.render("cornell", spp=2, threads=2, defines=defines)
    np.testing.assert_array_equal(one, two)


def test03_compare_prints_what_the_command_line_prints(cli, tmp_path):
    a, _ = skeltrace.render("cornell", spp=1, seed=1, defines={"resx": "16", "resy": "16"})
    b, _ = skeltrace.render("cornell", spp=1, seed=2, defines={"resx": "16", "resy": "16"})
    for name, image in [("a", a), ("b", b)]:
        cli(
            "render",
            "cornell",
            "-o",
            tmp_path / f"{name}.exr",
            "--spp",
            "1",
            "--seed",
            "1" if name == "a" else "2",
            "-D",
            "resx=16",
            "-D",
            "resy=16",
        )
    printed = cli("compare", tmp_path / "a.exr", tmp_path / "b.exr").stdout.split()
    metrics = dict(zip(printed[::2], map(float, printed[1::2])))
    ours = skeltrace.compare(a, b)
    for key, value in metrics.items():
        assert abs(ours[key] - value) <= 1e-6 * abs(value) + 1e-12, key
    # Independent check of the linear MSE.
    assert abs(ours["mse"] - np.mean((a.astype(np.float64) - b) ** 2)) < 1e-9

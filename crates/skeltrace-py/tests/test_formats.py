"""Every format round-trips; every bad input raises its exception naming the file."""

import gzip
import json

import nibabel
import numpy as np
import pytest
import tifffile

import skeltrace
from conftest import smooth_noise

# ---------------------------------------------------------------- volumes in


def test01_nifti_volumes_read_with_their_spacing(tmp_path):
    volume = smooth_noise((13, 11, 9), seed=1)
    for dtype in [np.uint8, np.int16, np.uint16, np.int32, np.float32, np.float64]:
        for name in ["v.nii", "v.nii.gz"]:
            image = nibabel.Nifti1Image(volume.astype(dtype) * 3, np.diag([0.5, 0.75, 2.0, 1]))
            image.header.set_zooms((0.5, 0.75, 2.0))
            nibabel.save(image, tmp_path / name)
            data, spacing = skeltrace.read_volume(tmp_path / name)
            np.testing.assert_array_equal(data, volume, err_msg=f"{name} {dtype}")
            assert spacing == (0.5, 0.75, 2.0)
            # The threshold cuts the stored values, strictly above.
            above, _ = skeltrace.read_volume(tmp_path / name, threshold=2.5)
            np.testing.assert_array_equal(above, volume)


def test02_big_endian_nifti_reads_the_same(tmp_path):
    volume = smooth_noise((8, 7, 6), seed=2)
    header = nibabel.Nifti1Header(endianness=">")
    image = nibabel.Nifti1Image(volume.astype(">i2"), np.eye(4), header)
    nibabel.save(image, tmp_path / "b.nii")
    assert tmp_path.joinpath("b.nii").read_bytes()[:4] == (348).to_bytes(4, "big")
    data, _ = skeltrace.read_volume(tmp_path / "b.nii")
    np.testing.assert_array_equal(data, volume)


def test03_tiff_stacks_read_one_page_per_z(tmp_path):
    volume = smooth_noise((12, 10, 7), seed=3)
    # tifffile writes pages as (rows, columns) = (y, x), one page per z.
    pages = np.ascontiguousarray(volume.transpose(2, 1, 0))
    for dtype in [np.uint8, np.uint16, np.float32]:
        for compression in [None, "zlib"]:
            path = tmp_path / "s.tif"
            tifffile.imwrite(
                path,
                pages.astype(dtype) * 9,
                imagej=True,
                resolution=(1 / 0.25, 1 / 0.5),
                metadata={"spacing": 3.0, "unit": "um", "axes": "ZYX"},
                compression=compression,
            )
            data, spacing = skeltrace.read_volume(path)
            np.testing.assert_array_equal(data, volume, err_msg=f"{dtype} {compression}")
            assert spacing == pytest.approx((0.25, 0.5, 3.0)), (dtype, compression)
    # Without ImageJ metadata: x and y from a resolution in centimetres, z 1; a resolution
    # in inches (a print setting) is no voxel size.
    for unit, expected in [("CENTIMETER", (0.01, 0.02, 1.0)), ("INCH", None)]:
        path = tmp_path / "plain.tiff"
        tifffile.imwrite(path, pages.astype(np.uint8), resolution=(100, 50), resolutionunit=unit)
        data, spacing = skeltrace.read_volume(path)
        np.testing.assert_array_equal(data, volume)
        assert spacing == (pytest.approx(expected) if expected else None), unit


def test04_npy_and_raw_read_as_the_command_line_reads_them(tmp_path):
    volume = smooth_noise((9, 8, 7), seed=4)
    np.save(tmp_path / "c.npy", volume)
    np.save(tmp_path / "f.npy", np.asfortranarray(volume.astype(">f8")))
    for name in ["c.npy", "f.npy"]:
        data, spacing = skeltrace.read_volume(tmp_path / name)
        np.testing.assert_array_equal(data, volume)
        assert spacing is None
    (tmp_path / "r.bin").write_bytes(volume.astype("<u2").tobytes(order="C"))
    data, _ = skeltrace.read_volume(
        tmp_path / "r.bin", shape=(9, 8, 7), dtype="<u2", order="z-fastest"
    )
    np.testing.assert_array_equal(data, volume)


def test05_the_spacing_of_a_file_reaches_the_command_lines_output(cli, tmp_path):
    volume = smooth_noise((14, 12, 10), seed=5)
    image = nibabel.Nifti1Image(volume.astype(np.uint8), np.eye(4))
    image.header.set_zooms((0.5, 1.0, 2.0))
    nibabel.save(image, tmp_path / "v.nii.gz")
    cli("skeletonize", tmp_path / "v.nii.gz", "-o", tmp_path / "cli.json", "-q")
    record = json.loads((tmp_path / "cli.json").read_text())
    assert record["spacing"] == [0.5, 1.0, 2.0]
    data, spacing = skeltrace.read_volume(tmp_path / "v.nii.gz")
    s = skeltrace.skeletonize(data, spacing=spacing)
    np.testing.assert_array_equal(s.vertices, np.array(record["vertices"]) * [0.5, 1.0, 2.0])
    # --spacing overrides the file's.
    cli("skeletonize", tmp_path / "v.nii.gz", "-o", tmp_path / "o.json", "--spacing", "1,1,1")
    assert json.loads((tmp_path / "o.json").read_text())["spacing"] == [1.0, 1.0, 1.0]


# ---------------------------------------------------------------- skeletons out


def read_polygons(path):
    """Points and segments of an OBJ, PLY or VTK file written by skeltrace."""
    lines = path.read_text().splitlines()
    if path.suffix == ".obj":
        points = [tuple(map(float, l.split()[1:])) for l in lines if l.startswith("v ")]
        segments = [tuple(int(i) - 1 for i in l.split()[1:]) for l in lines if l.startswith("l ")]
        return points, segments
    if path.suffix == ".ply":
        n = int(next(l for l in lines if l.startswith("element vertex")).split()[2])
        m = int(next(l for l in lines if l.startswith("element edge")).split()[2])
        body = lines[lines.index("end_header") + 1 :]
        points = [tuple(map(float, l.split())) for l in body[:n]]
        return points, [tuple(map(int, l.split())) for l in body[n : n + m]]
    start = next(i for i, l in enumerate(lines) if l.startswith("POINTS"))
    n = int(lines[start].split()[1])
    points = [tuple(map(float, l.split())) for l in lines[start + 1 : start + 1 + n]]
    segments = []
    if any(l.startswith("LINES") for l in lines):
        at = next(i for i, l in enumerate(lines) if l.startswith("LINES"))
        m = int(lines[at].split()[1])
        segments = [tuple(map(int, l.split()[1:])) for l in lines[at + 1 : at + 1 + m]]
    return points, segments


def read_swc(path):
    """Positions and parent links of an SWC file, merged by position."""
    nodes = {}
    edges = set()
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            continue
        n, kind, x, y, z, radius, parent = line.split()
        nodes[int(n)] = ((float(x), float(y), float(z)), float(radius))
        if int(parent) != -1:
            edges.add(frozenset((nodes[int(n)][0], nodes[int(parent)][0])))
    return nodes, edges


def test06_every_skeleton_format_round_trips(tmp_path):
    volume = smooth_noise((22, 20, 18), seed=6)
    spacing = (0.5, 1.25, 2.0)
    s = skeltrace.skeletonize(volume, spacing=spacing)
    assert s.cycles > 0, "the test needs cycles, which SWC must cut and restore"
    positions = [tuple(p) for p in s.vertices]
    edges = {frozenset((positions[a], positions[b])) for a, b in s.edges}

    s.save(tmp_path / "s.json")
    record = json.loads((tmp_path / "s.json").read_text())
    assert record["spacing"] == list(spacing)
    np.testing.assert_array_equal(np.array(record["vertices"]) * spacing, s.vertices)
    assert record["edges"] == s.edges.tolist()
    assert record["squares"] == s.squares.tolist()
    assert (record["components"], record["cycles"]) == (s.components, s.cycles)

    for ext in ["obj", "ply", "vtk"]:
        s.save(tmp_path / f"s.{ext}")
        points, segments = read_polygons(tmp_path / f"s.{ext}")
        assert points[: len(positions)] == positions, ext
        assert {frozenset((points[a], points[b])) for a, b in segments} == edges, ext

    s.save(tmp_path / "s.swc", volume)
    nodes, swc_edges = read_swc(tmp_path / "s.swc")
    assert {p for p, _ in nodes.values()} == set(positions)
    assert swc_edges == edges
    # One repeated node per edge that closes a cycle of the graph.
    assert len(nodes) == len(positions) + len(s.edges) - len(positions) + s.components
    # Radii: the L1 depth of each vertex, times the smallest spacing.
    d1 = skeltrace.distance_l1(volume)
    for p, radius in nodes.values():
        c = np.round(np.array(p) / spacing).astype(int)
        lo, hi = np.maximum(c - 1, 0), np.minimum(c + 1, volume.shape)
        depth = d1[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]].max()
        assert radius == depth * min(spacing)

    s.save(tmp_path / "s.npy")
    np.testing.assert_array_equal(np.load(tmp_path / "s.npy"), s.to_mask())


def test07_the_preview_draws_the_object_under_the_skeleton(tmp_path):
    volume = np.zeros((30, 20, 10), bool)
    volume[5:25, 8:12, 3:7] = True
    s = skeltrace.skeletonize(volume)
    s.save(tmp_path / "with.png", volume)
    s.save(tmp_path / "without.png")
    a, b = (read_png(tmp_path / n) for n in ["with.png", "without.png"])
    grey = np.all(a == [222, 222, 222], axis=2)
    assert grey.sum() > 0 and np.all(b != [222, 222, 222])
    # Where the object is not drawn, the two pictures are the same.
    np.testing.assert_array_equal(a[~grey], b[~grey])


def read_png(path):
    """The pixels of an 8-bit RGB PNG (a minimal decoder: every filter type, no interlace)."""
    import struct
    import zlib

    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    at, chunks = 8, {}
    while at < len(data):
        (n,) = struct.unpack(">I", data[at : at + 4])
        kind = data[at + 4 : at + 8]
        chunks.setdefault(kind, b"")
        chunks[kind] += data[at + 8 : at + 8 + n]
        at += 12 + n
    width, height = struct.unpack(">II", chunks[b"IHDR"][:8])
    raw = zlib.decompress(chunks[b"IDAT"])
    stride = 3 * width
    rows, prev = [], bytearray(stride)
    for y in range(height):
        kind, line = raw[y * (stride + 1)], bytearray(
            raw[y * (stride + 1) + 1 : (y + 1) * (stride + 1)]
        )
        for i in range(stride):
            left = line[i - 3] if i >= 3 else 0
            up, ul = prev[i], prev[i - 3] if i >= 3 else 0
            if kind == 1:
                line[i] = (line[i] + left) & 255
            elif kind == 2:
                line[i] = (line[i] + up) & 255
            elif kind == 3:
                line[i] = (line[i] + (left + up) // 2) & 255
            elif kind == 4:
                p = left + up - ul
                pa, pb, pc = abs(p - left), abs(p - up), abs(p - ul)
                pred = left if pa <= pb and pa <= pc else up if pb <= pc else ul
                line[i] = (line[i] + pred) & 255
        rows.append(bytes(line))
        prev = line
    return np.frombuffer(b"".join(rows), np.uint8).reshape(height, width, 3)


# ---------------------------------------------------------------- bad input


def nifti_header(**fields):
    """A valid little-endian NIfTI-1 header of a 2×2×2 uint8 volume, with `fields` set."""
    header = nibabel.Nifti1Header()
    header.set_data_shape((2, 2, 2))
    header.set_data_dtype(np.uint8)
    header["vox_offset"] = 352
    raw = bytearray(header.binaryblock) + bytes(4)
    for offset, value in fields.items():
        at = int(offset[1:])
        raw[at : at + len(value)] = value
    return bytes(raw)


BAD_FILES = [
    # (file name, bytes, exception, words of the message)
    ("v.npy", b"\x93NUMPY\x01\x00\x10\x00{'descr': '|u1'}  \n", ValueError, ["bad header"]),
    ("v.npy", np.lib.format.magic(1, 0) + b"\x00", ValueError, []),
    ("v.xyz", b"whatever", ValueError, ["unknown volume format"]),
    ("v.nii", b"\x00" * 100, ValueError, ["NIfTI-1 header"]),
    ("v.nii", nifti_header(o344=b"xx1\0") + bytes(8), ValueError, ["magic"]),
    ("v.nii", nifti_header(o344=b"ni1\0") + bytes(8), ValueError, [".hdr"]),
    ("v.nii", nifti_header(o70=(32).to_bytes(2, "little")) + bytes(8), ValueError, ["datatype"]),
    ("v.nii", nifti_header() + bytes(3), ValueError, ["truncated"]),
    ("v.nii", nifti_header() + bytes(8), ValueError, ["no object voxel"]),
    ("v.nii", nifti_header(o112=np.float32(2).tobytes()) + bytes(8), ValueError, ["scl_slope"]),
    ("v.nii.gz", b"not gzip at all", ValueError, []),
    ("v.tif", b"II*\x00garbage", ValueError, ["TIFF"]),
    ("v.tif", b"not a tiff", ValueError, []),
]


@pytest.mark.parametrize("case", range(len(BAD_FILES)))
def test08_bad_files_raise_their_exception_naming_the_file(tmp_path, case):
    name, data, exception, words = BAD_FILES[case]
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(exception) as error:
        skeltrace.read_volume(path)
    message = str(error.value)
    assert message.startswith(str(path)), message
    assert "\n" not in message
    for word in words:
        assert word in message, (word, message)


def test09_bad_arguments_and_missing_files_raise_their_exception(tmp_path):
    volume = smooth_noise((8, 8, 8), seed=9)
    cases = [
        (FileNotFoundError, lambda: skeltrace.read_volume(tmp_path / "missing.npy"), "missing.npy"),
        (ValueError, lambda: skeltrace.skeletonize(np.ones((4, 4))), "3D"),
        (ValueError, lambda: skeltrace.skeletonize(np.zeros((4, 4, 4))), "no object voxel"),
        (ValueError, lambda: skeltrace.skeletonize(np.full((2, 2, 2), np.nan)), "NaN"),
        (ValueError, lambda: skeltrace.skeletonize(volume, variant="fast"), "fast"),
        (ValueError, lambda: skeltrace.skeletonize(volume, spacing=(1, 0, 1)), "spacing"),
        (ValueError, lambda: skeltrace.skeletonize(volume, threads=0), "threads"),
        (ValueError, lambda: skeltrace.skeletonize(volume, threshold=float("nan")), "threshold"),
        (ValueError, lambda: skeltrace.skeletonize(volume.astype(complex)), "data type"),
        (MemoryError, lambda: read_limited(tmp_path, volume), "needs about"),
        (ValueError, lambda: skeltrace.read_volume(tmp_path / "r.bin", shape=(2, 2, 2)), "dtype"),
        (ValueError, lambda: skeltrace.skeletonize(volume).save(tmp_path / "s.stl"), "s.stl"),
        (
            FileNotFoundError,
            lambda: skeltrace.skeletonize(volume).save(tmp_path / "no/s.json"),
            "s.json",
        ),
        (ValueError, lambda: skeltrace.render("cornell", spp=0), "spp"),
        (ValueError, lambda: skeltrace.render("cornell", accel="fastest"), "fastest"),
        (ValueError, lambda: skeltrace.compare(np.zeros((2, 2, 3)), np.zeros((2, 3, 3))), "size"),
        (
            FileNotFoundError,
            lambda: skeltrace.compare(tmp_path / "a.exr", tmp_path / "b.exr"),
            "a.exr",
        ),
    ]
    for k, (exception, call, word) in enumerate(cases):
        with pytest.raises(exception) as error:
            call()
        assert word in str(error.value), (k, str(error.value))
    # Nothing half-written was left behind by the failed save.
    assert not list(tmp_path.glob(".s.*"))


def read_limited(tmp_path, volume):
    np.save(tmp_path / "v.npy", volume)
    return skeltrace.read_volume(tmp_path / "v.npy", memory_limit=1000)


def test10_a_bad_scene_raises_a_located_value_error(tmp_path):
    scene = tmp_path / "s.xml"
    scene.write_text('<scene version="3.0.0">\n  <shape type="teapot"/>\n</scene>\n')
    with pytest.raises(ValueError) as error:
        skeltrace.render(scene, spp=1)
    assert str(scene) in str(error.value) and "teapot" in str(error.value)

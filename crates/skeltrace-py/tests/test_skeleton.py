"""`skeletonize` and the maps against the command line and independent references."""

import json

import networkx as nx
import numpy as np
import pytest
import scipy.ndimage as ndi

import skeltrace
from conftest import smooth_noise

# ---------------------------------------------------------------- independent references


def taxicab_d1(volume):
    """D1 by SciPy: the outside of the grid counts as background, hence the padding."""
    padded = np.pad(volume, 1)
    return ndi.distance_transform_cdt(padded, metric="taxicab")[1:-1, 1:-1, 1:-1]


def brute_opening(volume):
    """Ω1(x) = max{D1(y) : d1(x, y) < D1(y)}, by trying every pair (tiny volumes only)."""
    d1 = taxicab_d1(volume).astype(int)
    points = np.argwhere(volume)
    omega = np.zeros(volume.shape, int)
    for x in points:
        dist = np.abs(points - x).sum(axis=1)
        radii = d1[tuple(points.T)]
        inside = dist < radii
        omega[tuple(x)] = radii[inside].max()
    return omega


def closure_betti(volume):
    """(b0, b1) of the cubical complex of the voxels' closed cubes, independently of the
    thinning: b0 from 26-connected labelling, b2 from the bounded 6-connected background
    components, and b1 = b0 + b2 - χ with χ counted face by face."""
    v = np.pad(volume, 1).astype(bool)
    b0 = ndi.label(v, structure=np.ones((3, 3, 3)))[1]
    background, n = ndi.label(~v)  # 6-connected, the padding is one outer component
    b2 = n - 1
    # A face anchored at corner c (0..X per axis) spanning the axes of `mask` is present
    # iff one of the voxels c - δ, δ a set of the other axes, is: voxel c - δ is at padded
    # index c + 1 - δ. Faces anchored at X along an axis they span read the padding.
    chi = 0
    for mask in range(8):
        free = [t for t in range(3) if not mask >> t & 1]
        present = np.zeros(tuple(n - 1 for n in v.shape), bool)
        for delta in range(1 << len(free)):
            shift = [0, 0, 0]
            for k, t in enumerate(free):
                shift[t] = delta >> k & 1
            present |= v[tuple(slice(1 - s, n - s) for s, n in zip(shift, v.shape))]
        chi += (-1) ** bin(mask).count("1") * int(present.sum())
    return b0, b0 + b2 - chi


def graph_of(skeleton):
    """Vertices (as tuples) and edges (as frozensets of positions) of a skeleton."""
    v = [tuple(p) for p in skeleton.vertices]
    return set(v), {frozenset((v[a], v[b])) for a, b in skeleton.edges}


# ---------------------------------------------------------------- tests


def test01_same_result_as_the_command_line(cli, tmp_path):
    volume = smooth_noise((40, 36, 32), seed=7)
    np.save(tmp_path / "v.npy", volume)
    for variant in skeltrace.VARIANTS:
        out = tmp_path / f"cli-{variant}.json"
        cli("skeletonize", tmp_path / "v.npy", "-o", out, "--variant", variant, "--quiet")
        s = skeltrace.skeletonize(volume, variant=variant)
        s.save(tmp_path / "py.json")
        a, b = (json.loads(p.read_text()) for p in [out, tmp_path / "py.json"])
        for record in (a, b):
            record.pop("timings_s")
        assert a == b, variant
        assert a["vertices"] == s.vertices.astype(int).tolist()
        assert a["edges"] == s.edges.tolist()
        assert (a["components"], a["cycles"]) == (s.components, s.cycles)


def test02_every_output_format_is_the_command_lines(cli, tmp_path):
    volume = smooth_noise((24, 20, 16), seed=3)
    np.save(tmp_path / "v.npy", volume)
    s = skeltrace.skeletonize(volume, spacing=(0.5, 1.0, 2.0))
    for ext in ["obj", "ply", "vtk", "swc", "npy", "png"]:
        cli_out, py_out = tmp_path / f"cli.{ext}", tmp_path / f"py.{ext}"
        cli("skeletonize", tmp_path / "v.npy", "-o", cli_out, "--spacing", "0.5,1,2", "-q")
        s.save(py_out, volume)
        assert cli_out.read_bytes() == py_out.read_bytes(), ext


def test03_d1_equals_scipys_taxicab_transform():
    for seed in range(6):
        rng = np.random.default_rng(seed)
        shape = tuple(rng.integers(1, 30, 3))
        volume = smooth_noise(shape, seed, fill=rng.uniform(0.2, 0.9), passes=int(seed % 3))
        if not volume.any():
            continue
        np.testing.assert_array_equal(skeltrace.distance_l1(volume), taxicab_d1(volume))


def test04_opening_equals_its_definition():
    for seed in range(5):
        volume = smooth_noise((7, 6, 5), seed, fill=0.6, passes=1)
        np.testing.assert_array_equal(skeltrace.opening_l1(volume), brute_opening(volume))


def test05_topology_is_the_inputs():
    for seed in range(8):
        rng = np.random.default_rng(100 + seed)
        shape = tuple(rng.integers(6, 28, 3))
        volume = smooth_noise(shape, seed, fill=rng.uniform(0.3, 0.7), passes=1 + seed % 2)
        if not volume.any():
            continue
        b0, b1 = closure_betti(volume)
        for variant in skeltrace.VARIANTS:
            s = skeltrace.skeletonize(volume, variant=variant)
            assert (s.components, s.cycles) == (b0, b1), (seed, variant)
            graph = s.to_networkx()
            assert nx.number_connected_components(graph) == b0
            if len(s.squares) == 0:
                # A thin skeleton's graph has the input's cycles.
                assert len(nx.cycle_basis(graph)) == b1


def test06_to_networkx_has_the_graphs_cycles_and_positions():
    x, y, z = np.ogrid[:40, :40, :16]
    torus = (np.hypot(x - 19.5, y - 19.5) - 12) ** 2 + (z - 7.5) ** 2 < 25
    s = skeltrace.skeletonize(torus, spacing=(1, 2, 3))
    graph = s.to_networkx()
    assert len(nx.cycle_basis(graph)) == s.cycles == 1
    assert graph.number_of_nodes() == len(s.vertices)
    assert graph.number_of_edges() == len(s.edges)
    for i, p in enumerate(s.vertices):
        assert graph.nodes[i]["pos"] == tuple(p)
    assert graph.graph["spacing"] == (1, 2, 3)
    # Positions are corner coordinates times the spacing.
    unscaled = skeltrace.skeletonize(torus)
    np.testing.assert_array_equal(s.vertices, unscaled.vertices * [1, 2, 3])


def test07_memory_layouts_and_types_give_the_same_skeleton():
    volume = smooth_noise((30, 26, 22), seed=11)
    reference = graph_of(skeltrace.skeletonize(np.ascontiguousarray(volume)))
    big = np.zeros((60, 52, 44), np.uint8)
    big[::2, 1::2, ::2] = volume
    views = {
        "fortran": np.asfortranarray(volume),
        "strided": big[::2, 1::2, ::2],
        "transposed twice": np.ascontiguousarray(volume.transpose(2, 0, 1)).transpose(1, 2, 0),
        "reversed copy": np.ascontiguousarray(volume[::-1])[::-1],
        "int16": volume.astype(np.int16) * 7,
        "float32": volume.astype(np.float32),
        "big-endian": volume.astype(">u2"),
    }
    for name, view in views.items():
        assert graph_of(skeltrace.skeletonize(view)) == reference, name
    # A threshold cuts values as the command line does: strictly above.
    levels = volume.astype(np.float64) * 3.0 + 0.5
    assert graph_of(skeltrace.skeletonize(levels, threshold=0.5)) == reference
    assert graph_of(skeltrace.skeletonize(levels, threshold=3.4)) == reference


def test08_mask_and_branches_describe_the_skeleton():
    volume = smooth_noise((20, 18, 16), seed=5)
    s = skeltrace.skeletonize(volume)
    mask = s.to_mask()
    assert mask.shape == volume.shape and mask.dtype == np.uint8
    # Every marked voxel touches a skeleton vertex, and every vertex marks its voxels.
    corners = s.vertices.astype(int)
    expected = np.zeros(volume.shape, bool)
    for c in corners:
        lo = np.maximum(c - 1, 0)
        hi = np.minimum(c + 1, volume.shape)
        expected[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] = True
    np.testing.assert_array_equal(mask.astype(bool), expected)
    # Branches cover every edge exactly once.
    covered = [frozenset(p) for b in s.branches for p in zip(b[:-1], b[1:])]
    assert sorted(map(sorted, covered)) == sorted(map(sorted, map(frozenset, s.edges.tolist())))
    assert s.stats["branches"] == len(s.branches)


def test09_collapse_dates_follow_their_definitions():
    volume = smooth_noise((9, 8, 7), seed=2, fill=0.6, passes=1)
    birth, death, lifespan = skeltrace.collapse_dates(volume)
    assert birth.shape == tuple(2 * n + 1 for n in volume.shape)
    # The faces present are exactly those of the closure of the voxels' cubes.
    cubes = birth[1::2, 1::2, 1::2] != skeltrace.ABSENT
    np.testing.assert_array_equal(cubes, volume)
    present = birth != skeltrace.ABSENT
    assert (death[~present] == skeltrace.ABSENT).all()
    finite = present & (death != skeltrace.INFINITE)
    np.testing.assert_array_equal(lifespan[finite], death[finite] - birth[finite])
    assert (birth[finite] <= death[finite]).all()
    # Cubes are facets of the complex: born at 0; a cube dies no earlier than layer D1.
    assert (birth[1::2, 1::2, 1::2][volume] == 0).all()
    d1 = skeltrace.distance_l1(volume)
    assert (death[1::2, 1::2, 1::2][volume] >= d1[volume]).all()

#!/usr/bin/env python3
"""Reference data for skeltrace's `.serialized` reader, from Mitsuba 3.

Writes crates/skeltrace-scene/tests/data/two-meshes.serialized with its own encoder (numpy and
zlib, independent of skeltrace's reader): mesh 0 a single-precision quad pair with normals and
texture coordinates, version 4; mesh 1 a double-precision tetrahedron with vertex colours and
the face-normals flag (which Mitsuba 3 ignores). Then loads each mesh with Mitsuba's `serialized` plugin and writes what
Mitsuba read (positions, faces, normals, texture coordinates) to two-meshes.json, which
`tests/meshes.rs` compares with skeltrace's reader.

Usage: scripts/mitsuba_serialized_reference.py
"""

import json
import pathlib
import struct
import zlib

import mitsuba as mi
import numpy as np

OUT = pathlib.Path(__file__).resolve().parent.parent / "crates/skeltrace-scene/tests/data"


def mesh_bytes(flags, name, positions, normals, uvs, colors, faces, double):
    dtype = "<f8" if double else "<f4"
    body = struct.pack("<I", flags) + name.encode() + b"\0"
    body += struct.pack("<QQ", len(positions), len(faces))
    for array in (positions, normals, uvs, colors):
        if array is not None:
            body += np.asarray(array, dtype=dtype).tobytes()
    body += np.asarray(faces, dtype="<u4").tobytes()
    return struct.pack("<HH", 0x041C, 4) + zlib.compress(body)


def main():
    quad = dict(
        positions=[[0, 0, 0], [2, 0, 0], [2, 1, 0.5], [0, 1, 0.5]],
        normals=[[0, -0.5, 1], [0, -0.5, 1], [0.1, -0.4, 1], [0, -0.5, 1.2]],
        uvs=[[0, 0], [1, 0], [1, 0.75], [0, 0.75]],
        colors=None,
        faces=[[0, 1, 2], [0, 2, 3]],
    )
    tetra = dict(
        positions=[[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.25, 0.25, 1.125]],
        normals=None,
        uvs=None,
        colors=[[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]],
        faces=[[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
    )
    meshes = [
        mesh_bytes(0x0001 | 0x0002 | 0x1000, "quad", double=False, **quad),
        mesh_bytes(0x0008 | 0x0010 | 0x2000, "tetra", double=True, **tetra),
    ]
    data = b"".join(meshes)
    offsets = np.cumsum([0] + [len(m) for m in meshes[:-1]]).astype("<u8")
    data += offsets.tobytes() + struct.pack("<I", len(meshes))
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / "two-meshes.serialized"
    path.write_bytes(data)

    mi.set_variant("scalar_rgb")
    reference = []
    for index in range(len(meshes)):
        shape = mi.load_dict({"type": "serialized", "filename": str(path), "shape_index": index})
        params = mi.traverse(shape)
        entry = {
            "positions": np.array(params["vertex_positions"]).reshape(-1, 3).tolist(),
            "faces": np.array(params["faces"]).reshape(-1, 3).tolist(),
        }
        if shape.has_vertex_texcoords():
            entry["uvs"] = np.array(params["vertex_texcoords"]).reshape(-1, 2).tolist()
        if index == 0:
            # Mitsuba stores the file's normals normalised; mesh 1 has none in the file
            # (Mitsuba would compute them; skeltrace does that later, in the renderer).
            entry["normals"] = np.array(params["vertex_normals"]).reshape(-1, 3).tolist()
        reference.append(entry)
    (OUT / "two-meshes.json").write_text(json.dumps(reference) + "\n")
    print(f"wrote {path} ({len(data)} bytes) and two-meshes.json")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""ply_canonical.py: print a digest of a binary PLY that bccvdb wrote that does not depend on how
its points are numbered: the number of points, then every face, in order, as its corners'
positions in its own corner order (scripts/same_meshes.sh with POINT_ORDER=any)."""
import hashlib
import struct
import sys


def digest(path):
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    if "format binary_little_endian 1.0" not in header:
        sys.exit(f"{path}: not a binary little-endian PLY")
    vertices = faces = 0
    vertex_props = []
    element = None
    for line in header:
        words = line.split()
        if words[:1] == ["element"]:
            element = words[1]
            if element == "vertex":
                vertices = int(words[2])
            elif element == "face":
                faces = int(words[2])
        elif words[:1] == ["property"] and element == "vertex":
            vertex_props.append(words[1])
    if any(p != "float" for p in vertex_props):
        sys.exit(f"{path}: vertex properties other than floats")
    stride = 4 * len(vertex_props)
    pos = [data[end + i * stride:end + i * stride + 12] for i in range(vertices)]
    h = hashlib.md5()
    h.update(struct.pack("<Q", vertices))
    at = end + vertices * stride
    for _ in range(faces):
        n = data[at]
        idx = struct.unpack_from(f"<{n}i", data, at + 1)
        at += 1 + 4 * n
        h.update(bytes([n]))
        for i in idx:
            h.update(pos[i])
    return h.hexdigest()


if __name__ == "__main__":
    print(digest(sys.argv[1]))

#!/usr/bin/env python3
"""Writes the small data files the comparison scenes use into data/ (not committed). Needs only
numpy and Pillow-free Python: a serialized mesh written to the format's description, BMP and
TGA textures, a BMP normal map. Mitsuba 3 reading the same files is part of the check."""
import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "data")


def serialized(path, meshes, version=4):
    """meshes: list of (positions, faces, uvs or None, normals or None)."""
    out = bytearray()
    offsets = []
    for pos, faces, uvs, normals in meshes:
        offsets.append(len(out))
        out += struct.pack("<HH", 0x041C, version)
        flags = 0x1000 | (0x0002 if uvs else 0) | (0x0001 if normals else 0)
        raw = bytearray(struct.pack("<I", flags))
        if version == 4:
            raw += b"mesh\0"
        raw += struct.pack("<QQ", len(pos), len(faces))
        for p in pos:
            raw += struct.pack("<3f", *p)
        if normals:
            for n in normals:
                raw += struct.pack("<3f", *n)
        if uvs:
            for t in uvs:
                raw += struct.pack("<2f", *t)
        for f in faces:
            raw += struct.pack("<3I", *f)
        out += zlib.compress(bytes(raw))
    for o in offsets:
        out += struct.pack("<Q" if version == 4 else "<I", o)
    out += struct.pack("<I", len(meshes))
    with open(path, "wb") as f:
        f.write(out)


def torus(R=0.6, r=0.25, nu=48, nv=24):
    pos, uvs, nrm, faces = [], [], [], []
    for i in range(nu + 1):
        for j in range(nv + 1):
            u, v = 2 * math.pi * i / nu, 2 * math.pi * j / nv
            c = (math.cos(u), math.sin(u))
            pos.append(((R + r * math.cos(v)) * c[0], (R + r * math.cos(v)) * c[1], r * math.sin(v)))
            nrm.append((math.cos(v) * c[0], math.cos(v) * c[1], math.sin(v)))
            uvs.append((i / nu, j / nv))
    for i in range(nu):
        for j in range(nv):
            a, b = i * (nv + 1) + j, (i + 1) * (nv + 1) + j
            faces += [(a, b, b + 1), (a, b + 1, a + 1)]
    return pos, faces, uvs, nrm


def obj(path, mesh):
    """An OBJ file with positions, uvs and normals (1-based, v/vt/vn on every corner)."""
    pos, faces, uvs, nrm = mesh
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in pos]
    lines += [f"vt {u:.6f} {v:.6f}" for u, v in uvs]
    lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in nrm]
    lines += ["f " + " ".join(f"{i + 1}/{i + 1}/{i + 1}" for i in f) for f in faces]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def image_rgb(w, h):
    """A colourful test pattern, rows top to bottom, as (r, g, b) bytes."""
    px = []
    for y in range(h):
        for x in range(w):
            px.append((int(255 * x / (w - 1)), int(255 * y / (h - 1)), 255 if (x // 4 + y // 4) % 2 else 40))
    return px


def normal_pixels(w, h, k=3, s=0.35):
    """Normals of the height field sin(2 pi k x) sin(2 pi k y), encoded as (n + 1) / 2."""
    px = []
    for y in range(h):
        for x in range(w):
            u, v = (x + 0.5) / w, (y + 0.5) / h
            dx = 2 * math.pi * k * math.cos(2 * math.pi * k * u) * math.sin(2 * math.pi * k * v) * s / (2 * math.pi * k)
            dy = 2 * math.pi * k * math.sin(2 * math.pi * k * u) * math.cos(2 * math.pi * k * v) * s / (2 * math.pi * k)
            n = (-dx, -dy, 1.0)
            ln = math.sqrt(sum(c * c for c in n))
            px.append(tuple(int(round(255 * (c / ln + 1) / 2)) for c in n))
    return px


def bmp(path, w, h, px=None):
    px = px or image_rgb(w, h)
    row = (w * 3 + 3) & ~3
    data = bytearray()
    for y in range(h - 1, -1, -1):  # bottom-up
        line = bytearray()
        for x in range(w):
            r, g, b = px[y * w + x]
            line += bytes((b, g, r))
        data += line + b"\0" * (row - len(line))
    header = struct.pack("<2sIHHI", b"BM", 54 + len(data), 0, 0, 54)
    info = struct.pack("<IiiHHIIiiII", 40, w, h, 1, 24, 0, len(data), 2835, 2835, 0, 0)
    with open(path, "wb") as f:
        f.write(header + info + data)


def tga(path, w, h):
    px = image_rgb(w, h)
    header = struct.pack("<BBBHHBHHHHBB", 0, 0, 2, 0, 0, 0, 0, 0, w, h, 24, 0x20)  # top-left origin
    data = bytearray()
    for r, g, b in px:
        data += bytes((b, g, r))
    footer = b"\0" * 8 + b"TRUEVISION-XFILE.\0"  # TGA 2.0: Mitsuba 3 recognises the format by it
    with open(path, "wb") as f:
        f.write(header + data + footer)


def attribute_ply(path, nu=24, nv=12):
    """A UV sphere with per-vertex colours (float r g b) and a per-face weight (weight_x: Mitsuba's
    face_weight); triangles only, as Mitsuba's PLY reader takes no polygons."""
    verts, faces = [], []
    for j in range(nv + 1):
        th = math.pi * j / nv
        for i in range(nu):
            ph = 2 * math.pi * i / nu
            p = (math.sin(th) * math.cos(ph), math.cos(th), math.sin(th) * math.sin(ph))
            verts.append((p, (0.5 + 0.5 * p[0], 0.5 + 0.5 * p[1], 0.5 - 0.5 * p[2])))
    for j in range(nv):
        for i in range(nu):
            a, b = j * nu + i, j * nu + (i + 1) % nu
            c, d = a + nu, b + nu
            w = ((i // 3 + j // 2) % 2) * 0.9 + 0.05
            faces.append(([a, c, d], w))
            faces.append(([a, d, b], w))
    with open(path, "w") as f:
        f.write("ply\nformat ascii 1.0\n")
        f.write(f"element vertex {len(verts)}\nproperty float x\nproperty float y\nproperty float z\n")
        f.write("property float r\nproperty float g\nproperty float b\n")
        f.write(f"element face {len(faces)}\nproperty list uchar int vertex_indices\nproperty float weight_x\nend_header\n")
        for p, c in verts:
            f.write("%.6f %.6f %.6f %.4f %.4f %.4f\n" % (p + c))
        for idx, w in faces:
            f.write(f"{len(idx)} {' '.join(map(str, idx))} {w}\n")


def main():
    os.makedirs(DATA, exist_ok=True)
    quad = ([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], [(0, 1, 2), (0, 2, 3)], [(0, 0), (1, 0), (1, 1), (0, 1)], None)
    serialized(os.path.join(DATA, "two.serialized"), [quad, torus()])
    obj(os.path.join(DATA, "torus.obj"), torus(0.5, 0.2, 32, 16))
    bmp(os.path.join(DATA, "pattern.bmp"), 32, 16)
    tga(os.path.join(DATA, "pattern.tga"), 32, 16)
    bmp(os.path.join(DATA, "normals.bmp"), 48, 48, normal_pixels(48, 48))
    attribute_ply(os.path.join(DATA, "attributes.ply"))
    bumps = [(v, v, v) for j in range(64) for i in range(64)
             for v in [int(127.5 + 127 * math.sin(2 * math.pi * i / 16) * math.cos(2 * math.pi * j / 21))]]
    bmp(os.path.join(DATA, "bumps.bmp"), 64, 64, bumps)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""A scene of millions of triangles, rendered by Caustica and by Mitsuba 3 in the same run.

A displaced glass sphere of 2000 x 1000 vertices (about 4 million triangles, in a binary PLY)
stands in a Cornell box lit by a ceiling light. Both renderers load the same scene file and
render it with their path tracer at 256 x 256 and 64 spp (max_depth 8). Reported per renderer:
wall-clock time of the whole process (load + build + render) and its peak resident memory.
Before each run the scene files are read through once, so that neither renderer pays for
reading them from disk.

    python3 benches/large_mesh.py [--caustica target/release/caustica] [--rows 1000] [--no-mitsuba]

Mitsuba 3 is run when `import mitsuba` works (`pip install mitsuba==3.9.1`), with its llvm_ad_rgb
variant (needs libLLVM, e.g. `apt-get install libllvm19`). The mesh and scene are written to
target/large_mesh/ (about 100 MB) and reused.
"""
import argparse, math, os, struct, subprocess, sys, time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def write_ply(path, cols, rows):
    """A unit sphere displaced along its normal, cols x rows vertices, as a binary PLY."""
    verts = bytearray()
    for j in range(rows):
        theta = math.pi * j / (rows - 1)
        for i in range(cols):
            phi = 2.0 * math.pi * i / cols
            d = 1.0 + 0.06 * math.sin(9 * phi) * math.sin(7 * theta) + 0.02 * math.sin(31 * phi + 17 * theta)
            st = math.sin(theta)
            verts += struct.pack('<fff', d * st * math.cos(phi), d * math.cos(theta), d * st * math.sin(phi))
    faces = bytearray()
    nf = 0
    for j in range(rows - 1):
        for i in range(cols):
            a, b = j * cols + i, j * cols + (i + 1) % cols
            c, d = a + cols, b + cols
            if j > 0:
                faces += struct.pack('<Biii', 3, a, c, b); nf += 1
            if j < rows - 2:
                faces += struct.pack('<Biii', 3, b, c, d); nf += 1
    header = (f'ply\nformat binary_little_endian 1.0\nelement vertex {cols * rows}\n'
              'property float x\nproperty float y\nproperty float z\n'
              f'element face {nf}\nproperty list uchar int vertex_indices\nend_header\n')
    with open(path + '.tmp', 'wb') as f:
        f.write(header.encode()); f.write(verts); f.write(faces)
    os.replace(path + '.tmp', path)
    return nf


SCENE = '''<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <sensor type="perspective"><float name="fov" value="39.3"/>
        <transform name="to_world"><lookat origin="0, 1, 3.9" target="0, 1, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
        <film type="hdrfilm"><integer name="width" value="256"/><integer name="height" value="256"/><rfilter type="box"/></film>
    </sensor>
    <bsdf type="twosided" id="white"><bsdf type="diffuse"><rgb name="reflectance" value="0.725, 0.71, 0.68"/></bsdf></bsdf>
    <bsdf type="twosided" id="red"><bsdf type="diffuse"><rgb name="reflectance" value="0.63, 0.065, 0.05"/></bsdf></bsdf>
    <bsdf type="twosided" id="green"><bsdf type="diffuse"><rgb name="reflectance" value="0.14, 0.45, 0.091"/></bsdf></bsdf>
    <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><translate y="0"/></transform><ref id="white"/></shape>
    <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="90"/><translate y="2"/></transform><ref id="white"/></shape>
    <shape type="rectangle"><transform name="to_world"><translate y="1" z="-1"/></transform><ref id="white"/></shape>
    <shape type="rectangle"><transform name="to_world"><rotate y="1" angle="90"/><translate x="-1" y="1"/></transform><ref id="red"/></shape>
    <shape type="rectangle"><transform name="to_world"><rotate y="1" angle="-90"/><translate x="1" y="1"/></transform><ref id="green"/></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="0.25"/><rotate x="1" angle="90"/><translate y="1.99"/></transform>
        <emitter type="area"><rgb name="radiance" value="17, 12, 4"/></emitter></shape>
    <shape type="ply"><string name="filename" value="sphere.ply"/>
        <transform name="to_world"><scale value="0.55"/><translate y="0.65"/></transform>
        <bsdf type="dielectric"><float name="int_ior" value="1.5"/></bsdf></shape>
</scene>
'''

MITSUBA = '''
import sys, mitsuba as mi
mi.set_variant("llvm_ad_rgb")
scene = mi.load_file(sys.argv[1])
img = mi.render(scene, spp=64)
mi.util.write_bitmap(sys.argv[2], img)
'''


def warm(paths):
    """Reads the files through once, so that neither renderer's run includes reading them from
    disk (the system may drop them from its cache between runs, and whichever renderer ran
    first after that would pay for it)."""
    for path in paths:
        with open(path, 'rb') as f:
            while f.read(1 << 24):
                pass


def measure(cmd):
    """Wall time and peak RSS (MiB) of one child process."""
    t0 = time.time()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, ru = os.wait4(p.pid, 0)
    dt = time.time() - t0
    err = p.stderr.read().decode(errors='replace')
    if status != 0:
        raise RuntimeError(f'{cmd[0]} failed:\n{err}')
    return dt, ru.ru_maxrss / 1024.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--caustica', default=os.path.join(ROOT, 'target/release/caustica'))
    ap.add_argument('--rows', type=int, default=1000)
    ap.add_argument('--no-mitsuba', action='store_true')
    ap.add_argument('--runs', type=int, default=1)
    a = ap.parse_args()
    out = os.path.join(ROOT, 'target/large_mesh')
    os.makedirs(out, exist_ok=True)
    ply = os.path.join(out, 'sphere.ply')
    cols = 2 * a.rows
    stamp = os.path.join(out, f'sphere-{cols}x{a.rows}')
    if not os.path.exists(stamp):
        print(f'writing {cols} x {a.rows} vertices ...', file=sys.stderr)
        nf = write_ply(ply, cols, a.rows)
        open(stamp, 'w').write(str(nf))
    nf = int(open(stamp).read())
    scene = os.path.join(out, 'scene.xml')
    open(scene, 'w').write(SCENE)
    print(f'displaced glass sphere: {cols * a.rows} vertices, {nf} triangles; 256x256, 64 spp, path, max_depth 8')
    rows = []
    for _ in range(a.runs):
        warm([ply, scene])
        t, m = measure([a.caustica, 'render', scene, '-o', os.path.join(out, 'caustica.exr'), '-q'])
        rows.append(('Caustica', t, m))
        if not a.no_mitsuba:
            try:
                import mitsuba  # noqa: F401
            except ImportError:
                print('Mitsuba 3 not installed: skipped', file=sys.stderr)
                a.no_mitsuba = True
                continue
            warm([ply, scene])
            t, m = measure([sys.executable, '-c', MITSUBA, scene, os.path.join(out, 'mitsuba.exr')])
            rows.append(('Mitsuba 3 (llvm_ad_rgb)', t, m))
    for name, t, m in rows:
        print(f'{name:<24} {t:7.2f} s  {m:8.0f} MiB peak')


if __name__ == '__main__':
    main()

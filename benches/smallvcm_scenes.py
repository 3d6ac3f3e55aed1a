#!/usr/bin/env python3
"""SmallVCM's four built-in Cornell boxes as Mitsuba scenes, for comparing with SmallVCM.

SmallVCM (Davidovič & Georgiev's reference implementation of vertex connection and merging,
https://github.com/SmallVCM/SmallVCM) builds its scenes in code (`scene.hxx`, `config.hxx`):
`-s 0` to `-s 3` are a Cornell box with a glossy floor and a blue back wall, open at the
front, holding a mirror and a glass sphere (`-s 1`: one large mirror sphere) under a sun, a
light box in the ceiling, a point light and a sky-blue background. This writes the same
geometry, materials, lights and camera as Mitsuba XML and OBJ files that Caustica reads:

    python3 benches/smallvcm_scenes.py OUT_DIR      # writes OUT_DIR/smallvcm-{0,1,2,3}.xml

What each SmallVCM element becomes:

* triangles: OBJ meshes, one per material, with SmallVCM's vertex order (its geometric normal
  `(p1 − p0) × (p2 − p0)` is the OBJ face's);
* diffuse walls: `diffuse`; the floor (diffuse 0.1 plus Phong 0.7, exponent 90, the two
  simply added, the lobe `ρ·(n+2)/2π·cosⁿα` about the mirror direction): Mitsuba 0.6's
  `phong`, the same sum; mirror: a perfect `conductor`; glass (Fresnel, index 1.6): `dielectric`;
* the light box's bottom: a one-sided area light of radiance 25.0333; the point light:
  intensity 70/(4π); the sun: a `directional` light of irradiance (10, 4, 0) at normal
  incidence travelling along (−1, 1.5, −1); the background: a `constant` emitter of radiance
  (135, 206, 250)/255;
* the camera: a pinhole at SmallVCM's position, forward and up, 45° horizontal field of view,
  512 × 512 pixels (SmallVCM's fixed size), a box filter (SmallVCM jitters its camera rays
  within the pixel and adds each to the pixel it falls in);
* paths of at most 10 segments (SmallVCM's `mMaxPathLength`), `max_depth` 10 in Mitsuba's
  counting.
"""
import os
import sys

# the box's corners (scene.hxx, `cb`) and the light box's (`lb`)
CB = [(-1.27029, 1.30455, -1.28002), (1.28975, 1.30455, -1.28002), (1.28975, 1.30455, 1.28002),
      (-1.27029, 1.30455, 1.28002), (-1.27029, -1.25549, -1.28002), (1.28975, -1.25549, -1.28002),
      (1.28975, -1.25549, 1.28002), (-1.27029, -1.25549, 1.28002)]
LB = [(-0.25, 0.25, 1.26002), (0.25, 0.25, 1.26002), (0.25, 0.25, 1.28002), (-0.25, 0.25, 1.28002),
      (-0.25, -0.25, 1.26002), (0.25, -0.25, 1.26002), (0.25, -0.25, 1.28002), (-0.25, -0.25, 1.28002)]

WHITE = (0.803922, 0.803922, 0.803922)
GREEN = (0.156863, 0.803922, 0.172549)
RED = (0.803922, 0.152941, 0.152941)
BLUE = (0.156863, 0.172549, 0.803922)
SKY = (135 / 255, 206 / 255, 250 / 255)

# -s N: (name, lights, spheres) of SmallVCM's g_SceneConfigs, all with the glossy floor
SCENES = [
    ('glossy small spheres + sun', 'sun', 'small'),
    ('glossy large mirror sphere + ceiling', 'ceiling', 'large'),
    ('glossy small spheres + point', 'point', 'small'),
    ('glossy small spheres + background', 'background', 'small'),
]


def obj(tris):
    """An OBJ of the triangles (each three corner points), in their vertex order."""
    lines = []
    for t in tris:
        for p in t:
            lines.append('v %.6f %.6f %.6f' % p)
    for i in range(len(tris)):
        lines.append('f %d %d %d' % (3 * i + 1, 3 * i + 2, 3 * i + 3))
    return '\n'.join(lines) + '\n'


def rgb(c):
    return '%.6f, %.6f, %.6f' % c


def scene_files(index):
    """The scene's XML and its OBJ files, as {file name: text}."""
    _, light, spheres = SCENES[index]
    files = {}
    shapes = []

    def mesh(name, tris, bsdf, emitter=''):
        fname = 'smallvcm-%d-%s.obj' % (index, name)
        files[fname] = obj(tris)
        shapes.append('    <shape type="obj">\n        <string name="filename" value="%s"/>\n%s%s    </shape>'
                      % (fname, bsdf, emitter))

    def diffuse(c):
        return '        <bsdf type="diffuse"><rgb name="reflectance" value="%s"/></bsdf>\n' % rgb(c)

    cb = lambda *ix: tuple(CB[i] for i in ix)
    lb = lambda *ix: tuple(LB[i] for i in ix)
    floor = ('        <bsdf type="phong">\n'
             '            <rgb name="diffuse_reflectance" value="0.1, 0.1, 0.1"/>\n'
             '            <rgb name="specular_reflectance" value="0.7, 0.7, 0.7"/>\n'
             '            <float name="exponent" value="90"/>\n'
             '        </bsdf>\n')
    mesh('floor', [cb(0, 4, 5), cb(5, 1, 0)], floor)
    mesh('back', [cb(0, 1, 2), cb(2, 3, 0)], diffuse(BLUE))
    mesh('ceiling', [cb(2, 6, 7), cb(7, 3, 2)], diffuse(WHITE))
    mesh('left', [cb(3, 7, 4), cb(4, 0, 3)], diffuse(GREEN))
    mesh('right', [cb(1, 5, 6), cb(6, 2, 1)], diffuse(RED))
    # SmallVCM leaves the light box out where there is a point light
    if light != 'point':
        sides = [lb(0, 2, 1), lb(2, 0, 3), lb(3, 4, 7), lb(4, 3, 0), lb(1, 6, 5), lb(6, 1, 2), lb(4, 5, 6),
                 lb(6, 7, 4)]
        mesh('lightbox', sides, diffuse(WHITE))
        bottom = [lb(0, 5, 4), lb(5, 0, 1)]
        if light == 'ceiling':
            # an emitter only: SmallVCM's light materials reflect nothing
            mesh('light', bottom, '        <bsdf type="diffuse"><rgb name="reflectance" value="0, 0, 0"/></bsdf>\n',
                 '        <emitter type="area"><rgb name="radiance" value="25.03329895614464"/></emitter>\n')
        else:
            mesh('lightbox-bottom', bottom, diffuse(WHITE))

    mirror = '        <bsdf type="conductor"><string name="material" value="none"/></bsdf>\n'
    glass = ('        <bsdf type="dielectric"><float name="int_ior" value="1.6"/>'
             '<float name="ext_ior" value="1"/></bsdf>\n')

    def sphere(c, r, bsdf):
        shapes.append('    <shape type="sphere">\n        <point name="center" x="%.6f" y="%.6f" z="%.6f"/>\n'
                      '        <float name="radius" value="%g"/>\n%s    </shape>' % (c + (r, bsdf)))

    mid = lambda *ix: tuple(sum(CB[i][k] for i in ix) / len(ix) for k in range(3))
    if spheres == 'large':
        c = mid(0, 1, 4, 5)
        sphere((c[0], c[1], c[2] + 0.8), 0.8, mirror)
    else:
        left, right = mid(0, 4), mid(1, 5)
        xlen = right[0] - left[0]
        sphere((left[0] + 2 * xlen / 7, left[1], left[2] + 0.5), 0.5, mirror)
        sphere((right[0] - 2 * xlen / 7, right[1], right[2] + 0.5), 0.5, glass)

    emitters = {
        'sun': '    <emitter type="directional">\n        <vector name="direction" x="-1" y="1.5" z="-1"/>\n'
               '        <rgb name="irradiance" value="10, 4, 0"/>\n    </emitter>',
        'point': '    <emitter type="point">\n        <point name="position" x="0" y="-0.5" z="1"/>\n'
                 '        <rgb name="intensity" value="%.9f"/>\n    </emitter>' % (70 / (4 * 3.141592653589793)),
        'background': '    <emitter type="constant"><rgb name="radiance" value="%s"/></emitter>' % rgb(SKY),
        'ceiling': '',
    }
    camera = ('    <sensor type="perspective">\n'
              '        <float name="fov" value="45"/>\n'
              '        <string name="fov_axis" value="x"/>\n'
              '        <transform name="to_world">\n'
              '            <lookat origin="-0.0439815, -4.12529, 0.222539"\n'
              '                    target="%s" up="3.73896e-4, 0.0542148, 0.998529"/>\n'
              '        </transform>\n'
              '        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>\n'
              '        <film type="hdrfilm">\n'
              '            <integer name="width" value="512"/>\n'
              '            <integer name="height" value="512"/>\n'
              '            <rfilter type="box"/>\n'
              '        </film>\n'
              '    </sensor>') % ', '.join('%.7g' % (o + f) for o, f in
                                           zip((-0.0439815, -4.12529, 0.222539), (0.00688625, 0.998505, -0.0542161)))
    xml = ('<?xml version="1.0"?>\n<!-- SmallVCM\'s scene -s %d (%s), written by benches/smallvcm_scenes.py -->\n'
           '<scene version="3.0.0">\n    <default name="spp" value="16"/>\n'
           '    <integrator type="vcm"><integer name="max_depth" value="10"/></integrator>\n%s\n%s\n%s\n</scene>\n'
           % (index, SCENES[index][0], camera, '\n'.join(shapes), emitters[light]))
    files['smallvcm-%d.xml' % index] = xml
    return files


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    for i in range(len(SCENES)):
        for name, text in scene_files(i).items():
            with open(os.path.join(out, name), 'w') as f:
                f.write(text)
        print(os.path.join(out, 'smallvcm-%d.xml' % i))


if __name__ == '__main__':
    main()

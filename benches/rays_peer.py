#!/usr/bin/env python3
"""Rays per second, Caustica's BVH against Mitsuba 3's (Embree), on the same rays, one thread.

For each scene, `cargo bench --bench rays -- SCENE --dump DIR` builds Caustica's ray sets
(camera, bounce, shadow, transmitted; see benches/rays.rs), measures Caustica's rates and
writes the rays; this script then loads the scene in Mitsuba 3 (`llvm_ad_rgb`, Drjit's thread
count set to 1) and traces the same rays as one wavefront each: `ray_intersect_preliminary`
(traversal alone, against Caustica's `bvh`), `ray_intersect` (with the surface interaction,
against `full`) and `ray_test` (any-hit, against `any`). Each Mitsuba figure is the best of 7
launches after one that compiles the kernel. It also prints how often the two agree (the same
hit or miss, and the same distance to 10^-3 relative, or the same blocked/clear answer).

    python3 benches/rays_peer.py [--shared ../shared] [--only cbox,veach-mis] [--rays 400000]
                                 [--scene FILE.xml ...]

Needs `pip install mitsuba==3.9.1 numpy` (and libLLVM for the llvm variant).
"""
import argparse, json, os, subprocess, sys, tempfile, time
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

SCENES = [
    ('cbox', 'cbox/cbox.xml'),
    ('cornell-box', 'cornell-box/scene.xml'),
    ('cbox-glass-mirror', 'cbox-glass-mirror/docs/scenes/scene_v3.xml'),
    ('veach-mis', 'veach-mis/scene.xml'),
    ('fog-room', 'fog-room/scene.xml'),
]


def load_mitsuba(mi, path):
    """The scene as Mitsuba 3 loads it; 0.x files through the parser with unused properties
    as warnings (as render_reference.py does), `$integrator` set to `path`."""
    root = ET.parse(path).getroot()
    params = {}
    for d in root.iter('default'):
        if d.attrib.get('name') == 'integrator':
            params['integrator'] = 'path'
    if int(root.attrib.get('version', '3.0.0').split('.')[0]) < 3:
        cfg = mi.parser.ParserConfig(mi.variant())
        cfg.unused_properties = mi.LogLevel.Warn
        state = mi.parser.parse_file(cfg, path, **params)
        mi.parser.transform_all(cfg, state)
        return mi.parser.instantiate(cfg, state)
    return mi.load_file(path, **params)


def read_rays(np, mi, dr, base):
    a = np.fromfile(base + '.rays', dtype='<f4').reshape(-1, 7)
    answers = np.fromfile(base + '.hits', dtype='<f4')
    maxt = np.where(np.isfinite(a[:, 6]), a[:, 6], np.float32(3.4e38)).astype(np.float32)
    ray = mi.Ray3f(mi.Point3f(*(a[:, i].copy() for i in range(3))),
                   mi.Vector3f(*(a[:, i].copy() for i in range(3, 6))))
    ray.maxt = mi.Float(maxt)
    dr.eval(ray)
    return ray, answers


def best_rate(dr, n, launch):
    """Millions of rays a second: best of 7 launches after a first that compiles."""
    out = launch()
    dr.eval(out)
    dr.sync_thread()
    rate = 0.0
    for _ in range(7):
        t = time.perf_counter()
        out = launch()
        dr.eval(out)
        dr.sync_thread()
        rate = max(rate, n / (time.perf_counter() - t) / 1e6)
    return rate, out


def agreement(np, ours, theirs):
    ours, theirs = np.asarray(ours), np.asarray(theirs)
    both = np.isfinite(ours) & np.isfinite(theirs)
    same = (np.isfinite(ours) == np.isfinite(theirs))
    with np.errstate(invalid='ignore'):
        close = np.where(both, np.abs(ours - theirs) <= 1e-3 * np.maximum(np.abs(ours), 1e-3), True)
    return float(np.mean(same & close))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--shared', default=os.path.join(ROOT, '..', 'shared'))
    p.add_argument('--only', default='')
    p.add_argument('--rays', type=int, default=400_000)
    p.add_argument('--scene', action='append', default=[], help='another scene file (repeatable)')
    a = p.parse_args()
    import numpy as np
    import mitsuba as mi
    import drjit as dr
    mi.set_variant('llvm_ad_rgb')
    dr.set_thread_count(1)
    mi.set_log_level(mi.LogLevel.Error)

    scenes = [(n, os.path.join(a.shared, 'scenes', f)) for n, f in SCENES]
    if a.only:
        keep = a.only.split(',')
        scenes = [s for s in scenes if s[0] in keep]
    scenes += [(os.path.basename(os.path.dirname(os.path.abspath(f))) or f, f) for f in a.scene]
    subprocess.run(['cargo', 'build', '--release', '--bench', 'rays', '-q'], cwd=ROOT, check=True)
    rows = []
    for name, path in scenes:
        if not os.path.exists(path):
            print(f'{name}: {path} not found, skipped')
            continue
        with tempfile.TemporaryDirectory(prefix='rays_peer_') as dump:
            subprocess.run(['cargo', 'bench', '-q', '--bench', 'rays', '--', path, '--rays', str(a.rays),
                            '--dump', dump], cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
            ours = json.load(open(os.path.join(dump, 'caustica.json')))
            scene = load_mitsuba(mi, path)
            for kind, stats in ours.items():
                ray, answers = read_rays(np, mi, dr, os.path.join(dump, kind))
                n = stats['rays']
                if kind == 'shadow':
                    rate, blocked = best_rate(dr, n, lambda: scene.ray_test(ray))
                    agree = float(np.mean(np.asarray(blocked) == (answers > 0.5)))
                    rows.append((name, kind, 'any-hit', n, stats['any'], rate, agree))
                    continue
                rate, pre = best_rate(dr, n, lambda: scene.ray_intersect_preliminary(ray).t)
                t = np.asarray(pre)
                t = np.where(t < 3e38, t, np.inf)
                rows.append((name, kind, 'nearest', n, stats['bvh'], rate, agreement(np, answers, t)))
                rate, _ = best_rate(dr, n, lambda: scene.ray_intersect(ray))
                rows.append((name, kind, 'interaction', n, stats['full'], rate, None))
    print(f"{'scene':18} {'rays':12} {'query':12} {'count':>8} {'Caustica':>9} {'Mitsuba':>9} {'ratio':>6}  agree")
    for name, kind, query, n, c, m, agree in rows:
        ag = '' if agree is None else f'{100 * agree:6.2f} %'
        print(f'{name:18} {kind:12} {query:12} {n:8d} {c:9.2f} {m:9.2f} {m / c:6.2f}  {ag}')
    print('(Mrays/s on one thread; ratio = Mitsuba / Caustica, above 1 where Mitsuba is faster)')


if __name__ == '__main__':
    main()

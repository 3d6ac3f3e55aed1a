#!/usr/bin/env python3
"""Mitsuba 3's own render-test scenes (mitsuba-data's tests/scenes) against fresh Mitsuba 3 renders,
for when the suite's reference images are not at hand: per scene outside participating_media, two
Mitsuba renders at SPP with different seeds (cached) and one Caustica render at SPP. A scene passes
when Caustica's relMSE on 4x4 blocks against the first Mitsuba render is at most twice the second
Mitsuba render's plus 1e-4 and the mean is within 1 % (the criterion of
../shared/tools/mitsuba_suite.py --mitsuba). A scene Mitsuba cannot load is reported as SKIP.

    python3 tests/mitsuba_compat/suite_vs_mitsuba.py SUITE_DIR [--spp 256] [--only SUBSTR]
                                                     [--caustica target/release/caustica]

Needs Mitsuba 3 (llvm_ad_rgb), numpy and OpenEXR.
"""
import argparse, glob, os, subprocess, sys, tempfile
import numpy as np
import OpenEXR, Imath

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def read_exr(p):
    f = OpenEXR.InputFile(p)
    h = f.header(); dw = h['dataWindow']
    w, hgt = dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1
    names = [c for c in 'RGB' if c in h['channels']]
    return np.stack([np.frombuffer(f.channel(c, Imath.PixelType(Imath.PixelType.FLOAT)), np.float32).reshape(hgt, w)
                     for c in names], -1).astype(np.float64)


def block(x, n=4):
    h, w = x.shape[0] // n * n, x.shape[1] // n * n
    return x[:h, :w].reshape(h // n, n, w // n, n, -1).mean((1, 3))


def relmse(a, b):
    return float(np.mean((block(a) - block(b)) ** 2 / (block(b) ** 2 + 0.01)))


MITSUBA = '''
import sys, mitsuba as mi, numpy as np
mi.set_variant("llvm_ad_rgb")
sc = mi.load_file(sys.argv[1], spp=int(sys.argv[2]))
np.save(sys.argv[4], np.array(mi.render(sc, spp=int(sys.argv[2]), seed=int(sys.argv[3])))[..., :3])
'''


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('suite')
    ap.add_argument('--spp', type=int, default=256)
    ap.add_argument('--only', default='')
    ap.add_argument('--caustica', default=os.path.join(ROOT, 'target', 'release', 'caustica'))
    ap.add_argument('--cache', default=os.path.expanduser('~/.cache/caustica_suite'))
    a = ap.parse_args()
    os.makedirs(a.cache, exist_ok=True)
    counts = {'PASS': 0, 'FAIL': 0, 'SKIP': 0, 'ERROR': 0}
    for s in sorted(glob.glob(os.path.join(a.suite, 'tests', 'scenes', '*', 'test_*.xml'))):
        rel = os.path.relpath(s, os.path.join(a.suite, 'tests', 'scenes'))
        if 'participating_media' in s or a.only not in s:
            continue
        d, name = os.path.dirname(s), rel.replace('/', '_')[:-4]
        mi = [os.path.join(a.cache, f'{name}_{a.spp}_{k}.npy') for k in (0, 1)]
        skip = None
        for k, path in enumerate(mi):
            if not os.path.exists(path):
                r = subprocess.run([sys.executable, '-c', MITSUBA, s, str(a.spp), str(7 * k + 1), path],
                                   capture_output=True, text=True, cwd=d)
                if r.returncode:
                    skip = (r.stderr.strip().splitlines() or ['?'])[-1][:120]
                    break
        if skip:
            print(f'SKIP  {rel}: Mitsuba 3 cannot render it: {skip}'); counts['SKIP'] += 1
            continue
        with tempfile.TemporaryDirectory() as td:
            out = os.path.join(td, 'o.exr')
            r = subprocess.run([a.caustica, 'render', s, '-o', out, '--spp', str(a.spp), '-q'],
                               capture_output=True, text=True, cwd=d)
            if r.returncode:
                print(f'ERROR {rel}: {r.stderr.strip()[:150]}'); counts['ERROR'] += 1
                continue
            img = read_exr(out)
        m0, m1 = np.load(mi[0]), np.load(mi[1])
        ec, em, ratio = relmse(img, m0), relmse(m1, m0), img.mean() / max(m0.mean(), 1e-12)
        verdict = 'PASS' if ec <= 2 * em + 1e-4 and abs(ratio - 1) <= 0.01 else 'FAIL'
        counts[verdict] += 1
        print(f'{verdict:5} {rel}: relmse4x4 caustica={ec:.2e} mitsuba={em:.2e} ratio={ratio:.4f}')
    print('suite: ' + ', '.join(f'{v} {k.lower()}' for k, v in counts.items()))


if __name__ == '__main__':
    main()

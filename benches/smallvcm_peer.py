#!/usr/bin/env python3
"""Caustica's `vcm` against SmallVCM's on SmallVCM's own scenes, at equal wall-clock time.

SmallVCM (https://github.com/SmallVCM/SmallVCM) is the reference implementation of vertex
connection and merging. Build it (`g++ -O3 -std=c++0x -fopenmp src/smallvcm.cxx -o smallvcm`)
and pass its binary; its scenes are written for Caustica by `benches/smallvcm_scenes.py`.

    python3 benches/smallvcm_peer.py --smallvcm PATH/smallvcm [--time 60] [--reference-time 600]
                                     [--only 0,2] [--seed 1] [--runs 2] [--out target/smallvcm]

For each scene `-s N` (0 sun, 1 light box over a large mirror sphere, 2 point light, 3
background): a reference (SmallVCM's `vcm` for `--reference-time` seconds, made once and kept in
OUT; its random numbers must differ from the equal-time run's, so SmallVCM's base seed is read
from the environment variable SMALLVCM_SEED where the build allows it: SmallVCM's own source
fixes it at 1234, and with the same seed the reference would repeat the test run's first
iterations; a build that prints the iteration count its `render()` returns also gives the
iterations), then SmallVCM's `vcm` and Caustica's `vcm` (its defaults, `--rfilter box`) for
`--time` seconds each, `--runs` times with seeds `--seed`, `--seed` + 1, ... (the two renderers
alternating); printed: their measured wall-clock times, iterations, and relative MSE per
pixel and on 4x4 blocks against the reference, with the image means' ratio.

SmallVCM's `-t` counts CPU time summed over its threads (`clock()`), so it is given `--time`
times the number of cores, and the wall-clock time it took is reported beside Caustica's. Its
`.hdr` output (8-bit mantissas, truncated when written) is decoded with Radiance's half-step
(`(m + 0.5)·2^(e − 136)`), which removes the truncation's bias of about −0.3 %, and written as PFM.
"""
import argparse, json, os, re, subprocess, sys, time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import smallvcm_scenes  # noqa: E402


def read_rgbe(path):
    """A Radiance .hdr image (flat or run-length encoded scanlines) as float32 rows, top first."""
    with open(path, 'rb') as f:
        data = f.read()
    end = data.index(b'\n\n') + 2
    line_end = data.index(b'\n', end)
    m = re.match(rb'-Y (\d+) \+X (\d+)', data[end:line_end])
    if not m:
        raise ValueError(f'{path}: unsupported orientation {data[end:line_end]!r}')
    h, w = int(m.group(1)), int(m.group(2))
    pos = line_end + 1
    out = np.zeros((h, w, 4), np.uint8)
    for y in range(h):
        if data[pos] == 2 and data[pos + 1] == 2 and (data[pos + 2] << 8 | data[pos + 3]) == w and 8 <= w < 32768:
            pos += 4
            for c in range(4):
                x = 0
                while x < w:
                    n = data[pos]
                    pos += 1
                    if n > 128:
                        out[y, x:x + n - 128, c] = data[pos]
                        pos += 1
                        x += n - 128
                    else:
                        out[y, x:x + n, c] = np.frombuffer(data, np.uint8, n, pos)
                        pos += n
                        x += n
        else:
            out[y] = np.frombuffer(data, np.uint8, 4 * w, pos).reshape(w, 4)
            pos += 4 * w
    e = out[..., 3].astype(np.int32)
    scale = np.where(e > 0, np.ldexp(1.0, e - 136), 0.0)
    return ((out[..., :3].astype(np.float64) + 0.5) * scale[..., None]).astype(np.float32)


def write_pfm(path, img):
    h, w, _ = img.shape
    with open(path, 'wb') as f:
        f.write(b'PF\n%d %d\n-1.0\n' % (w, h))
        f.write(np.ascontiguousarray(img[::-1], dtype='<f4').tobytes())


def compare(caustica, image, reference):
    """Relative MSE per pixel and on 4x4 blocks, and the means' ratio."""
    figures = {}
    for key, extra in (('pixel', []), ('block', ['--downsample', '4'])):
        out = subprocess.run([caustica, 'compare', image, reference] + extra, capture_output=True, text=True,
                             check=True).stdout
        fields = dict(f.split('=') for f in out.split() if '=' in f)
        figures[key] = float(fields['relmse'])
        figures['ratio'] = float(fields['ratio'])
    return figures


def run_smallvcm(a, scene, seconds, seed, out):
    hdr = out[:-4] + '.hdr'
    env = dict(os.environ, SMALLVCM_SEED=str(seed))
    t = time.time()
    p = subprocess.run([a.smallvcm, '-s', str(scene), '-a', 'vcm', '-t', str(seconds * os.cpu_count()), '-o', hdr],
                       capture_output=True, text=True, env=env)
    wall = time.time() - t
    if p.returncode != 0 or not os.path.exists(hdr):
        raise RuntimeError(f'SmallVCM failed:\n{p.stdout}\n{p.stderr}')
    # a build that prints the count `render()` returns (one more than the iterations run)
    m = re.search(r'(\d+) iterations', p.stdout)
    write_pfm(out, read_rgbe(hdr))
    return wall, int(m.group(1)) - 1 if m else None


def run_caustica(a, xml, seconds, seed, out):
    t = time.time()
    p = subprocess.run([a.caustica, 'render', xml, '--integrator', 'vcm', '--time', str(seconds), '--rfilter', 'box',
                        '--seed', str(seed), '-q', '--json', '-o', out], capture_output=True, text=True)
    wall = time.time() - t
    if p.returncode != 0:
        raise RuntimeError(f'Caustica failed:\n{p.stderr}')
    return wall, json.loads(p.stdout.strip().splitlines()[-1])['samples']


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--smallvcm', required=True)
    ap.add_argument('--caustica', default=os.path.join(ROOT, 'target/release/caustica'))
    ap.add_argument('--time', type=float, default=60)
    ap.add_argument('--reference-time', type=float, default=600)
    ap.add_argument('--only', default='0,1,2,3')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--runs', type=int, default=2, help='runs per scene, seeds SEED, SEED + 1, ...')
    ap.add_argument('--out', default=os.path.join(ROOT, 'target/smallvcm'))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rows = []
    for s in [int(x) for x in a.only.split(',')]:
        for name, text in smallvcm_scenes.scene_files(s).items():
            with open(os.path.join(a.out, name), 'w') as f:
                f.write(text)
        xml = os.path.join(a.out, f'smallvcm-{s}.xml')
        ref = os.path.join(a.out, f'reference-{s}.pfm')
        if not os.path.exists(ref):
            print(f'scene {s}: reference, {a.reference_time:.0f} s of SmallVCM vcm ...', flush=True)
            run_smallvcm(a, s, a.reference_time, 9000 + s, ref)
        for seed in range(a.seed, a.seed + a.runs):
            # alternating, so that a slow spell of the machine does not fall on one renderer
            sv = os.path.join(a.out, f'smallvcm-{s}-{seed}.pfm')
            sv_wall, sv_iter = run_smallvcm(a, s, a.time, seed, sv)
            ca = os.path.join(a.out, f'caustica-{s}-{seed}.exr')
            ca_wall, ca_iter = run_caustica(a, xml, a.time, seed, ca)
            row = (s, seed, compare(a.caustica, sv, ref), sv_wall, sv_iter, compare(a.caustica, ca, ref), ca_wall,
                   ca_iter)
            rows.append(row)
            print(f'scene {s} seed {seed}: SmallVCM {sv_wall:.1f} s, {sv_iter} iterations: {row[2]}; '
                  f'Caustica {ca_wall:.1f} s, {ca_iter} iterations: {row[5]}', flush=True)
    print('\n| scene | seed | SmallVCM vcm: relMSE pixel (4x4) | Caustica vcm: relMSE pixel (4x4) | ratio pixel '
          '| means |')
    print('|---|---|---|---|---|---|')
    for s, seed, sv, svw, svi, ca, caw, cai in rows:
        print(f'| {s} {smallvcm_scenes.SCENES[s][0]} | {seed} '
              f'| {sv["pixel"]:.6f} ({sv["block"]:.6f}), {svi} it., {svw:.0f} s '
              f'| {ca["pixel"]:.6f} ({ca["block"]:.6f}), {cai} it., {caw:.0f} s '
              f'| {ca["pixel"] / sv["pixel"]:.2f} | {sv["ratio"]:.4f} / {ca["ratio"]:.4f} |')


if __name__ == '__main__':
    main()

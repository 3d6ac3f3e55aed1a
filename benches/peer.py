#!/usr/bin/env python3
"""Caustica's path tracer against Mitsuba 3's on the shared scenes, in one run.

For each scene, both renderers render at the same resolution and sample count with a box
reconstruction filter, `runs` times each, alternating; reported per scene: each renderer's
median render time (loading excluded: Caustica's `--json` `time_s`, Mitsuba's `mi.render`
time as `render_reference.py` measures it), their ratio, and each one's relative MSE on 4x4
blocks against the shared reference, averaged over the runs (the same spp, so a per-sample noise
figure; on scenes with caustic paths one run's figure is heavy-tailed, set by a few fireflies,
and only a mean over several seeds compares).

    python3 benches/peer.py [--caustica target/release/caustica] [--shared ../shared]
                            [--runs 3] [--only cbox,veach-mis] [--no-mitsuba] [--warm]

Mitsuba's time includes compiling its kernels for the scene (its first `mi.render` in a
process), a second or more at small sample counts. `--warm` also reports its time without that:
each run first renders twice the samples in two passes in one process, and the second pass's
time (the two-pass time less the one-pass time, medians over the runs) is the warm figure, with
its ratio. Dr.Jit also caches kernels on disk, so a single run's warm figure is rough; use the
default three runs or more.

Mitsuba 3 runs through `SHARED/tools/render_reference.py` (pip install mitsuba==3.9.1 numpy
openexr) in one pass with seed 1 + run; Caustica with `--seed` 1 + run. Images go to
target/peer/. The first Mitsuba render of a session compiles its kernels (cached on disk
afterwards), which is why each scene's times are medians.
"""
import argparse, json, os, statistics, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

# name, scene (under SHARED/scenes), reference, spp, resolution, integrator, defines
SCENES = [
    ('cbox', 'cbox/cbox.xml', 'cbox/reference.exr', 256, '256', 'path', []),
    ('cornell-box', 'cornell-box/scene.xml', 'cornell-box/reference.exr', 64, '256', 'path', ['max_depth=65']),
    ('cbox-glass-mirror', 'cbox-glass-mirror/docs/scenes/scene_v3.xml', 'cbox-glass-mirror/reference.exr', 64,
     '256', 'path', []),
    ('veach-mis', 'veach-mis/scene.xml', 'veach-mis/reference.exr', 64, '320x180', 'path', []),
    ('fog-room', 'fog-room/scene.xml', 'fog-room/reference.exr', 16, '256', 'volpath', []),
]


def block_relmse(caustica, image, reference):
    out = subprocess.run([caustica, 'compare', image, reference, '--downsample', '4'],
                         capture_output=True, text=True, check=True).stdout
    for field in out.split():
        if field.startswith('relmse='):
            return float(field.split('=')[1])
    raise RuntimeError(f'no relmse in {out!r}')


def last_json(cmd, defines, what):
    """Runs `cmd` with `-D` for each define and returns the last line of its output as JSON."""
    for d in defines:
        cmd += ['-D', d]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f'{what} failed:\n{p.stderr}')
    return json.loads(p.stdout.strip().splitlines()[-1])


def run_caustica(a, scene, spp, res, integrator, defines, seed, out):
    cmd = [a.caustica, 'render', scene, '--spp', str(spp), '--res', res, '--rfilter', 'box',
           '--integrator', integrator, '--seed', str(seed), '-q', '--json', '-o', out]
    return last_json(cmd, defines, f'caustica on {scene}')['time_s']


def run_mitsuba(a, scene, spp, res, integrator, defines, seed, out, passes=1):
    """Mitsuba's render time for `passes` passes of `spp` samples in one process."""
    tool = os.path.join(a.shared, 'tools', 'render_reference.py')
    cmd = [sys.executable, tool, scene, str(spp * passes), out, '--res', res, '--integrator', integrator,
           '--pass-spp', str(spp), '--seed', str(seed)]
    return last_json(cmd, defines, f'Mitsuba on {scene}')['render_s']


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--caustica', default=os.path.join(ROOT, 'target/release/caustica'))
    ap.add_argument('--shared', default=os.path.join(os.path.dirname(ROOT), 'shared'))
    ap.add_argument('--runs', type=int, default=3)
    ap.add_argument('--only', default=None, help='comma-separated scene names')
    ap.add_argument('--no-mitsuba', action='store_true')
    ap.add_argument('--warm', action='store_true', help="also Mitsuba's time without its kernel compile")
    a = ap.parse_args()
    if not a.no_mitsuba:
        try:
            import mitsuba  # noqa: F401
        except ImportError:
            print('Mitsuba 3 not installed (pip install mitsuba==3.9.1): Caustica only', file=sys.stderr)
            a.no_mitsuba = True
    out_dir = os.path.join(ROOT, 'target', 'peer')
    os.makedirs(out_dir, exist_ok=True)
    only = set(a.only.split(',')) if a.only else None
    print(f'{"scene":<18} {"spp":>5} {"Caustica":>9} {"Mitsuba 3":>9} {"ratio":>6}   relMSE 4x4 (Caustica / Mitsuba)')
    for name, scene, ref, spp, res, integrator, defines in SCENES:
        if only and name not in only:
            continue
        scene, ref = os.path.join(a.shared, 'scenes', scene), os.path.join(a.shared, 'scenes', ref)
        if not os.path.exists(scene):
            print(f'{name:<18} missing: {scene}', file=sys.stderr)
            continue
        runs = {'caustica': [], 'mitsuba': []}
        for k in range(a.runs):
            out = os.path.join(out_dir, f'{name}-caustica-{k}.exr')
            runs['caustica'].append((run_caustica(a, scene, spp, res, integrator, defines, 1 + k, out), out))
            if not a.no_mitsuba:
                if a.warm:
                    # first, so that the one-pass run after it finds Dr.Jit's kernel cache on disk
                    # as warm as the two-pass one does (from the second run on; medians)
                    two = os.path.join(out_dir, f'{name}-mitsuba-two-{k}.exr')
                    runs.setdefault('two', []).append(run_mitsuba(a, scene, spp, res, integrator, defines, 1 + k, two, 2))
                out = os.path.join(out_dir, f'{name}-mitsuba-{k}.exr')
                runs['mitsuba'].append((run_mitsuba(a, scene, spp, res, integrator, defines, 1 + k, out), out))

        def median(rs):
            if not rs:
                return None, None
            errors = [block_relmse(a.caustica, image, ref) for _, image in rs]
            return statistics.median(r[0] for r in rs), statistics.mean(errors)

        (tc, ec), (tm, em) = median(runs['caustica']), median(runs['mitsuba'])
        if tm is None:
            print(f'{name:<18} {spp:>5} {tc:8.2f}s {"-":>9} {"-":>6}   {ec:.6f}')
        else:
            print(f'{name:<18} {spp:>5} {tc:8.2f}s {tm:8.2f}s {tc / tm:6.2f}   {ec:.6f} / {em:.6f}')
            if runs.get('two'):
                warm = statistics.median(runs['two']) - tm
                print(f'{"":<18} {"warm":>5} {"":>9} {warm:8.2f}s {tc / warm:6.2f}   (Mitsuba without its compile)')
        sys.stdout.flush()


if __name__ == '__main__':
    main()

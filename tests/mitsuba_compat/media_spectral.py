#!/usr/bin/env python3
"""Mitsuba 3's participating-media test scenes in spectral transport: each scene rendered by
Mitsuba 3's llvm_ad_spectral variant (a high-spp reference, cached, and an equal-spp render
with another seed for its own noise) and by Caustica's `volpath --spectral` at equal spp.
Prints, per scene, relMSE on 4x4 blocks against the reference for both, the mean ratio
Caustica/reference, and PASS when Caustica's block relMSE is at most twice Mitsuba's own
plus 1e-4 and the mean is within 1 % (run.py's criterion).

    python3 tests/mitsuba_compat/media_spectral.py [--suite DIR] [--spp 1024]
                                                   [--ref-spp 8192] [--only SUBSTR]

The scenes wrap their integrator in `moment`, which spectral transport refuses (moments of
values at wavelengths are not moments of a colour): both renderers run the inner integrator.
Needs Mitsuba 3 (pip install mitsuba==3.9.1 numpy) and a release build of Caustica.
"""
import argparse
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
SUITE = os.path.join(ROOT, "..", "shared", "mitsuba-media", "tests", "scenes", "participating_media")
CACHE = os.path.expanduser("~/.cache/caustica_compat")


def mitsuba(scene, integrator, spp, seed, passes):
    import mitsuba as mi
    mi.set_variant("llvm_ad_spectral")
    sc = mi.load_file(scene, integrator=integrator, spp=min(spp, 1024))
    per = min(spp, 1024)
    imgs = [np.array(mi.render(sc, spp=per, seed=seed * 1000 + k))[..., :3] for k in range(max(1, spp // per))]
    return np.mean(imgs, axis=0)


def read_pfm(path):
    with open(path, "rb") as f:
        f.readline()
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    return data.reshape(h, w, 3)[::-1]


def blocks(x, n=4):
    h, w = x.shape[0] // n * n, x.shape[1] // n * n
    return x[:h, :w].reshape(h // n, n, w // n, n, -1).mean((1, 3))


def relmse(a, b):
    return float(np.mean((a - b) ** 2 / (b ** 2 + 0.01)))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--caustica", default=os.path.join(ROOT, "target", "release", "caustica"))
    p.add_argument("--suite", default=SUITE)
    p.add_argument("--spp", type=int, default=1024)
    p.add_argument("--ref-spp", type=int, default=8192)
    p.add_argument("--only", default=None)
    a = p.parse_args()
    os.makedirs(CACHE, exist_ok=True)
    scenes = sorted(f for f in os.listdir(a.suite) if f.endswith(".xml") and (not a.only or a.only in f))
    results = []
    for s in scenes:
        path = os.path.join(a.suite, s)
        stem = s[:-4]
        integrator = "volpathmis" if stem.endswith("volpathmis") else "volpath"
        ref_file = os.path.join(CACHE, f"media-{stem}-ref{a.ref_spp}-spectral.npy")
        mit_file = os.path.join(CACHE, f"media-{stem}-mi{a.spp}-spectral.npy")
        if not os.path.exists(ref_file):
            np.save(ref_file, mitsuba(path, integrator, a.ref_spp, 1, 0))
        if not os.path.exists(mit_file):
            np.save(mit_file, mitsuba(path, integrator, a.spp, 7, 0))
        ref, mit = np.load(ref_file), np.load(mit_file)
        out = os.path.join(CACHE, f"media-{stem}-caustica{a.spp}-spectral.pfm")
        cmd = [a.caustica, "render", path, "-o", out, "--spp", str(a.spp), "-q", "--seed", "3", "--spectral",
               "--integrator", integrator]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            first = done.stderr.strip().splitlines()[0] if done.stderr.strip() else f"exit {done.returncode}"
            print(f"{stem:44s} caustica failed: {first}", flush=True)
            results.append(False)
            continue
        img = read_pfm(out)
        c, m = relmse(blocks(img), blocks(ref)), relmse(blocks(mit), blocks(ref))
        ratio = float(img.mean() / ref.mean())
        ok = c <= 2 * m + 1e-4 and abs(ratio - 1) <= 0.01
        results.append(ok)
        print(f"{stem:44s} caustica relMSE(4x4) {c:.2e}  mitsuba {m:.2e}  mean ratio {ratio:.4f}  "
              f"{'PASS' if ok else 'FAIL'}", flush=True)
    print(f"{sum(results)} passed, {len(results) - sum(results)} failed")
    return 0 if all(results) else 1


if __name__ == "__main__":
    sys.exit(main())

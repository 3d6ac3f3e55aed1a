#!/usr/bin/env python3
"""Denoised previews against a shared reference: renders a shared scene with Caustica's Python
package at a short budget with the albedo and normal guides, denoises it with Open Image
Denoise (caustica.denoise, pyoidn), and prints the relative MSE of both images against the
scene's reference, per pixel and on 4×4 blocks (`caustica compare`).

    python3 benches/denoise.py ../shared/scenes/cbox/cbox.xml --spp 16 --integrator path

Needs the package built (`pip install "./python[denoise]"`) and the release binary.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

import caustica

HERE = os.path.dirname(os.path.abspath(__file__))
CLI = os.path.join(HERE, "..", "target", "release", "caustica")


def write_pfm(path, img):
    with open(path, "wb") as f:
        h, w, _ = img.shape
        f.write(b"PF\n%d %d\n-1.0\n" % (w, h))
        f.write(np.ascontiguousarray(img[::-1], dtype="<f4").tobytes())


def compare(test, reference, downsample):
    args = [CLI, "compare", test, reference] + (["--downsample", str(downsample)] if downsample > 1 else [])
    out = subprocess.run(args, capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        if "relative MSE" in line or "relMSE" in line:
            return line.strip()
    return out.strip()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--reference", help="default: reference.exr beside the scene")
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--integrator", default="path")
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("-D", dest="defines", action="append", default=[], help="name=value")
    a = ap.parse_args()
    reference = a.reference or os.path.join(os.path.dirname(a.scene), "reference.exr")
    defines = dict(d.split("=", 1) for d in a.defines)
    s = caustica.Scene(a.scene, defines=defines, res=a.res, rfilter="box", integrator=a.integrator)
    s.set_aovs(["albedo", "normal"])
    out = s.render(spp=a.spp, seed=a.seed)
    clean = caustica.denoise(out)
    with tempfile.TemporaryDirectory() as d:
        noisy_p, clean_p = os.path.join(d, "noisy.pfm"), os.path.join(d, "denoised.pfm")
        write_pfm(noisy_p, out.image)
        write_pfm(clean_p, clean.image)
        result = {
            "scene": a.scene,
            "integrator": a.integrator,
            "spp": out.samples,
            "render_s": round(out.seconds, 2),
            "noisy": compare(noisy_p, reference, 1),
            "denoised": compare(clean_p, reference, 1),
            "noisy_4x4": compare(noisy_p, reference, 4),
            "denoised_4x4": compare(clean_p, reference, 4),
        }
    json.dump(result, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Writes the per-block statistics of independent Mitsuba 3 renders, the reference that
tests/scene_loading.rs's spectral test compares Caustica's spectral transport with.

    python3 tests/mitsuba_compat/spectral_blocks.py OUT.txt "DESCRIPTION" PASS1.exr PASS2.exr ...

Each pass is one Mitsuba render (llvm_ad_spectral, another seed each; made with
../shared/tools/render_reference.py --variant llvm_ad_spectral --seed K). Per 4x4 block
(row-major) and channel it writes the mean over the passes and the standard error of that
mean, one "mean stderr" line each, after a comment line saying what was rendered.
"""
import sys

import numpy as np
import mitsuba as mi

mi.set_variant("scalar_rgb")
out, description, files = sys.argv[1], sys.argv[2], sys.argv[3:]
blocks = []
for f in files:
    img = np.array(mi.Bitmap(f).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32))
    h, w, _ = img.shape
    blocks.append(img.reshape(h // 4, 4, w // 4, 4, 3).mean(axis=(1, 3)))
b = np.array(blocks)
mean, se = b.mean(0), b.std(0, ddof=1) / np.sqrt(len(files))
with open(out, "w") as f:
    f.write(f"# {description}; {len(files)} passes; per 4x4 block (row-major) and channel: mean, standard error\n")
    for m, e in zip(mean.reshape(-1), se.reshape(-1)):
        f.write(f"{m:.6g} {e:.3g}\n")

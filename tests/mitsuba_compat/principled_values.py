#!/usr/bin/env python3
"""Writes tests/data/principled.txt: values of Mitsuba 3's `principled` and `principledthin`
BSDFs (eval times cosine, and pdf) for random parameters and direction pairs, which the unit
tests in src/bsdf/tests_principled.rs compare Caustica's implementation against.

    python3 tests/mitsuba_compat/principled_values.py     (needs pip install mitsuba==3.9.1)

Line format: `plugin mode key=value... | wi.x wi.y wi.z | wo.x wo.y wo.z | r g b pdf`.
"""
import math
import os
import random

import drjit as dr
import mitsuba as mi

mi.set_variant("scalar_rgb")
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "principled.txt")


def direction(rng, lower_ok):
    while True:
        v = [rng.gauss(0, 1) for _ in range(3)]
        n = math.sqrt(sum(x * x for x in v))
        if n > 1e-3:
            v = [x / n for x in v]
            if abs(v[2]) > 0.05 and (lower_ok or v[2] > 0):
                return v


def main():
    rng = random.Random(7)
    lines = []
    for case in range(320):
        thin = case >= 200
        plugin = "principledthin" if thin else "principled"
        names = ["roughness", "anisotropic", "spec_trans", "spec_tint", "sheen", "sheen_tint", "flatness"]
        names += ["diff_trans"] if thin else ["metallic", "clearcoat", "clearcoat_gloss"]
        params = {}
        for n in names:
            if rng.random() < 0.6:
                params[n] = round(rng.uniform(0.02, 2.0 if n == "diff_trans" else 1.0), 3)
        if "roughness" in params:
            params["roughness"] = round(max(params["roughness"], 0.08), 3)
        if thin or rng.random() < 0.5:
            params["eta"] = round(rng.uniform(1.1, 2.0), 3)
        else:
            params["specular"] = round(rng.uniform(0.05, 1.0), 3)
        base = [round(rng.uniform(0.05, 0.95), 3) for _ in range(3)]
        d = {"type": plugin, "base_color": {"type": "rgb", "value": base}}
        d.update(params)
        bsdf = mi.load_dict(d)
        mode = "importance" if (not thin and rng.random() < 0.25) else "radiance"
        ctx = mi.BSDFContext(mi.TransportMode.Importance if mode == "importance" else mi.TransportMode.Radiance)
        lower_ok = thin or params.get("spec_trans", 0) > 0
        wi = direction(rng, lower_ok)
        # half the pairs near the mirror or refracted direction, where the GGX lobe is large
        wo = direction(rng, True)
        if rng.random() < 0.5:
            si0 = dr.zeros(mi.SurfaceInteraction3f)
            si0.wi = mi.Vector3f(wi)
            bs, _ = bsdf.sample(ctx, si0, rng.random(), mi.Point2f(rng.random(), rng.random()))
            if bs.pdf > 0:
                wo = [bs.wo[0], bs.wo[1], bs.wo[2]]
        si = dr.zeros(mi.SurfaceInteraction3f)
        si.wi = mi.Vector3f(wi)
        si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
        v = bsdf.eval(ctx, si, mi.Vector3f(wo))
        pdf = bsdf.pdf(ctx, si, mi.Vector3f(wo))
        kv = " ".join(f"{k}={params[k]}" for k in sorted(params))
        kv += f" base_color={base[0]},{base[1]},{base[2]}"
        lines.append(
            f"{plugin} {mode} {kv} | {wi[0]:.7f} {wi[1]:.7f} {wi[2]:.7f} | {wo[0]:.7f} {wo[1]:.7f} {wo[2]:.7f} | "
            f"{v[0]:.7g} {v[1]:.7g} {v[2]:.7g} {pdf:.7g}"
        )
    with open(OUT, "w") as f:
        f.write(f"# Mitsuba {mi.__version__} principled/principledthin values, by principled_values.py\n")
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Renders each scene in scenes/ with Mitsuba 3 and with Caustica at equal spp and compares
them, as ../shared/tools/mitsuba_suite.py --mitsuba does: a high-spp Mitsuba reference
(cached), a Mitsuba render at the test spp with another seed (its own noise) and Caustica at
the test spp. Prints, per scene, relMSE on 4x4 blocks against the reference for both, the
mean ratio Caustica/reference, and PASS when Caustica's block relMSE is at most twice
Mitsuba's own plus 1e-4 and the mean is within 1 %.

    python3 tests/mitsuba_compat/run.py [--caustica target/release/caustica] [--spp 1024]
                                        [--ref-spp 4096] [--only SUBSTR] [--spectral]

--spectral compares Caustica's spectral transport with Mitsuba's llvm_ad_spectral variant
(integrators without spectral transport are reported as refused).

Needs Mitsuba 3 (pip install mitsuba==3.9.1 numpy openexr) and ../shared/tools. Data files the
scenes use (a serialized mesh, BMP/TGA textures) are written by gen_data.py first.
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
TOOLS = os.path.abspath(os.path.join(ROOT, "..", "shared", "tools"))
CACHE = os.path.expanduser("~/.cache/caustica_compat")


def compare(test, ref):
    out = subprocess.run([sys.executable, os.path.join(TOOLS, "compare.py"), test, ref, "--block", "4", "--json"],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--caustica", default=os.path.join(ROOT, "target", "release", "caustica"))
    p.add_argument("--spp", type=int, default=1024)
    p.add_argument("--ref-spp", type=int, default=4096)
    p.add_argument("--only", default=None)
    p.add_argument("--integrator", default=None, help="Caustica integrator (default: the scene's)")
    p.add_argument("--spectral", action="store_true", help="spectral transport against llvm_ad_spectral")
    a = p.parse_args()
    mode = "-spectral" if a.spectral else ""
    subprocess.run([sys.executable, os.path.join(HERE, "gen_data.py")], check=True)
    os.makedirs(CACHE, exist_ok=True)
    scenes = sorted(f for f in os.listdir(os.path.join(HERE, "scenes")) if f.endswith(".xml"))
    if a.only:
        scenes = [s for s in scenes if a.only in s]
    results = []
    for s in scenes:
        path = os.path.join(HERE, "scenes", s)
        stem = s[:-4]
        stamp = str(int(os.path.getmtime(path)))
        ref = os.path.join(CACHE, f"{stem}-{stamp}-ref{a.ref_spp}{mode}.exr")
        mit = os.path.join(CACHE, f"{stem}-{stamp}-mi{a.spp}{mode}.exr")
        tst = os.path.join(CACHE, f"{stem}-caustica{a.spp}{mode}.exr")
        rr = [sys.executable, os.path.join(TOOLS, "render_reference.py"), path, "--rfilter", "scene"]  # scenes use box filters
        if a.spectral:
            rr += ["--variant", "llvm_ad_spectral"]
        try:
            if not os.path.exists(ref):
                subprocess.run(rr + [str(a.ref_spp), ref, "--pass-spp", "1024", "--seed", "1"], check=True,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            if not os.path.exists(mit):
                subprocess.run(rr + [str(a.spp), mit, "--pass-spp", str(min(a.spp, 1024)), "--seed", "7"],
                               check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        except subprocess.CalledProcessError as e:
            # Mitsuba itself cannot render some scenes in some variants (e.g. `rawconstant`
            # colours in its spectral variants): nothing to compare against
            last = (e.stderr or "").strip().splitlines()
            print(f"{stem:32s} skipped: Mitsuba failed: {last[-1] if last else e.returncode}", flush=True)
            continue
        cmd = [a.caustica, "render", path, "-o", tst, "--spp", str(a.spp), "--rfilter", "box", "-q", "--seed", "3"]
        if a.integrator:
            cmd += ["--integrator", a.integrator]
        if a.spectral:
            cmd += ["--spectral"]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            first = done.stderr.strip().splitlines()[0] if done.stderr.strip() else f"exit {done.returncode}"
            if a.spectral and "spectral" in first:
                # spectral transport refuses what it lacks, with the reason: not a mismatch
                print(f"{stem:32s} refused: {first}", flush=True)
                continue
            raise SystemExit(f"{stem}: caustica failed: {first}")
        c, m = compare(tst, ref), compare(mit, ref)
        ok = c["relmse"] <= 2 * m["relmse"] + 1e-4 and abs(c["ratio"] - 1) <= 0.01
        results.append(ok)
        print(f"{stem:32s} caustica relMSE(4x4) {c['relmse']:.2e}  mitsuba {m['relmse']:.2e}  "
              f"mean ratio {c['ratio']:.4f}  {'PASS' if ok else 'FAIL'}", flush=True)
    print(f"{sum(results)} passed, {len(results) - sum(results)} failed")
    return 0 if all(results) else 1


if __name__ == "__main__":
    sys.exit(main())

"""Denoised previews: every integrator gives albedo and normal layers, and caustica.denoise
(Open Image Denoise through pyoidn, when installed) lowers a short render's error against a
long one."""

import sys

import numpy as np
import pytest

import caustica

SMALL = {"res": 48}


def _rel_mse(a, b):
    return float(np.mean((a - b) ** 2 / (b ** 2 + 1e-2)))


@pytest.mark.parametrize("integrator", ["path", "volpath", "photonmapper", "sppm", "ptracer", "vcm", "bdpt"])
def test_every_integrator_gives_the_guides(integrator):
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines={"res": 16}, integrator=integrator)
    s.set_aovs(["albedo", "normal"])
    out = s.render(spp=2, seed=1)
    assert set(out.aovs) == {"albedo", "normal"}
    assert 0 <= out.aovs["albedo"].min() and out.aovs["albedo"].max() <= 1
    assert np.abs(out.aovs["normal"]).max() <= 1 + 1e-5 and out.aovs["normal"].any()


def test_denoising_lowers_the_error_of_a_short_render():
    pytest.importorskip("pyoidn")
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines=SMALL, integrator="path")
    reference = s.render(spp=1024, seed=2).image
    s.set_aovs(["albedo", "normal"])
    noisy = s.render(spp=4, seed=1)
    clean = caustica.denoise(noisy)
    assert clean.image.shape == noisy.image.shape and clean.image.dtype == np.float32
    assert "albedo, normal" in clean.notes[-1]
    before, after = _rel_mse(noisy.image, reference), _rel_mse(clean.image, reference)
    assert after < 0.5 * before, (before, after)
    # the render itself is left as it was
    assert noisy.notes == [] or "denoised" not in noisy.notes[-1]


def test_denoise_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyoidn", None)
    out = caustica.Scene(caustica.BUILTIN_SCENE, defines={"res": 8}, integrator="path").render(spp=1)
    with pytest.raises(ImportError, match="pip install"):
        caustica.denoise(out)

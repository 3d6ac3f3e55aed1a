"""The Python package: the one-call form against the CLI, the object API, parameters,
defines, AOVs, progress, budgets."""

import subprocess

import numpy as np
import pytest

import caustica
from conftest import REPO, read_pfm

SMALL = {"res": 24}


@pytest.mark.parametrize("integrator", [None, "path"])
def test_builtin_scene_matches_the_cli_with_the_same_seed(cli, tmp_path, integrator):
    out = tmp_path / "cli.pfm"
    cmd = [cli, "render", str(REPO / "assets" / "builtin-cornell.xml"), "-D", "res=24", "--spp", "4"]
    cmd += ["--seed", "7", "-q", "-o", str(out)]
    if integrator:
        cmd += ["--integrator", integrator]
    subprocess.run(cmd, check=True)
    img = caustica.render(caustica.BUILTIN_SCENE, spp=4, seed=7, defines=SMALL, integrator=integrator)
    assert img.dtype == np.float32 and img.shape == (24, 24, 3)
    assert img.mean() > 0.01
    np.testing.assert_array_equal(img, read_pfm(out))
    # another seed gives other pixels
    other = caustica.render(caustica.BUILTIN_SCENE, spp=4, seed=8, defines=SMALL, integrator=integrator)
    assert not np.array_equal(img, other)


def test_scene_from_a_file_and_from_text_agree(tmp_path):
    path = tmp_path / "box.xml"
    path.write_text(caustica.BUILTIN_SCENE)
    a = caustica.render(path, spp=2, seed=1, defines=SMALL, integrator="path")
    b = caustica.render(str(path), spp=2, seed=1, defines=SMALL, integrator="path")
    c = caustica.Scene.from_string(caustica.BUILTIN_SCENE, defines=SMALL, integrator="path").render(spp=2, seed=1)
    d = caustica.Scene.load(str(path), defines=SMALL, integrator="path").render(spp=2, seed=1)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c.image)
    np.testing.assert_array_equal(a, d.image)


def test_object_api():
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines={"res": 20, "spp": 3})
    assert s.resolution == (20, 20) and s.spp == 3
    assert s.integrator == "photonmapper"
    s.set_integrator("path")
    assert s.integrator == "path"
    out = s.render(seed=2)
    assert out.samples == 3 and out.unit == "spp" and out.passes >= 1 and out.rays > 0
    assert out.image.shape == (20, 20, 3) and out.image.dtype == np.float32
    assert not out.interrupted and out.aovs == {}
    # the res override keeps the aspect ratio or sets both sides
    assert caustica.Scene(caustica.BUILTIN_SCENE, res=(16, 8)).resolution == (16, 8)


def test_params_change_the_integrator():
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines=SMALL, integrator="path")
    full = s.render(spp=4, seed=1).image
    s.set_param("max_depth", 1)  # emitters seen directly only
    direct_only = s.render(spp=4, seed=1).image
    assert direct_only.mean() < 0.5 * full.mean()
    # the one-call form's params dict is the same setting
    same = caustica.render(caustica.BUILTIN_SCENE, spp=4, seed=1, defines=SMALL, integrator="path",
                           params={"max_depth": 1})
    np.testing.assert_array_equal(direct_only, same)
    # booleans and floats are spelled as in XML
    pm = caustica.Scene(caustica.BUILTIN_SCENE, defines=SMALL)
    pm.set_params({"final_gather": False, "alpha": 0.5, "filter": "cone"})


def test_defines_set_scene_parameters():
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines={"res": 12, "integrator": "path", "spp": 2})
    assert s.resolution == (12, 12) and s.integrator == "path" and s.spp == 2
    img = caustica.render(caustica.BUILTIN_SCENE, defines={"res": 10, "integrator": "sppm"}, spp=2)
    assert img.shape == (10, 10, 3)


def test_bidirectional_integrators_agree_with_the_path_tracer():
    # the built-in box: vcm and bdpt against path, on the mean of a small render
    means = {}
    for integrator in ["path", "bdpt", "vcm"]:
        s = caustica.Scene(caustica.BUILTIN_SCENE, defines={"res": 16}, integrator=integrator)
        means[integrator] = float(s.render(spp=64, seed=3).image.mean())
    assert abs(means["bdpt"] / means["path"] - 1) < 0.03, means
    assert abs(means["vcm"] / means["path"] - 1) < 0.03, means
    with pytest.raises(caustica.SceneError, match="mode"):
        s = caustica.Scene(caustica.BUILTIN_SCENE, defines={"res": 16}, integrator="vcm")
        s.set_params({"mode": "nope"})


def test_aovs_are_float32_arrays():
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines=SMALL)
    s.set_params({"photons_per_pass": 5000, "caustic_photons_per_pass": 5000})
    s.set_aovs(["direct", "caustic", "indirect"])
    assert s.layers == ["rgb", "direct", "caustic", "indirect"]
    out = s.render(spp=2, seed=1)
    assert sorted(out.aovs) == ["caustic", "direct", "indirect"]
    for a in out.aovs.values():
        assert a.shape == (24, 24, 3) and a.dtype == np.float32
    assert out.aovs["direct"].mean() > 0


def test_progress_sees_the_image_so_far_and_can_stop_the_render():
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines=SMALL, integrator="path")
    events = []

    def cb(e):
        events.append(e)

    out = s.render(spp=40, seed=1, progress=cb, progress_interval=0.01)
    passes = [e for e in events if e["kind"] == "pass"]
    assert len(passes) == out.passes >= 3
    assert [e["samples"] for e in passes][-1] == 40
    assert all(e["image"].shape == (24, 24, 3) and e["image"].dtype == np.float32 for e in passes)
    np.testing.assert_array_equal(passes[-1]["image"], out.image)
    # returning False stops at the next pass boundary, keeping what was rendered
    stopped = s.render(spp=1000, seed=1, progress=lambda e: False if e["kind"] == "pass" else None)
    assert stopped.interrupted and 0 < stopped.samples < 1000


def test_progress_reports_every_phase_with_an_eta():
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines={"res": 64})
    s.set_params({"progressive": False, "global_photons": 50000, "caustic_photons": 50000})
    events = []
    s.render(spp=16, seed=1, progress=events.append, progress_interval=0.02)
    progress = [e for e in events if e["kind"] == "progress"]
    stages = [e["stage"] for e in progress]
    # every phase, in order, each with a known length
    order = ["photons", "kd-tree", "irradiance", "render"]
    assert set(order) <= set(stages), stages
    assert [stages.index(x) for x in order] == sorted(stages.index(x) for x in order), stages
    assert all(e["total"] > 0 and 0 <= e["done"] <= e["total"] for e in progress)
    etas = [e["eta"] for e in progress if e["stage"] == "render" and e["eta"] is not None]
    assert etas and all(t >= 0 for t in etas)


def test_an_exception_in_the_callback_stops_the_render_and_is_raised():
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines=SMALL, integrator="path")

    def cb(e):
        if e["kind"] == "pass":
            raise ZeroDivisionError("from the callback")

    with pytest.raises(ZeroDivisionError, match="from the callback"):
        s.render(spp=1000, progress=cb)


def test_time_budget():
    import time

    s = caustica.Scene(caustica.BUILTIN_SCENE, defines=SMALL, integrator="path")
    t = time.perf_counter()
    out = s.render(time=0.5)
    assert time.perf_counter() - t < 5 and out.samples >= 1 and not out.interrupted


def test_spectral_transport_matches_the_cli_and_refuses_what_it_lacks(cli, tmp_path):
    out = tmp_path / "cli.pfm"
    cmd = [cli, "render", str(REPO / "assets" / "builtin-cornell.xml"), "-D", "res=24", "--spp", "4"]
    subprocess.run(cmd + ["--seed", "3", "-q", "--spectral", "--integrator", "path", "-o", str(out)], check=True)
    img = caustica.render(caustica.BUILTIN_SCENE, spp=4, seed=3, defines=SMALL, integrator="path", spectral=True)
    np.testing.assert_array_equal(img, read_pfm(out))
    rgb = caustica.render(caustica.BUILTIN_SCENE, spp=4, seed=3, defines=SMALL, integrator="path")
    assert not np.array_equal(img, rgb)
    with pytest.raises(caustica.SceneError, match="spectral"):
        caustica.Scene(
            caustica.BUILTIN_SCENE, defines=SMALL, integrator="photonmapper", params={"progressive": False}, spectral=True
        )

"""Rendering across machines on Ray: passes rendered as tasks on a local Ray instance with two
workers and merged in pass order give one machine's image bit for bit."""

import numpy as np
import pytest

import caustica
from caustica import distributed

ray = pytest.importorskip("ray")

SMALL = {"res": 24}


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        yield
    finally:
        ray.shutdown()


def test_split_keeps_passes_contiguous_and_in_order():
    plan = [1, 1, 2, 4, 8, 16, 16, 16, 16]
    for parts in range(1, 12):
        r = distributed.split(plan, parts)
        assert r[0][0] == 0 and r[-1][1] == len(plan)
        assert all(a < b for a, b in r) and all(r[i][1] == r[i + 1][0] for i in range(len(r) - 1))
        assert len(r) == min(parts, len(plan))


@pytest.mark.parametrize("integrator,params", [
    ("path", {}),
    ("photonmapper", {"spp_per_pass": 2, "photons_per_pass": 4000, "caustic_photons_per_pass": 4000}),
    ("photonmapper", {"progressive": False, "global_photons": 4000, "caustic_photons": 4000}),
])
def test_ray_render_equals_one_machine_bit_for_bit(local_ray, integrator, params):
    spp, seed = 14, 11
    one = caustica.Scene(caustica.BUILTIN_SCENE, defines=SMALL, integrator=integrator, params=params)
    expected = one.render(spp=spp, seed=seed)
    assert len(one.pass_plan(spp)) >= 4
    out = distributed.render(caustica.BUILTIN_SCENE, spp=spp, seed=seed, integrator=integrator, params=params,
                             defines=SMALL, tasks=3)
    assert "3 tasks" in out.notes[-1]
    assert out.samples == expected.samples == spp and out.passes == expected.passes
    assert out.image.dtype == np.float32 and out.image.shape == (24, 24, 3)
    np.testing.assert_array_equal(out.image, expected.image)
    # the tasks' ray counts add up to one machine's
    assert out.rays == expected.rays


def test_ray_refuses_integrators_whose_passes_depend_on_each_other(local_ray):
    with pytest.raises(ValueError, match="sppm"):
        distributed.render(caustica.BUILTIN_SCENE, spp=4, integrator="sppm", defines=SMALL)


def test_merging_needs_every_pass_once():
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines=SMALL, integrator="path")
    n = len(s.pass_plan(8))
    a, b = s.render_passes(0, 1, spp=8, seed=1), s.render_passes(1, n, spp=8, seed=1)
    np.testing.assert_array_equal(s.merge_passes([b, a]).image, s.render(spp=8, seed=1).image)
    with pytest.raises(ValueError, match="missing"):
        s.merge_passes([b])
    with pytest.raises(ValueError, match="more than one"):
        s.merge_passes([a, a, b])
    with pytest.raises(ValueError, match="cut short|magic"):
        s.merge_passes([a[:100], b])
    with pytest.raises(ValueError, match="not within"):
        s.render_passes(0, n + 1, spp=8)


def test_a_shipped_scene_keeps_its_defines(local_ray):
    shipped = distributed.ship(caustica.BUILTIN_SCENE, defines=SMALL)
    out = distributed.render(shipped, spp=2, seed=1, integrator="path", tasks=2)
    assert out.image.shape == (24, 24, 3)
    with pytest.raises(ValueError, match="other defines"):
        distributed.render(shipped, spp=2, integrator="path", defines={"res": 32})

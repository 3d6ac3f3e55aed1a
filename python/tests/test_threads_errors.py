"""Two Python threads rendering at once (the GIL is released), Ctrl-C, and errors as
exceptions with the scene's file:line:col."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import caustica

SMALL = {"res": 24}


def test_two_python_threads_render_at_once():
    scenes = [caustica.Scene(caustica.BUILTIN_SCENE, defines=SMALL, integrator="path") for _ in range(2)]
    expected = [s.render(spp=64, seed=i, threads=1).image for i, s in enumerate(scenes)]
    results, spans, errors = [None, None], [None, None], []

    def work(i):
        try:
            t0 = time.perf_counter()
            results[i] = scenes[i].render(spp=64, seed=i, threads=1).image
            spans[i] = (t0, time.perf_counter())
        except BaseException as e:  # noqa: BLE001 - reported below
            errors.append(e)

    ticks = 0
    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    # the main thread keeps running Python while both render: the GIL is free
    while any(t.is_alive() for t in threads):
        ticks += 1
        time.sleep(0.001)
    assert not errors, errors
    for r, e in zip(results, expected):
        np.testing.assert_array_equal(r, e)
    # the two renders overlapped in time
    (a0, a1), (b0, b1) = spans
    assert a0 < b1 and b0 < a1, spans
    assert ticks > 10


def test_one_scene_rendered_from_two_threads():
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines=SMALL, integrator="path")
    expected = s.render(spp=8, seed=3).image
    out = [None, None]
    ts = [threading.Thread(target=lambda i=i: out.__setitem__(i, s.render(spp=8, seed=3).image)) for i in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    for o in out:
        np.testing.assert_array_equal(o, expected)


def test_changing_a_scene_while_it_renders_is_refused():
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines=SMALL, integrator="path")
    seen = []

    def cb(e):
        if e["kind"] == "pass" and not seen:
            with pytest.raises(RuntimeError, match="rendering"):
                s.set_param("max_depth", 2)
            seen.append(True)

    s.render(spp=4, progress=cb)
    assert seen
    s.set_param("max_depth", 2)  # and allowed afterwards


def test_ctrl_c_stops_the_render_and_raises_keyboard_interrupt():
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals reach the main thread only")
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines={"res": 64}, integrator="path")
    # Python's own Ctrl-C handler, whatever an earlier test (Ray's driver) left installed
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
        t0 = time.perf_counter()
        timer.start()
        with pytest.raises(KeyboardInterrupt) as caught:
            s.render(time=60)
        took = time.perf_counter() - t0
    finally:
        signal.signal(signal.SIGINT, previous)
    # behaviour, not speed: the interrupt cut the 60 s budget short (by far, on any machine)
    assert took < 30, took
    # the interrupt carries the image of the passes that finished
    assert isinstance(caught.value, caustica.RenderInterrupted)
    partial = caught.value.render
    assert partial.interrupted and partial.samples >= 1 and partial.image.shape == (64, 64, 3)
    assert partial.image.mean() > 0 and np.isfinite(partial.image).all()
    # the scene renders again afterwards
    assert s.render(spp=1).samples == 1


def test_scene_errors_carry_file_line_and_column(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text('<scene version="3.0.0">\n    <shape type="sphere"><float name="raduis" value="1"/></shape>\n</scene>\n')
    with pytest.raises(caustica.SceneError) as e:
        caustica.Scene(bad)
    assert str(e.value).startswith(f"{bad}:2:")
    assert "raduis" in str(e.value) and "did you mean 'radius'" in str(e.value)
    assert e.value.file == str(bad) and e.value.line == 2 and e.value.column > 1
    assert e.value.hint and "radius" in e.value.hint
    # broken XML text, a missing file, an unknown integrator and parameter, a wrong value
    with pytest.raises(caustica.SceneError, match=r"scene\.xml:1:"):
        caustica.render("<scene version='3.0.0'><shape", spp=1)
    with pytest.raises(caustica.SceneError, match="nonexistent"):
        caustica.Scene(tmp_path / "nonexistent.xml")
    with pytest.raises(caustica.SceneError, match="not supported"):
        caustica.render(caustica.BUILTIN_SCENE, integrator="bidir", defines=SMALL)
    with pytest.raises(caustica.SceneError, match="global_photonz") as e:
        caustica.render(caustica.BUILTIN_SCENE, params={"global_photonz": 1}, defines=SMALL)
    assert "global_photons" in str(e.value)
    with pytest.raises(caustica.SceneError):
        caustica.render(caustica.BUILTIN_SCENE, params={"max_depth": "deep"}, defines=SMALL)
    # a define is checked where the scene uses it
    with pytest.raises(caustica.SceneError, match=r"scene\.xml:\d+:\d+: 'many' is not an integer"):
        caustica.render(caustica.BUILTIN_SCENE, defines={"res": "many"})


def test_bad_arguments_are_python_errors():
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines=SMALL, integrator="path")
    # the command line's words for the same values: one validation serves both
    with pytest.raises(ValueError, match="spp must be at least 1"):
        s.render(spp=0)
    with pytest.raises(ValueError, match="time must be a positive number of seconds"):
        s.render(time=-1)
    with pytest.raises(ValueError, match="time must be a positive number of seconds"):
        s.render(time=1e30)
    with pytest.raises(ValueError, match="threads must be at least 1"):
        s.render(threads=0)
    with pytest.raises(OverflowError):
        s.render(seed=-1)
    with pytest.raises(ValueError, match="photon mapper|photonmapper"):
        s.set_aovs(["direct"])
    with pytest.raises(ValueError, match="rfilter"):
        caustica.Scene(caustica.BUILTIN_SCENE, rfilter="sinc")
    with pytest.raises(ValueError, match="resolution"):
        caustica.Scene(caustica.BUILTIN_SCENE, res=0)
    with pytest.raises(TypeError):
        caustica.render(12345)
    with pytest.raises(TypeError):
        s.set_param("max_depth", [1])


def test_integrator_replaces_a_scene_default_that_caustica_lacks():
    # as shared/scenes/cornell-box: `$integrator` defaults to a plugin Caustica does not have,
    # and the CLI's --integrator path renders it; so must integrator="path"
    xml = caustica.BUILTIN_SCENE.replace('<default name="integrator" value="photonmapper"/>',
                                         '<default name="integrator" value="bdpt_guided"/>')
    assert xml != caustica.BUILTIN_SCENE
    with pytest.raises(caustica.SceneError, match="bdpt_guided"):
        caustica.Scene(xml, defines=SMALL)
    img = caustica.render(xml, integrator="path", params={"max_depth": 3}, defines=SMALL, spp=2)
    assert img.shape == (24, 24, 3) and np.isfinite(img).all() and img.mean() > 0
    s = caustica.Scene(xml, defines=SMALL, integrator="direct")
    assert s.integrator == "direct"

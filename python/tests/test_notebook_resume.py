"""Long renders from Python: a render killed with SIGKILL and resumed from its state ends with
the uninterrupted image bit for bit; a Render shows itself as a PNG in Jupyter; a progress bar
when tqdm is installed."""

import os
import signal
import struct
import subprocess
import sys
import time
import zlib

import numpy as np
import pytest

import caustica

PARAMS = {
    "path": {"max_depth": 40},
    "photonmapper": {"spp_per_pass": 1, "photons_per_pass": 20000},
    "sppm": {"photon_count": 20000},
}

CHILD = """
import sys, caustica
integrator, params, state = sys.argv[1], eval(sys.argv[2]), sys.argv[3]
s = caustica.Scene(caustica.BUILTIN_SCENE, defines={"res": 24}, integrator=integrator, params=params)
s.render(spp=40, seed=2, threads=2, checkpoint=0.001, state=state)
"""


@pytest.mark.parametrize("integrator", ["path", "photonmapper", "sppm"])
def test_a_killed_render_resumes_to_the_uninterrupted_image(tmp_path, integrator):
    scene = caustica.Scene(caustica.BUILTIN_SCENE, defines={"res": 24}, integrator=integrator,
                           params=PARAMS[integrator])
    whole = scene.render(spp=40, seed=2, threads=2)
    state = tmp_path / "render.state"
    child = subprocess.Popen([sys.executable, "-c", CHILD, integrator, repr(PARAMS[integrator]), str(state)])
    t = time.time()
    while not state.exists() and time.time() - t < 120 and child.poll() is None:
        time.sleep(0.002)
    child.send_signal(signal.SIGKILL)
    assert child.wait() == -signal.SIGKILL, "the render ended before it was killed: make it longer"
    resumed = scene.render(spp=40, seed=2, threads=1, resume=state)
    assert resumed.samples == whole.samples and resumed.passes == whole.passes
    np.testing.assert_array_equal(resumed.image, whole.image)
    # the state's bytes do as well as its path; a state of another render is refused
    np.testing.assert_array_equal(scene.render(spp=40, resume=state.read_bytes()).image, whole.image)
    with pytest.raises(ValueError, match="seed"):
        scene.render(spp=40, seed=3, resume=state)
    other = caustica.Scene(caustica.BUILTIN_SCENE, defines={"res": 24}, integrator="volpath")
    with pytest.raises(ValueError, match="'volpath'"):
        other.render(spp=40, resume=state)


def test_checkpoints_need_a_period_and_a_path(tmp_path):
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines={"res": 8}, integrator="path")
    with pytest.raises(ValueError, match="together"):
        s.render(spp=1, checkpoint=1.0)
    with pytest.raises(ValueError, match="positive"):
        s.render(spp=1, checkpoint=-1.0, state=tmp_path / "s")
    out = s.render(spp=4, checkpoint=1e-6, state=tmp_path / "s")
    assert (tmp_path / "s").stat().st_size > 8 * 8 * 4 * 8
    np.testing.assert_array_equal(s.render(spp=4, resume=tmp_path / "s").image, out.image)


def _png_chunks(data):
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    at, chunks = 8, {}
    while at < len(data):
        (n,), kind = struct.unpack(">I", data[at:at + 4]), data[at + 4:at + 8]
        chunks.setdefault(kind, b"")
        chunks[kind] += data[at + 8:at + 8 + n]
        at += 12 + n
    return chunks


def _unfilter(raw, w, h, bpp):
    """PNG's five row filters undone (the PNG specification, section 9)."""
    stride, prev, out = w * bpp, bytearray(w * bpp), []
    for y in range(h):
        kind, row = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = row[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if kind == 1:
                row[i] = (row[i] + a) & 255
            elif kind == 2:
                row[i] = (row[i] + b) & 255
            elif kind == 3:
                row[i] = (row[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                row[i] = (row[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
            else:
                assert kind == 0, kind
        out.append(bytes(row))
        prev = row
    return np.frombuffer(b"".join(out), dtype=np.uint8).reshape(h, w, bpp)


def test_a_render_shows_itself_as_a_png():
    out = caustica.Scene(caustica.BUILTIN_SCENE, defines={"res": 20}, integrator="path").render(spp=4, seed=1)
    chunks = _png_chunks(out._repr_png_())
    w, h, depth, colour = struct.unpack(">IIBB", chunks[b"IHDR"][:10])
    assert (w, h, depth, colour) == (20, 20, 8, 2)
    px = _unfilter(zlib.decompress(chunks[b"IDAT"]), w, h, 3).astype(np.float64) / 255
    # sRGB of the clamped linear image
    lin = np.clip(out.image.astype(np.float64), 0, 1)
    srgb = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)
    assert np.abs(px - srgb).max() <= 1 / 255 + 1e-9


def test_a_progress_bar_with_tqdm(capsys):
    pytest.importorskip("tqdm")
    s = caustica.Scene(caustica.BUILTIN_SCENE, defines={"res": 16}, integrator="path")
    events = []
    out = s.render(spp=20, seed=1, bar=True, progress=events.append, progress_interval=0.01)
    err = capsys.readouterr().err
    assert "20 spp" in err and "render" in err, err
    # the caller's callback still sees every pass
    assert [e["samples"] for e in events if e["kind"] == "pass"][-1] == out.samples == 20
    # outside a notebook there is no bar unless asked for
    s.render(spp=2)
    assert capsys.readouterr().err == ""

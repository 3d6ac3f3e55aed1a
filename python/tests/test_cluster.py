"""Rendering on a real Ray cluster: a head and two worker nodes started with `ray start`, each
in a working directory of its own. The scene (a mesh and a texture) is shipped and its files
deleted before the render, so no node can read them: the image is still the one-machine image
bit for bit, also when a worker process is killed in the middle of the render; the driver's
memory stays within the stated bound while 64 passes of a 512² render come back."""

import os
import pathlib
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import caustica
from caustica import distributed

ray = pytest.importorskip("ray")

RAY = str(pathlib.Path(sys.executable).parent / "ray")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _ray_start(args, cwd, head=False):
    """`ray start` with `args` in `cwd`, tried twice: a head's start has failed once on the
    two-core machine where the same command just after succeeded (Ray's own start-up, before
    any Caustica code runs; a head that fails is stopped before the second try). A second
    failure is the fixture's error, with what `ray start` printed."""
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")
    cmd = [RAY, "start", *args, "--disable-usage-stats", "--object-store-memory=150000000"]
    for attempt in (1, 2):
        r = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=180)
        if r.returncode == 0:
            return
        if attempt == 2:
            raise RuntimeError(f"{' '.join(cmd)} failed twice (exit {r.returncode}):\n{r.stdout}\n{r.stderr}")
        if head:
            subprocess.run([RAY, "stop", "--force"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
        time.sleep(2)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    if not os.path.exists(RAY):
        pytest.skip("the ray command is not installed beside this Python")
    if ray.is_initialized():
        ray.shutdown()
    dirs = {n: tmp_path_factory.mktemp(n) for n in ("head", "worker1", "worker2")}
    port = _free_port()
    address = f"127.0.0.1:{port}"
    try:
        # the head runs no tasks: the two workers do
        _ray_start(["--head", f"--port={port}", "--num-cpus=0", "--node-ip-address=127.0.0.1",
                    "--include-dashboard=false"], dirs["head"], head=True)
        for n in ("worker1", "worker2"):
            _ray_start([f"--address={address}", "--num-cpus=1", "--node-ip-address=127.0.0.1"], dirs[n])
        ray.init(address=address, log_to_driver=False, configure_logging=False)
        t = time.time()
        while ray.cluster_resources().get("CPU", 0) < 2 and time.time() - t < 60:
            time.sleep(0.2)
        assert ray.cluster_resources().get("CPU", 0) == 2
        yield address
    finally:
        if ray.is_initialized():
            ray.shutdown()
        subprocess.run([RAY, "stop", "--force"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)


def _write_pfm(path, w, h, rgb):
    with open(path, "wb") as f:
        f.write(b"PF\n%d %d\n-1.0\n" % (w, h))
        f.write(np.ascontiguousarray(rgb[::-1], dtype="<f4").tobytes())


def _textured_scene(folder: pathlib.Path) -> pathlib.Path:
    """A textured OBJ floor and a sphere under a sky, in `folder`."""
    (folder / "meshes").mkdir(parents=True)
    (folder / "textures").mkdir()
    (folder / "meshes" / "floor.obj").write_text(
        "v -2 0 -2\nv 2 0 -2\nv 2 0 2\nv -2 0 2\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 4/4 3/3\nf 1/1 3/3 2/2\n")
    u = np.linspace(0, 1, 8, dtype=np.float32)
    checker = np.stack([*np.meshgrid(u, u[::-1]), np.full((8, 8), 0.3, np.float32)], axis=-1)
    _write_pfm(folder / "textures" / "ramp.pfm", 8, 8, checker)
    scene = folder / "scene.xml"
    scene.write_text("""<scene version="3.0.0">
      <integrator type="path"><integer name="max_depth" value="4"/></integrator>
      <sensor type="perspective"><float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 2, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="16"/></sampler>
        <film type="hdrfilm"><integer name="width" value="96"/><integer name="height" value="96"/></film></sensor>
      <emitter type="constant"><rgb name="radiance" value="0.8, 0.9, 1.0"/></emitter>
      <shape type="obj"><string name="filename" value="meshes/floor.obj"/>
        <bsdf type="diffuse"><texture type="bitmap" name="reflectance">
          <string name="filename" value="textures/ramp.pfm"/><string name="filter_type" value="nearest"/></texture></bsdf></shape>
      <shape type="sphere"><point name="center" x="0" y="0.6" z="0"/><float name="radius" value="0.6"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.3, 0.2"/></bsdf></shape>
    </scene>""")
    return scene


def _render_processes():
    """Pids of worker processes running a rendering task now (Ray titles them by the task)."""
    pids = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/cmdline", "rb") as f:
                    if f.read().startswith(b"ray::_render_task"):
                        pids.append(int(d))
            except OSError:
                pass
    return pids


def test_shipped_scene_renders_on_the_cluster_as_on_one_machine(cluster, tmp_path):
    path = _textured_scene(tmp_path / "scene")
    spp, seed = 128, 7
    expected = caustica.Scene(path).render(spp=spp, seed=seed)
    assert expected.image.mean() > 0.05
    shipped = distributed.ship(path)
    assert {pathlib.Path(f).name for f in shipped.files} == {"scene.xml", "floor.obj", "ramp.pfm"}
    # no node can read the scene now: only the shipped copies exist
    shutil.rmtree(tmp_path / "scene")
    assert not path.exists()
    out = distributed.render(shipped, spp=spp, seed=seed, tasks=6)
    np.testing.assert_array_equal(out.image, expected.image)
    assert out.samples == spp and "6 tasks" in out.notes[-1] and "3 files" in out.notes[-1]

    # again, killing a worker process in the middle: its task is run again
    killed = []

    def kill_one():
        t = time.time()
        while not killed and time.time() - t < 60:
            pids = _render_processes()
            if pids:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])
            time.sleep(0.002)

    killer = threading.Thread(target=kill_one)
    killer.start()
    out = distributed.render(shipped, spp=spp, seed=seed, tasks=10)
    killer.join()
    assert killed, "no rendering task was seen running"
    np.testing.assert_array_equal(out.image, expected.image)


def _private_memory() -> int:
    """The driver's own memory: its anonymous pages (the object store's shared pages that Ray
    maps into every process are not the driver's)."""
    with open("/proc/self/smaps_rollup") as f:
        for line in f:
            if line.startswith("Anonymous:"):
                return int(line.split()[1]) * 1024
    raise AssertionError("no Anonymous line in smaps_rollup")


SKY = """<scene version="3.0.0">
  <integrator type="photonmapper"><integer name="spp_per_pass" value="1"/>
    <integer name="photons_per_pass" value="1000"/><integer name="caustic_photons_per_pass" value="1000"/>
    <integer name="gather_rays" value="1"/></integrator>
  <sensor type="perspective"><float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
    <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
    <film type="hdrfilm"><integer name="width" value="512"/><integer name="height" value="512"/>
      <rfilter type="box"/></film></sensor>
  <emitter type="constant"><rgb name="radiance" value="0.5, 0.7, 1.0"/></emitter>
  <shape type="sphere"><float name="radius" value="0.3"/><bsdf type="diffuse"/></shape>
</scene>"""


def test_driver_memory_stays_within_the_stated_bound(cluster):
    # 64 passes of 512², each batch about 4 MiB: all of them would be 270 MB
    w = h = 512
    batch = (w + 8) * (h + 8) * 4 * 4
    film = w * h * 4 * 8
    window = 2
    base, peak = _private_memory(), [0]
    running = [True]

    def sample():
        while running[0]:
            peak[0] = max(peak[0], _private_memory())
            time.sleep(0.005)

    sampler = threading.Thread(target=sample)
    sampler.start()
    try:
        out = distributed.render(SKY, spp=64, seed=1, tasks=64, window=window)
    finally:
        running[0] = False
        sampler.join()
    assert out.passes == 64 and out.samples == 64
    note = out.notes[-1]
    held = int(note.split("held at most ")[1].split(" ")[0])
    # the stated bound: the film and `window - 1` early batches (the oldest outstanding task's
    # batch is merged on arrival)
    assert held <= (window - 1) * batch, note
    grown = peak[0] - base
    # and the driver's own memory: the film, the window's batches (as bytes from Ray, then
    # parsed), and the output's arrays (about 6 MB here), not the 64 batches
    assert grown < film + 2 * window * batch + 8 * 2**20, f"the driver grew by {grown} bytes"

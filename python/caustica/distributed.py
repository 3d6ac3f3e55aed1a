"""Rendering across machines on Ray (https://www.ray.io/).

A render of ``spp`` samples per pixel is a fixed list of passes (:meth:`caustica.Scene.pass_plan`);
each pass depends only on the render's seed and its index. :func:`render` renders ranges of
passes as Ray tasks on whichever workers Ray picks and merges the returned batches in pass order
as they arrive, so the image is bit for bit the one a single machine renders with the same
``spp`` and seed, however many workers took part and whichever of them failed::

    import ray, caustica.distributed as cd
    ray.init(address="auto")          # or ray.init() for a local instance
    out = cd.render("scenes/scene.xml", spp=4096, seed=1, integrator="photonmapper")
    out.image                         # float32 (H, W, 3)

**Scenes are shipped, not assumed.** :func:`ship` reads the scene file and every file it names
(includes, meshes, textures, volumes, environment maps, spectra: :func:`scene_files`) once, on
the driver, and puts them in Ray's object store; each worker process unpacks them into a
temporary folder of its own (under their original absolute paths, so relative and absolute
names resolve as on the driver) and loads the scene once for all the tasks it runs. Workers need
the ``caustica`` package and nothing else; the driver never loads the scene: a worker plans the
passes and makes what all of them share, once (the progressive photon mapper's starting radii
from its pilot photons; the one-shot photon mapper's maps and precomputed irradiance).

**Driver memory** is the film plus the batches that arrived ahead of the next pass to merge. At
most ``window`` tasks (default: as many as the cluster's CPUs hold) are outstanding at once,
running or done but held because an earlier one is not, so at most ``window − 1`` batches are
held early: the bound is ``film + (window − 1) × batch``, where the film takes
``W × H × (3·layers + 1) × 8`` bytes and a batch about ``passes × (W + 8) × (H + 8) ×
(3·layers + 1) × 4`` bytes (``Render.notes`` reports the peak held).

**Lost workers.** A task whose worker process or node dies is run again (Ray's task retries,
``retries`` times); since passes depend only on the seed and their index, the image is still
the one-machine image, bit for bit.

``path``, ``volpath``, ``moment`` and ``photonmapper`` can be split; ``sppm`` and ``ptracer``
cannot (ValueError).
"""

from __future__ import annotations

import hashlib
import os
import pathlib
import tempfile
import time
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

from . import PathOrXml, Render, Scalar, Scene, _caustica, _is_xml, _text

__all__ = ["ShippedScene", "render", "scene_files", "ship", "split"]


def split(plan: Sequence[int], parts: int) -> List[Tuple[int, int]]:
    """Splits the passes of ``plan`` (samples per pass) into at most ``parts`` contiguous
    ranges ``(start, stop)`` of about equal samples, in order."""
    import bisect
    import itertools

    n = len(plan)
    parts = max(1, min(int(parts), n))
    cum = [0] + list(itertools.accumulate(plan))
    bounds = [0]
    for k in range(1, parts):
        # the first pass boundary at or past k/parts of the samples, leaving at least one pass
        # for each range still to come
        i = bisect.bisect_left(cum, k * cum[-1] / parts)
        bounds.append(max(bounds[-1] + 1, min(i, n - (parts - k))))
    bounds.append(n)
    return list(zip(bounds[:-1], bounds[1:]))


def _defines(defines: Optional[Mapping[str, Scalar]]) -> List[Tuple[str, str]]:
    return [(str(k), _text(v)) for k, v in (defines or {}).items()]


def scene_files(
    scene: PathOrXml,
    *,
    defines: Optional[Mapping[str, Scalar]] = None,
    base_dir: Union[str, "os.PathLike[str]", None] = None,
) -> List[str]:
    """Every file loading ``scene`` (a path, or XML text whose relative names resolve against
    ``base_dir``) reads, as absolute paths: the scene file and its includes, then the files its
    objects and spectra name. Parses the XML only."""
    path, xml = _where(scene, base_dir)
    return [os.fspath(p) for p in _caustica.scene_files(path, xml, _defines(defines))]


def _where(scene: PathOrXml, base_dir: Union[str, "os.PathLike[str]", None]) -> Tuple[str, Optional[str]]:
    if _is_xml(scene):
        base = os.fspath(base_dir) if base_dir is not None else os.getcwd()
        return os.path.join(os.path.abspath(base), "scene.xml"), str(scene)
    return os.path.abspath(os.fspath(scene)), None


@dataclass(frozen=True)
class ShippedScene:
    """A scene packed into Ray's object store by :func:`ship`: what workers load it from."""

    #: The object store reference of the pack (the scene's path or text and its files' bytes).
    ref: Any
    #: The scene's absolute path on the driver (for XML text: ``base_dir/scene.xml``).
    path: str
    #: Absolute paths of the files shipped.
    files: Tuple[str, ...]
    #: Bytes shipped.
    size: int
    #: A hash of the contents, naming the pack in the workers' caches.
    digest: str
    #: The ``$name`` values the files were listed with (they can choose files).
    defines: Tuple[Tuple[str, str], ...] = ()


def ship(
    scene: Union[PathOrXml, ShippedScene],
    *,
    defines: Optional[Mapping[str, Scalar]] = None,
    base_dir: Union[str, "os.PathLike[str]", None] = None,
) -> ShippedScene:
    """Reads ``scene`` (a path or XML text) and every file it names, and puts them in Ray's
    object store once (``ray.init()`` is called for a local instance if none is connected).
    The files may change or vanish afterwards: workers load the shipped copies."""
    import ray

    if isinstance(scene, ShippedScene):
        if defines is not None and tuple(_defines(defines)) != scene.defines:
            raise ValueError(
                "the scene was shipped with other defines (they can choose the files it reads): "
                "ship it again with these"
            )
        return scene
    if not ray.is_initialized():
        ray.init()
    path, xml = _where(scene, base_dir)
    files = [os.fspath(p) for p in _caustica.scene_files(path, xml, _defines(defines))]
    contents: Dict[str, bytes] = {}
    digest = hashlib.sha256(path.encode())
    if xml is not None:
        digest.update(xml.encode())
    for f in files:
        with open(f, "rb") as fh:
            contents[f] = fh.read()
        digest.update(f.encode())
        digest.update(hashlib.sha256(contents[f]).digest())
    pack = {"path": path, "xml": xml, "files": contents}
    size = sum(len(b) for b in contents.values()) + len(xml or "")
    return ShippedScene(ray.put(pack), path, tuple(files), size, digest.hexdigest(), tuple(_defines(defines)))


def _under_root(root: str, p: str) -> str:
    """The absolute path ``p`` inside the folder ``root`` (as the library's ``under_root``)."""
    parts = pathlib.PurePath(p).parts
    return os.path.join(root, *parts[1:]) if pathlib.PurePath(p).is_absolute() else os.path.join(root, p)


# Per worker process: scenes unpacked and loaded, by pack and load options (a worker runs many
# tasks of one render; it loads the scene for the first). Bounded: the latest few.
_LOADED: Dict[Tuple[str, str], Tuple[Scene, str]] = {}
_LOADED_MAX = 2


def _remove_unpacked() -> None:
    import shutil

    for _, root in _LOADED.values():
        shutil.rmtree(root, ignore_errors=True)
    _LOADED.clear()


import atexit  # noqa: E402 - beside the cache it empties

atexit.register(_remove_unpacked)


def _worker_scene(pack: Dict[str, Any], digest: str, kwargs: Dict[str, Any]) -> Scene:
    key = (digest, repr(sorted(kwargs.items())))
    if key in _LOADED:
        return _LOADED[key][0]
    import shutil

    # kept while the scene is in the cache: removed when it leaves it or the process exits
    root = tempfile.mkdtemp(prefix="caustica-scene-")
    try:
        for f, data in pack["files"].items():
            to = _under_root(root, f)
            os.makedirs(os.path.dirname(to), exist_ok=True)
            with open(to, "wb") as fh:
                fh.write(data)
        path = _under_root(root, pack["path"])
        if pack["xml"] is not None:
            scene = Scene(pack["xml"], base_dir=os.path.dirname(path), file_root=root, **kwargs)
        else:
            scene = Scene(pathlib.Path(path), file_root=root, **kwargs)
    except BaseException:
        # a pack that cannot be unpacked or loaded is not cached: nothing else would remove it
        shutil.rmtree(root, ignore_errors=True)
        raise
    while len(_LOADED) >= _LOADED_MAX:
        _, old_root = _LOADED.pop(next(iter(_LOADED)))
        shutil.rmtree(old_root, ignore_errors=True)
    _LOADED[key] = (scene, root)
    return scene


def _plan_task(pack: Dict[str, Any], digest: str, kwargs: Dict[str, Any], spp: Optional[int],
               seed: Optional[int], threads: int) -> Dict[str, Any]:
    """The body of the preparing task: the render's passes, film and shared preparation."""
    scene = _worker_scene(pack, digest, kwargs)
    spp = int(spp if spp is not None else scene.spp)
    seed = int(seed if seed is not None else scene.seed)
    return {
        "spp": spp,
        "seed": seed,
        "plan": scene.pass_plan(spp),
        "resolution": scene.resolution,
        "layers": scene.layers,
        "prepared": scene.prepare_passes(spp=spp, seed=seed, threads=threads),
    }


def _render_task(pack: Dict[str, Any], digest: str, kwargs: Dict[str, Any], start: int, stop: int,
                 spp: int, seed: int, threads: int, prepared: bytes) -> bytes:
    """The body of one rendering task: passes start..stop."""
    scene = _worker_scene(pack, digest, kwargs)
    return scene.render_passes(start, stop, spp=spp, seed=seed, threads=threads, prepared=prepared)


def render(
    scene: Union[PathOrXml, ShippedScene],
    *,
    spp: Optional[int] = None,
    seed: Optional[int] = None,
    integrator: Optional[str] = None,
    params: Optional[Mapping[str, Scalar]] = None,
    defines: Optional[Mapping[str, Scalar]] = None,
    res: Union[int, Tuple[int, int], None] = None,
    rfilter: Optional[str] = None,
    base_dir: Union[str, "os.PathLike[str]", None] = None,
    tasks: Optional[int] = None,
    threads_per_task: int = 1,
    window: Optional[int] = None,
    retries: int = 3,
) -> Render:
    """Renders ``scene`` (a path, XML text, or a :func:`ship`\\ ped scene) on the connected Ray
    cluster (``ray.init()`` is called for a local instance if none is connected) in ``tasks``
    Ray tasks (default: four per slot of ``threads_per_task`` CPUs, at most one per pass), each
    on ``threads_per_task`` cores, at most ``window`` at once (default: the slots), each retried
    up to ``retries`` times if its worker dies. Returns the merged :class:`caustica.Render`,
    whose image equals ``Scene(...).render(spp=spp, seed=seed).image`` bit for bit.
    ``seconds`` is the wall-clock time of the whole render; ``notes`` says how the passes were
    split and the most bytes of early batches the driver held."""
    import ray

    shipped = ship(scene, defines=defines, base_dir=base_dir)
    kwargs = {
        "defines": dict(shipped.defines),
        "res": res,
        "rfilter": rfilter,
        "integrator": integrator,
        "params": dict(params or {}),
    }
    threads = max(1, int(threads_per_task))
    t0 = time.perf_counter()
    options = {"num_cpus": threads, "max_retries": int(retries), "retry_exceptions": False}
    plan_task = ray.remote(**options)(_plan_task)
    render_task = ray.remote(**options)(_render_task)
    # ValueError (an integrator whose passes cannot be split) comes back from the worker
    try:
        info = ray.get(plan_task.remote(shipped.ref, shipped.digest, kwargs, spp, seed, threads))
    except ray.exceptions.RayTaskError as e:
        cause = e.as_instanceof_cause()
        if isinstance(cause, ValueError) or isinstance(cause, _caustica.SceneError):
            raise cause from None
        raise
    plan: List[int] = info["plan"]
    slots = max(1, int(ray.cluster_resources().get("CPU", 1)) // threads)
    if tasks is None:
        tasks = 4 * slots
    window = max(1, int(window if window is not None else slots))
    ranges = split(plan, tasks)
    (w, h), layers = info["resolution"], info["layers"]
    merger = _caustica.NativeMerger(w, h, layers)
    prepared = ray.put(info["prepared"])
    todo = list(ranges)
    running: List[Any] = []
    # tasks launched whose passes are not all merged yet, running or held: at most `window`, so
    # that while the oldest is slow the others' batches do not pile up on the driver
    unmerged: List[int] = []
    while todo or running:
        while todo and len(unmerged) < window:
            a, b = todo.pop(0)
            unmerged.append(b)
            running.append(render_task.remote(shipped.ref, shipped.digest, kwargs, a, b, info["spp"],
                                              info["seed"], threads, prepared))
        done, running = ray.wait(running, num_returns=1)
        for ref in done:
            merger.add(ray.get(ref))
            del ref
        while unmerged and unmerged[0] <= merger.merged():
            unmerged.pop(0)
    peak, film_bytes = merger.peak_held_bytes(), merger.film_bytes()
    out = Render._from_dict(merger.finish())
    out.seconds = time.perf_counter() - t0
    out.notes.append(
        f"ray: {len(plan)} passes in {len(ranges)} tasks {ranges}, at most {window} at once; "
        f"scene shipped once ({len(shipped.files)} files, {shipped.size} bytes); "
        f"driver held at most {peak} bytes of early batches beside the {film_bytes}-byte film"
    )
    return out

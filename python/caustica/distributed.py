"""Rendering across machines on Ray (https://www.ray.io/).

A render of ``spp`` samples per pixel is a fixed list of passes (:meth:`caustica.Scene.pass_plan`);
each pass depends only on the render's seed and its index. :func:`render` splits the passes
into contiguous ranges, renders each range as a Ray task (:meth:`caustica.Scene.render_passes`,
on ``threads_per_task`` cores of whichever worker Ray picks), and merges the returned batches
in pass order (:meth:`caustica.Scene.merge_passes`), so the image is bit for bit the one a
single machine renders with the same ``spp`` and seed, however many workers took part::

    import ray, caustica.distributed as cd
    ray.init(address="auto")          # or ray.init() for a local instance
    out = cd.render("/shared/scenes/scene.xml", spp=4096, seed=1, integrator="photonmapper")
    out.image                         # float32 (H, W, 3)

Every worker loads the scene itself: a scene given as a path must be readable at that path on
every node (a shared file system), or give XML text that references no other files.
``path``, ``volpath``, ``moment`` and ``photonmapper`` can be split; ``sppm`` and ``ptracer``
cannot (ValueError).
"""

from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

from . import PathOrXml, Render, Scalar, Scene

__all__ = ["render", "split"]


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


def _scene_kwargs(
    defines: Optional[Mapping[str, Scalar]],
    res: Union[int, Tuple[int, int], None],
    rfilter: Optional[str],
    integrator: Optional[str],
    params: Optional[Mapping[str, Scalar]],
) -> Dict[str, Any]:
    return {
        "defines": dict(defines or {}),
        "res": res,
        "rfilter": rfilter,
        "integrator": integrator,
        "params": dict(params or {}),
    }


def _render_range(
    source: PathOrXml, kwargs: Dict[str, Any], start: int, stop: int, spp: int, seed: int, threads: int
) -> bytes:
    """The body of one Ray task: load the scene, render passes start..stop."""
    scene = Scene(source, **kwargs)
    return scene.render_passes(start, stop, spp=spp, seed=seed, threads=threads)


def render(
    scene: PathOrXml,
    *,
    spp: Optional[int] = None,
    seed: Optional[int] = None,
    integrator: Optional[str] = None,
    params: Optional[Mapping[str, Scalar]] = None,
    defines: Optional[Mapping[str, Scalar]] = None,
    res: Union[int, Tuple[int, int], None] = None,
    rfilter: Optional[str] = None,
    tasks: Optional[int] = None,
    threads_per_task: int = 1,
) -> Render:
    """Renders ``scene`` (a path or XML text) on the connected Ray cluster (``ray.init()`` is
    called for a local instance if none is connected) in ``tasks`` Ray tasks (default: one per
    ``threads_per_task`` of the cluster's CPUs, at most one per pass), each on
    ``threads_per_task`` cores, and returns the merged :class:`caustica.Render`. Its image
    equals ``Scene(...).render(spp=spp, seed=seed).image`` bit for bit. ``seconds`` is the
    wall-clock time of the whole render; ``notes`` says how the passes were split."""
    import time

    import ray

    if not ray.is_initialized():
        ray.init()
    kwargs = _scene_kwargs(defines, res, rfilter, integrator, params)
    local = Scene(scene, **kwargs)
    spp = int(spp if spp is not None else local.spp)
    seed = int(seed if seed is not None else local.seed)
    plan = local.pass_plan(spp)
    threads = max(1, int(threads_per_task))
    if tasks is None:
        cpus = int(ray.cluster_resources().get("CPU", 1))
        tasks = max(1, cpus // threads)
    ranges = split(plan, tasks)
    t0 = time.perf_counter()
    task = ray.remote(num_cpus=threads)(_render_range)
    # the scene travels once through the object store, not once per task
    source = ray.put(scene if isinstance(scene, str) else str(scene))
    refs = [task.remote(source, kwargs, a, b, spp, seed, threads) for a, b in ranges]
    batches = ray.get(refs)
    out = local.merge_passes(batches)
    out.seconds = time.perf_counter() - t0
    out.notes.append(f"ray: {len(plan)} passes in {len(ranges)} tasks {ranges}")
    return out

"""Caustica, a photon-mapping renderer for Mitsuba XML scenes, from Python.

One call renders a scene to a float32 numpy array of shape (H, W, 3), linear RGB::

    import caustica
    img = caustica.render("scene.xml", spp=64, integrator="photonmapper",
                          params={"photons_per_pass": 200_000}, defines={"res": 256}, seed=1)

The object API keeps a loaded scene, changes its integrator and parameters, and renders it
with a budget in samples or seconds, a progress callback that sees the image so far, and AOVs::

    scene = caustica.Scene("scene.xml", defines={"res": 256})
    scene.set_integrator("photonmapper")
    scene.set_param("caustic_photons_per_pass", 500_000)
    out = scene.render(time=30, progress=lambda e: print(e["kind"], e.get("samples")))
    out.image, out.aovs, out.samples

The GIL is released while rendering (other Python threads run, and several scenes can render at
once); Ctrl-C stops a render cleanly and raises KeyboardInterrupt; a scene or parameter error
raises :class:`SceneError`, whose text is ``file:line:col: message``.

Rendering across machines on Ray is in :mod:`caustica.distributed`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _caustica
from ._caustica import SceneError

__all__ = ["BUILTIN_SCENE", "Render", "Scene", "SceneError", "render", "__version__"]

__version__: str = _caustica.__version__

#: The built-in scene's XML (Bitterli's Cornell box with a glass and a mirror sphere; `$res`,
#: `$spp`, `$integrator` and `$max_depth` defaults), which ``caustica`` renders without arguments.
BUILTIN_SCENE: str = _caustica.builtin_scene()

#: What a progress callback receives: a dict. ``kind`` is ``"pass"`` after every finished pass
#: (with ``passes``, ``samples``, ``unit``, ``photons``, ``elapsed`` and ``image``, the image so
#: far as a float32 (H, W, 3) array) or ``"progress"`` every ``progress_interval`` seconds (with
#: ``stage``: ``photons``, ``kd-tree``, ``irradiance`` or ``render``, ``done``, ``total`` (0 when
#: unknown), ``eta`` in seconds or None, and ``elapsed``). Returning False stops the render; an
#: exception raised in the callback stops it and is raised by ``render``.
ProgressCallback = Callable[[Dict[str, Any]], Optional[bool]]

Scalar = Union[str, int, float, bool]
PathOrXml = Union[str, "os.PathLike[str]"]


def _text(v: Scalar) -> str:
    """A parameter value as the XML would spell it."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, str)):
        return str(v)
    raise TypeError(f"parameter values are str, int, float or bool, not {type(v).__name__}")


def _is_xml(source: PathOrXml) -> bool:
    if isinstance(source, os.PathLike):
        return False
    if not isinstance(source, str):
        raise TypeError(f"scene must be a path or XML text, not {type(source).__name__}")
    return source.lstrip().startswith("<")


@dataclass
class Render:
    """A finished (or interrupted) render."""

    #: Linear RGB, float32, shape (H, W, 3), top row first.
    image: np.ndarray
    #: AOV layers by name (``direct``, ``caustic``, ``indirect``, ``photons``), each (H, W, 3).
    aovs: Dict[str, np.ndarray] = field(default_factory=dict)
    #: Samples per pixel (or iterations, or light paths per pixel: see ``unit``) the image holds.
    samples: int = 0
    #: What ``samples`` counts: ``"spp"``, ``"iterations"`` or ``"light paths per pixel"``.
    unit: str = "spp"
    #: Passes merged.
    passes: int = 0
    #: Photons traced.
    photons: int = 0
    #: Rays traced.
    rays: int = 0
    #: Wall-clock seconds.
    seconds: float = 0.0
    #: True when the render stopped before its budget (a callback returned False).
    interrupted: bool = False
    #: Samples that were NaN or infinite and were replaced by black.
    nonfinite: int = 0
    #: Paths cut at the safety limit of 65 536 events (degenerate geometry only; ``notes``
    #: says so when it is not 0).
    cut_paths: int = 0
    #: What the integrator built (photon maps and their sizes).
    notes: List[str] = field(default_factory=list)

    @classmethod
    def _from_dict(cls, d: Dict[str, Any]) -> "Render":
        return cls(**d)


class Scene:
    """A loaded scene, its sensor and the integrator to render it with.

    ``source`` is a path to a Mitsuba XML file, or XML text (anything starting with ``<``);
    relative file names in XML text resolve against ``base_dir`` (default: the current folder).
    ``defines`` sets ``$name`` parameters (Mitsuba's ``<default>``, the CLI's ``-D``);
    ``res`` overrides the film size (an int keeps the aspect ratio, or ``(w, h)``); ``rfilter``
    overrides the pixel filter (``box``, ``tent``, ``gaussian``); ``lenient`` turns unsupported
    plugins and parameters into warnings. ``integrator`` replaces the scene's integrator plugin
    and ``params`` sets its parameters before it is built, as the command line's
    ``--integrator`` and ``--param`` do (so a scene whose own integrator Caustica lacks loads
    with one it has); later changes go through :meth:`set_integrator` and :meth:`set_params`.

    Raises :class:`SceneError` (``file:line:col: message``) for a bad scene; a file that
    cannot be read raises :class:`SceneError` too.
    """

    def __init__(
        self,
        source: PathOrXml,
        *,
        defines: Optional[Mapping[str, Scalar]] = None,
        res: Union[int, Tuple[int, int], None] = None,
        rfilter: Optional[str] = None,
        lenient: bool = False,
        integrator: Optional[str] = None,
        params: Optional[Mapping[str, Scalar]] = None,
        base_dir: Union[str, "os.PathLike[str]", None] = None,
    ) -> None:
        defs = [(str(k), _text(v)) for k, v in (defines or {}).items()]
        resolution: Optional[Tuple[int, Optional[int]]]
        if res is None:
            resolution = None
        elif isinstance(res, int):
            resolution = (res, None)
        else:
            w, h = res
            resolution = (int(w), int(h))
        # the integrator and its parameters are set before it is built, as the CLI's
        # --integrator and --param are: a scene whose own integrator Caustica lacks loads
        prms = [(str(k), _text(v)) for k, v in (params or {}).items()]
        if _is_xml(source):
            where = os.path.join(os.fspath(base_dir) if base_dir is not None else os.getcwd(), "scene.xml")
            self._native = _caustica.NativeScene(where, source, defs, resolution, rfilter, lenient, integrator, prms)
        else:
            self._native = _caustica.NativeScene(
                os.fspath(source), None, defs, resolution, rfilter, lenient, integrator, prms
            )

    @classmethod
    def load(cls, path: Union[str, "os.PathLike[str]"], **kwargs: Any) -> "Scene":
        """Loads a scene file (keyword arguments as for :class:`Scene`)."""
        import pathlib

        # a Path is never taken for XML text, whatever its name
        return cls(pathlib.Path(os.fspath(path)), **kwargs)

    @classmethod
    def from_string(cls, xml: str, **kwargs: Any) -> "Scene":
        """Loads scene XML text (keyword arguments as for :class:`Scene`)."""
        if not xml.lstrip().startswith("<"):
            raise ValueError("scene XML text must start with '<'")
        return cls(xml, **kwargs)

    @property
    def resolution(self) -> Tuple[int, int]:
        """(width, height) in pixels."""
        return self._native.resolution()

    @property
    def spp(self) -> int:
        """The scene's sample count (the default budget)."""
        return self._native.sampling()[0]

    @property
    def seed(self) -> int:
        """The scene's sampler seed (the default seed)."""
        return self._native.sampling()[1]

    @property
    def integrator(self) -> str:
        """The integrator's plugin name (``path``, ``photonmapper``, ``sppm``, ...)."""
        return self._native.integrator()

    @property
    def layers(self) -> List[str]:
        """Output layers: ``"rgb"`` and then the AOVs asked for."""
        return self._native.layer_names()

    @property
    def warnings(self) -> List[str]:
        """What loading and building the integrator had to say."""
        return self._native.warnings()

    def set_integrator(self, name: str) -> None:
        """Replaces the integrator's plugin, keeping the parameters the new one takes."""
        self._native.set_integrator(name)

    def set_param(self, name: str, value: Scalar) -> None:
        """Sets an integrator parameter by name (checked as in a scene file; a bad name or
        value raises :class:`SceneError`)."""
        self._native.set_param(name, _text(value))

    def set_params(self, params: Mapping[str, Scalar]) -> None:
        """Sets several integrator parameters (see :meth:`set_param`)."""
        for k, v in params.items():
            self.set_param(str(k), v)

    def set_aovs(self, names: Sequence[str]) -> None:
        """Asks for AOV layers (``direct``, ``caustic``, ``indirect``, ``photons``: the photon
        mapper's); raises ValueError for an unknown name or another integrator."""
        self._native.set_aovs([str(n) for n in names])

    def render(
        self,
        *,
        spp: Optional[int] = None,
        time: Optional[float] = None,
        seed: Optional[int] = None,
        threads: Optional[int] = None,
        progress: Optional[ProgressCallback] = None,
        progress_interval: float = 0.5,
    ) -> Render:
        """Renders within ``spp`` samples per pixel and/or ``time`` seconds (whichever ends
        first; neither: the scene's sample count), with ``seed`` (default: the scene's) on
        ``threads`` workers (default: every core). The GIL is released meanwhile; Ctrl-C stops
        the workers and raises KeyboardInterrupt. See :data:`ProgressCallback`."""
        d = self._native.render(spp, time, seed, threads, progress, progress_interval)
        return Render._from_dict(d)

    def pass_plan(self, spp: Optional[int] = None) -> List[int]:
        """Samples per pixel of each pass of a render of ``spp``: the units that
        :meth:`render_passes` renders apart. ValueError for integrators whose passes depend on
        each other (``sppm``, ``ptracer``)."""
        return self._native.pass_plan(spp)

    def render_passes(
        self,
        start: int,
        stop: int,
        *,
        spp: Optional[int] = None,
        seed: Optional[int] = None,
        threads: Optional[int] = None,
        progress: Optional[ProgressCallback] = None,
    ) -> bytes:
        """Renders passes ``start..stop`` of a render of ``spp`` with ``seed`` and returns them
        as bytes for :meth:`merge_passes` (on this or any other machine with the same scene)."""
        return self._native.render_passes(start, stop, spp, seed, threads, progress)

    def merge_passes(self, batches: Sequence[bytes]) -> Render:
        """Merges batches holding every pass of one render, in pass order: the image equals a
        one-machine :meth:`render` with the same ``spp`` and ``seed`` bit for bit."""
        return Render._from_dict(self._native.merge_passes([bytes(b) for b in batches]))


def render(
    scene: PathOrXml,
    *,
    spp: Optional[int] = None,
    time: Optional[float] = None,
    integrator: Optional[str] = None,
    params: Optional[Mapping[str, Scalar]] = None,
    defines: Optional[Mapping[str, Scalar]] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
) -> np.ndarray:
    """Renders ``scene`` (a path or XML text) and returns the image as a float32 numpy array of
    shape (H, W, 3), linear RGB. ``params`` are integrator parameters by name, ``defines`` the
    scene's ``$name`` values; the budget is ``spp`` samples per pixel and/or ``time`` seconds
    (neither: the scene's sample count). Raises :class:`SceneError` for a bad scene or
    parameter, KeyboardInterrupt on Ctrl-C."""
    s = Scene(scene, defines=defines, integrator=integrator, params=params)
    return s.render(spp=spp, time=time, seed=seed, threads=threads).image

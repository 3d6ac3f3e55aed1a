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
once); Ctrl-C stops a render cleanly and raises :class:`RenderInterrupted` (a KeyboardInterrupt)
whose ``render`` is the image so far; a scene or parameter error raises :class:`SceneError`,
whose text is ``file:line:col: message``.

A long render survives being killed: with ``checkpoint=SECONDS, state=PATH`` its state is
written to ``PATH`` at most that often, and ``render(resume=PATH)`` continues it (with the same
budget and seed, to the uninterrupted render's image, bit for bit)::

    out = scene.render(spp=4096, checkpoint=60, state="render.state")   # killed at hour three
    out = scene.render(spp=4096, checkpoint=60, state="render.state", resume="render.state")

In Jupyter a :class:`Render` shows itself as its tone-mapped image, and renders show a progress
bar when ``tqdm`` is installed (``bar=False`` turns it off, ``bar=True`` asks for it anywhere).

Rendering across machines on Ray is in :mod:`caustica.distributed`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _caustica
from ._caustica import SceneError

__all__ = ["BUILTIN_SCENE", "Render", "RenderInterrupted", "Scene", "SceneError", "denoise", "render", "__version__"]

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
    #: AOV layers by name (``albedo``, ``normal``, ``direct``, ``caustic``, ``indirect``,
    #: ``photons``), each (H, W, 3).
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

    def to_png(self) -> bytes:
        """The image as PNG bytes: clamped to [0, 1] and sRGB-encoded (no other tone mapping,
        as the command line's PNG output)."""
        return _caustica.encode_png(np.ascontiguousarray(self.image, dtype=np.float32))

    def _repr_png_(self) -> bytes:
        """Jupyter shows a render as its image."""
        return self.to_png()


class RenderInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a render; ``render`` holds what it had finished (a :class:`Render` with
    ``interrupted`` set and the samples its image holds)."""

    def __init__(self, render: "Render") -> None:
        super().__init__(f"render interrupted after {render.samples} {render.unit}")
        self.render = render


def _in_notebook() -> bool:
    import sys

    return "ipykernel" in sys.modules


def _with_bar(progress: Optional["ProgressCallback"], bar: Optional[bool]):
    """The progress callback with a tqdm bar on top (``bar`` None: in notebooks when tqdm is
    installed), and the bar (or None)."""
    if bar is False or (bar is None and not _in_notebook()):
        return progress, None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        if bar:
            raise ImportError("bar=True needs the tqdm package (pip install tqdm)") from None
        return progress, None
    t = tqdm(total=0, unit="", desc="render", leave=True)

    def callback(e: Dict[str, Any]) -> Optional[bool]:
        if e["kind"] == "progress":
            t.set_description(e["stage"])
            if e["total"] and t.total != e["total"]:
                t.reset(total=e["total"])
            t.n = e["done"]
            t.refresh()
        else:
            t.set_postfix_str(f"{e['samples']} {e['unit']}")
        return progress(e) if progress is not None else None

    return callback, t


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
    ``spectral=True`` loads the scene for spectral transport (the CLI's ``--spectral``: hero
    wavelengths, colours as smooth spectra, dispersive glass splitting light; every integrator
    but the photon mapper's one-shot mode), as a scene's own
    ``<boolean name="spectral" value="true"/>`` does.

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
        file_root: Union[str, "os.PathLike[str]", None] = None,
        spectral: bool = False,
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
        root = os.fspath(file_root) if file_root is not None else None
        if _is_xml(source):
            where = os.path.join(os.fspath(base_dir) if base_dir is not None else os.getcwd(), "scene.xml")
            self._native = _caustica.NativeScene(
                where, source, defs, resolution, rfilter, lenient, integrator, prms, root, spectral
            )
        else:
            self._native = _caustica.NativeScene(
                os.fspath(source), None, defs, resolution, rfilter, lenient, integrator, prms, root, spectral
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
        """Asks for AOV layers: the denoising guides ``albedo`` and ``normal`` (every
        integrator but ``moment``; see :func:`denoise`) and the photon mapper's ``direct``,
        ``caustic``, ``indirect`` and ``photons``. Raises ValueError for an unknown name or one
        the integrator lacks."""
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
        checkpoint: Optional[float] = None,
        state: Union[str, "os.PathLike[str]", None] = None,
        resume: Union[str, "os.PathLike[str]", bytes, None] = None,
        bar: Optional[bool] = None,
    ) -> Render:
        """Renders within ``spp`` samples per pixel and/or ``time`` seconds (whichever ends
        first; neither: the scene's sample count), with ``seed`` (default: the scene's) on
        ``threads`` workers (default: every core). The GIL is released meanwhile; Ctrl-C stops
        the workers and raises :class:`RenderInterrupted` carrying the image so far. See
        :data:`ProgressCallback`.

        ``checkpoint`` (seconds) with ``state`` (a path) writes the render's state there
        atomically at most that often; ``resume`` (a state file's path, or its bytes) continues
        the render it was taken from: same scene, integrator, parameters and seed (ValueError
        otherwise), the budget being the whole render's. ``bar`` shows a tqdm progress bar
        (default: in notebooks, when tqdm is installed)."""
        resumed: Optional[bytes] = None
        if isinstance(resume, (bytes, bytearray, memoryview)):
            resumed = bytes(resume)
        elif resume is not None:
            with open(os.fspath(resume), "rb") as f:
                resumed = f.read()
        where = os.fspath(state) if state is not None else None
        callback, shown = _with_bar(progress, bar)
        try:
            d = self._native.render(
                spp, time, seed, threads, callback, progress_interval, checkpoint, where, resumed
            )
        except KeyboardInterrupt as e:
            partial = getattr(e, "partial", None)
            if partial is None:
                raise
            raise RenderInterrupted(Render._from_dict(partial)) from None
        finally:
            if shown is not None:
                shown.close()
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
        prepared: Optional[bytes] = None,
    ) -> bytes:
        """Renders passes ``start..stop`` of a render of ``spp`` with ``seed`` and returns them
        as bytes for :meth:`merge_passes` (on this or any other machine with the same scene).
        ``prepared`` is :meth:`prepare_passes`' result, made once for all machines (else each
        call makes its own: the same passes either way)."""
        return self._native.render_passes(start, stop, spp, seed, threads, progress, 0.5, prepared)

    def prepare_passes(
        self, *, spp: Optional[int] = None, seed: Optional[int] = None, threads: Optional[int] = None
    ) -> bytes:
        """What every machine's passes of a split render of ``spp`` with ``seed`` share, made
        here once: the progressive photon mapper's starting radii from its pilot photons, the
        one-shot photon mapper's maps and precomputed irradiance; empty bytes for integrators
        that need nothing."""
        return self._native.prepare_passes(spp, seed, threads)

    def merge_passes(self, batches: Sequence[bytes]) -> Render:
        """Merges batches holding every pass of one render, in pass order: the image equals a
        one-machine :meth:`render` with the same ``spp`` and ``seed`` bit for bit."""
        return Render._from_dict(self._native.merge_passes([bytes(b) for b in batches]))


def denoise(render: Render, *, quality: str = "high") -> Render:
    """``render`` with its image denoised by Intel Open Image Denoise (the ``pyoidn`` package:
    ``pip install ./python[denoise]``), guided by its ``albedo`` and ``normal`` AOVs when it has
    them (ask for them with ``Scene.set_aovs(["albedo", "normal"])``; the normal is only used
    with the albedo, as OIDN requires). For previews: the result is no longer an unbiased
    estimate. The other fields are kept; ``notes`` says what was used."""
    try:
        import pyoidn
    except ImportError:
        raise ImportError(
            "caustica.denoise needs Intel Open Image Denoise's Python package: pip install pyoidn "
            "(or pip install ./python[denoise])"
        ) from None
    import dataclasses

    albedo = render.aovs.get("albedo")
    normal = render.aovs.get("normal") if albedo is not None else None
    color = np.ascontiguousarray(render.image, dtype=np.float32)
    args = [np.ascontiguousarray(a, dtype=np.float32) for a in (albedo, normal) if a is not None]
    out = pyoidn.denoise(color, *args, hdr=True, quality=quality)
    used = ["albedo", "normal"][: len(args)]
    note = f"denoised by Open Image Denoise ({quality}; guides: {', '.join(used) or 'none'})"
    return dataclasses.replace(render, image=np.asarray(out, dtype=np.float32), notes=[*render.notes, note])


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
    spectral: bool = False,
) -> np.ndarray:
    """Renders ``scene`` (a path or XML text) and returns the image as a float32 numpy array of
    shape (H, W, 3), linear RGB. ``params`` are integrator parameters by name, ``defines`` the
    scene's ``$name`` values; the budget is ``spp`` samples per pixel and/or ``time`` seconds
    (neither: the scene's sample count); ``spectral`` renders with spectral transport (as
    :class:`Scene`). Raises :class:`SceneError` for a bad scene or parameter,
    KeyboardInterrupt on Ctrl-C."""
    s = Scene(scene, defines=defines, integrator=integrator, params=params, spectral=spectral)
    return s.render(spp=spp, time=time, seed=seed, threads=threads).image

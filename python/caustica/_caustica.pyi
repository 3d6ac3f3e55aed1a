"""Type stubs of the native module ``caustica._caustica`` (use :mod:`caustica` instead)."""

from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

__version__: str

class SceneError(Exception):
    """A scene or parameter error: ``str(e)`` is ``file:line:col: message`` (and a hint)."""

    file: Optional[str]
    line: Optional[int]
    column: Optional[int]
    hint: Optional[str]
    kind: str
    message: str

class NativeScene:
    """A loaded scene with its sensor and integrator."""

    def __init__(
        self,
        path: str,
        xml: Optional[str] = None,
        defines: Sequence[Tuple[str, str]] = ...,
        resolution: Optional[Tuple[int, Optional[int]]] = None,
        rfilter: Optional[str] = None,
        lenient: bool = False,
        integrator: Optional[str] = None,
        params: Sequence[Tuple[str, str]] = ...,
        file_root: Optional[str] = None,
        spectral: bool = False,
    ) -> None: ...
    def resolution(self) -> Tuple[int, int]: ...
    def sampling(self) -> Tuple[int, int]: ...
    def integrator(self) -> str: ...
    def layer_names(self) -> List[str]: ...
    def warnings(self) -> List[str]: ...
    def set_integrator(self, name: str) -> None: ...
    def set_param(self, name: str, value: str) -> None: ...
    def set_aovs(self, names: List[str]) -> None: ...
    def render(
        self,
        spp: Optional[int] = None,
        time: Optional[float] = None,
        seed: Optional[int] = None,
        threads: Optional[int] = None,
        progress: Optional[Callable[[Dict[str, Any]], Optional[bool]]] = None,
        progress_interval: float = 0.5,
        checkpoint: Optional[float] = None,
        state: Optional[str] = None,
        resume: Optional[bytes] = None,
    ) -> Dict[str, Any]: ...
    def pass_plan(self, spp: Optional[int] = None) -> List[int]: ...
    def render_passes(
        self,
        start: int,
        stop: int,
        spp: Optional[int] = None,
        seed: Optional[int] = None,
        threads: Optional[int] = None,
        progress: Optional[Callable[[Dict[str, Any]], Optional[bool]]] = None,
        progress_interval: float = 0.5,
        prepared: Optional[bytes] = None,
    ) -> bytes: ...
    def prepare_passes(
        self, spp: Optional[int] = None, seed: Optional[int] = None, threads: Optional[int] = None
    ) -> bytes: ...
    def merge_passes(self, batches: List[bytes]) -> Dict[str, Any]: ...

class NativeMerger:
    """Merges a split render's batches as they arrive, in pass order."""

    def __init__(self, width: int, height: int, names: List[str]) -> None: ...
    def add(self, batch: bytes) -> None: ...
    def merged(self) -> int: ...
    def held_bytes(self) -> int: ...
    def peak_held_bytes(self) -> int: ...
    def film_bytes(self) -> int: ...
    def finish(self) -> Dict[str, Any]: ...

def builtin_scene() -> str: ...
def is_file(path: str) -> bool: ...
def scene_files(
    path: str, xml: Optional[str] = None, defines: Sequence[Tuple[str, str]] = ..., file_root: Optional[str] = None
) -> List[str]: ...
def encode_png(image: Any) -> bytes: ...

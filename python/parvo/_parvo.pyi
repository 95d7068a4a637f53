"""Type stubs of the native module `parvo._parvo` (crates/parvo-py/src/; lib.rs
lists its modules).

Use the `parvo` package's API; these functions take already normalised
arguments (dtypes, contiguous 1-D coordinate arrays, explicit wrap modes).
"""

from os import PathLike
from pathlib import Path
from typing import Any, Dict, List, NoReturn, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

_Path = Union[str, PathLike[str]]
_Texels = Union[
    npt.NDArray[np.uint8], npt.NDArray[np.uint16], npt.NDArray[np.float32], npt.NDArray[np.float64]
]

__all__ = [
    "BatchJobs", "InputCache", "BandWriter", "render_batch_task", "Manifest", "finished_outputs",
    "sha256_file", "MANIFEST", "compare_images", "to_srgb8", "parse_toml", "scene_from_doc", "to_toml_text", "png_bytes",
    "read_image", "save_image", "Mesh", "procedural", "render", "render_stats", "load_scene",
    "scene_from_toml", "ResolvedScene", "stage_model", "texture_from_state", "texture_from_file", "Texture", "TextureCache",
    "TEXTURE_MODES", "FILTERS", "WRAPS", "PROCEDURAL_KINDS", "DEBUG_VIEWS", "__version__",
]

__version__: str
MANIFEST: str
TEXTURE_MODES: List[str]
FILTERS: List[str]
WRAPS: List[str]
PROCEDURAL_KINDS: List[str]
DEBUG_VIEWS: List[str]

@final
class Texture:
    @staticmethod
    def from_array(
        array: _Texels,
        color_space: Optional[str] = None,
        kernel: str = "box",
        wrap_u: str = "repeat",
        wrap_v: str = "repeat",
        alpha_coverage: Optional[float] = None,
    ) -> Texture: ...
    @staticmethod
    def open(
        path: _Path,
        color_space: Optional[str] = None,
        kernel: str = "box",
        wrap_u: str = "repeat",
        wrap_v: str = "repeat",
        alpha_coverage: Optional[float] = None,
        cache: Optional[TextureCache] = None,
    ) -> Texture: ...
    @property
    def is_cached(self) -> bool: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def channels(self) -> int: ...
    @property
    def dtype(self) -> str: ...
    @property
    def color_space(self) -> str: ...
    @property
    def level_count(self) -> int: ...
    @property
    def nbytes(self) -> int: ...
    @property
    def build_options(self) -> Tuple[str, str, str, Optional[float]]: ...
    def to_array(self, level: int = 0) -> npt.NDArray[Any]: ...
    def mipmap(
        self,
        kernel: str = "box",
        wrap_u: str = "repeat",
        wrap_v: str = "repeat",
        alpha_coverage: Optional[float] = None,
    ) -> List[npt.NDArray[Any]]: ...
    def sample(
        self,
        u: npt.NDArray[np.float32],
        v: npt.NDArray[np.float32],
        dudx: npt.NDArray[np.float32],
        dvdx: npt.NDArray[np.float32],
        dudy: npt.NDArray[np.float32],
        dvdy: npt.NDArray[np.float32],
        filter: str = "trilinear",
        wrap_u: str = "repeat",
        wrap_v: str = "repeat",
        max_aniso: float = 16.0,
        lod_bias: float = 0.0,
        min_lod: float = 0.0,
        max_lod: float = 1000.0,
        border: Tuple[float, float, float, float] = ...,
        threads: Optional[int] = None,
    ) -> npt.NDArray[np.float32]: ...

@final
class BatchJobs:
    @staticmethod
    def load(path: _Path) -> BatchJobs: ...
    @staticmethod
    def from_toml(
        text: str, path: _Path, base_dir: _Path, root: Optional[_Path] = None
    ) -> BatchJobs: ...
    @property
    def path(self) -> Path: ...
    @property
    def text(self) -> str: ...
    @property
    def base_dir(self) -> Path: ...
    @property
    def root(self) -> Optional[Path]: ...
    @property
    def threads(self) -> Optional[int]: ...
    def __len__(self) -> int: ...
    def tasks(self) -> List[Dict[str, Any]]: ...
    def input_files(self) -> List[str]: ...
    def __reduce__(self) -> Tuple[Any, Tuple[str, Path, Path, Optional[Path]]]: ...

@final
class InputCache:
    def __new__(cls, capacity: int = 16) -> InputCache: ...
    @property
    def loads(self) -> int: ...

@final
class BandWriter:
    def __new__(cls, path: _Path, width: int, height: int, channels: int) -> BandWriter: ...
    @property
    def rows(self) -> int: ...
    def write_band(self, data: bytes, rows: int) -> None: ...
    def finish(self) -> None: ...
    def close(self) -> None: ...

def render_batch_task(
    jobs: BatchJobs,
    index: int,
    cache: InputCache,
    encode: bool = True,
    threads: Optional[int] = None,
) -> Dict[str, Any]: ...

@final
class Manifest:
    def __new__(cls, path: _Path) -> Manifest: ...
    @property
    def path(self) -> Path: ...
    def ok(
        self,
        *,
        id: str,
        output: str,
        tasks: Sequence[str],
        sha256: str,
        size: int,
        width: int,
        height: int,
        render_ms: float,
        node: str,
        attempt: int,
    ) -> str: ...
    def failed(self, *, id: str, output: str, error: str, node: str, attempt: int) -> str: ...

def finished_outputs(manifest: _Path, out_dir: _Path) -> Dict[str, str]: ...
def sha256_file(path: _Path) -> Tuple[str, int]: ...

@final
class Mesh:
    def __new__(
        cls,
        positions: npt.NDArray[np.float64],
        indices: npt.NDArray[np.uint32],
        normals: Optional[npt.NDArray[np.float64]] = None,
        uvs: Optional[npt.NDArray[np.float64]] = None,
    ) -> Mesh: ...
    @property
    def vertex_count(self) -> int: ...
    @property
    def triangle_count(self) -> int: ...

@final
class ResolvedScene:
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def spp(self) -> int: ...
    @property
    def triangle_count(self) -> int: ...
    @property
    def texture_names(self) -> List[str]: ...
    @property
    def material_names(self) -> List[str]: ...
    @property
    def object_names(self) -> List[str]: ...
    @property
    def light_count(self) -> int: ...
    @property
    def texture_cache_mib(self) -> Optional[int]: ...
    @property
    def input_files(self) -> List[Path]: ...
    @property
    def warnings(self) -> List[str]: ...
    def __reduce__(self) -> NoReturn: ...

def load_scene(path: _Path) -> ResolvedScene: ...
def scene_from_toml(text: str, path: _Path, base_dir: _Path) -> ResolvedScene: ...
def scene_from_doc(
    doc: Dict[str, Any],
    path: _Path,
    base_dir: _Path,
    textures: Sequence[Tuple[str, Texture]],
    meshes: Sequence[Tuple[int, str, str, Mesh]],
) -> ResolvedScene: ...
def stage_model(
    path: _Path, view: str = "iso", width: int = 640, height: int = 480, spp: int = 1
) -> Tuple[Dict[str, Any], List[str]]: ...
def to_toml_text(doc: Dict[str, Any]) -> str: ...
def parse_toml(text: str, path: _Path) -> Dict[str, Any]: ...
def render(
    scene: ResolvedScene,
    width: Optional[int] = None,
    height: Optional[int] = None,
    spp: Optional[int] = None,
    threads: Optional[int] = None,
    srgb8: bool = False,
    filter: Optional[str] = None,
    max_aniso: Optional[float] = None,
    debug: Optional[str] = None,
) -> npt.NDArray[Any]: ...
def render_stats(scene: ResolvedScene) -> Dict[str, float]: ...
def procedural(
    kind: str, size: int, params: Dict[str, Any], srgb8: bool = False
) -> Tuple[npt.NDArray[Any], bool]: ...
def png_bytes(array: _Texels) -> bytes: ...
def save_image(array: _Texels, path: _Path, color_space: Optional[str] = None) -> None: ...
def read_image(path: _Path, color_space: Optional[str] = None) -> Tuple[npt.NDArray[Any], str]: ...
def texture_from_state(
    array: _Texels,
    color_space: str,
    kernel: str,
    wrap_u: str,
    wrap_v: str,
    alpha_coverage: Optional[float],
) -> Texture: ...
def texture_from_file(path: _Path) -> Texture: ...
@final
class TextureCache:
    def __new__(cls, max_mib: float = 1024.0) -> TextureCache: ...
    @staticmethod
    def global_cache() -> TextureCache: ...
    @property
    def max_mib(self) -> float: ...
    @max_mib.setter
    def max_mib(self, max_mib: float) -> None: ...
    def stats(self) -> Dict[str, Any]: ...
    def reset_stats(self) -> None: ...
def to_srgb8(array: npt.NDArray[np.float32], alpha: bool = False) -> npt.NDArray[np.uint8]: ...
def compare_images(a: _Texels, b: _Texels, window: str = "gaussian11") -> Dict[str, Any]: ...

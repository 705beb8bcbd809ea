"""Type stub of the Rust extension module ``portray._core``."""

from collections.abc import Callable
from typing import Any, final

# A name for the checker only: the extension reads these settings' attributes
# and imports nothing of the package.
from portray.settings import RenderSettings

__all__ = [
    "BEAM_BUFFER_MOST_BEAMS",
    "CSD_BINARY_MAGIC",
    "CSD_FORMAT_VERSION",
    "LIGHT_BUFFER_MOST_LIGHTS",
    "LIGHT_BUFFER_MOST_OBJECTS",
    "LIGHT_BUFFER_RESOLUTION",
    "MAX_AA_DEPTH",
    "MAX_BANDS",
    "MAX_DEPTH",
    "MAX_THREADS",
    "MAX_TIME_SAMPLES",
    "MIRROR_ROUGHNESS",
    "SCAN_MOST_OBJECTS",
    "SHORTCUTS",
    "CompiledScene",
    "ErrorDiffusion",
    "SequenceRenderer",
    "__version__",
    "check_file_frames",
    "check_settings",
    "compile_file",
    "compile_file_frame",
    "compile_frame_slices",
    "compile_text",
    "device_codes",
    "error_diffusion",
    "nearest_entries",
    "read_csd_binary",
    "read_csd_file",
    "read_csd_text",
    "render",
    "render_slices",
    "rle_decode",
    "rle_encode",
    "table_inverse",
]

__version__: str
CSD_FORMAT_VERSION: int
CSD_BINARY_MAGIC: bytes

@final
class CompiledScene:
    """A compiled scene held in Rust."""

    @property
    def primitive_count(self) -> int: ...
    @property
    def object_count(self) -> int: ...
    def to_dict(self) -> dict[str, Any]: ...
    def summary(self) -> dict[str, Any]: ...
    def to_csd(self, directory: str | None = None) -> str: ...
    def to_csd_binary(self, directory: str | None = None) -> bytes: ...
    def write_csd(self, path: str, directory: str | None = None, binary: bool = False) -> int: ...
    def structures(self) -> list[str]: ...
    def colors(self) -> dict[str, Any]: ...
    def transformed(
        self,
        scale: float = 1.0,
        rotate: tuple[float, float, float] = ...,
        translate: tuple[float, float, float] = ...,
    ) -> CompiledScene: ...

def compile_file(path: str, display: str) -> CompiledScene: ...
def compile_text(text: str, display: str, directory: str) -> CompiledScene: ...
def compile_file_frame(
    path: str, display: str, frame: int, sequence: tuple[int, float, float] | None = None
) -> tuple[CompiledScene, tuple[int, float, float] | None, bool]: ...
def check_file_frames(
    path: str, display: str, sequence: tuple[int, float, float] | None = None
) -> tuple[CompiledScene, tuple[int, float, float] | None, bool]: ...
def read_csd_text(text: str, display: str, directory: str | None = None) -> CompiledScene: ...
def read_csd_file(path: str, display: str) -> CompiledScene: ...
def read_csd_binary(data: bytes, display: str, directory: str | None = None) -> CompiledScene: ...

MAX_BANDS: int
MIRROR_ROUGHNESS: float
SHORTCUTS: list[str]
SCAN_MOST_OBJECTS: int
BEAM_BUFFER_MOST_BEAMS: int
LIGHT_BUFFER_RESOLUTION: int
LIGHT_BUFFER_MOST_OBJECTS: int
LIGHT_BUFFER_MOST_LIGHTS: int
MAX_DEPTH: int
MAX_AA_DEPTH: int
MAX_THREADS: int
MAX_TIME_SAMPLES: int

def check_settings(settings: RenderSettings) -> None: ...
def render(
    scene: CompiledScene,
    *,
    xyz_weights: list[list[float]],
    materials: list[list[float]],
    lights: list[list[float]],
    ambient: list[float],
    background: list[float],
    settings: RenderSettings,
    progress: Callable[[int, int], object] | None = None,
) -> tuple[bytearray, dict[str, int]]: ...
def render_slices(
    scenes: list[CompiledScene],
    *,
    xyz_weights: list[list[float]],
    materials: list[list[list[float]]],
    lights: list[list[list[float]]],
    ambient: list[list[float]],
    background: list[list[float]],
    settings: RenderSettings,
    progress: Callable[[int, int], object] | None = None,
) -> tuple[bytearray, dict[str, int]]: ...
def compile_frame_slices(
    path: str,
    display: str,
    frame: int,
    count: int,
    sequence: tuple[int, float, float] | None = None,
) -> tuple[
    list[CompiledScene],
    list[float],
    tuple[int, float, float],
    float,
    float,
    bool,
    str | None,
]: ...

@final
class SequenceRenderer:
    """Renders a sequence's frames in order, each bit for bit as ``render``
    renders it alone, tracing again only what may have changed."""

    def __new__(
        cls,
        frames: list[
            tuple[
                CompiledScene,
                list[list[float]],
                list[list[float]],
                list[list[float]],
                list[float],
                list[float],
                RenderSettings,
            ]
        ],
    ) -> SequenceRenderer: ...
    def __len__(self) -> int: ...
    @property
    def next_frame(self) -> int: ...
    def render_next(self) -> tuple[bytearray, dict[str, int], dict[str, int | bool]]: ...

def table_inverse(size: int, table: bytes, targets: bytes, starts: bytes) -> bytes: ...
def device_codes(
    xyz: bytes,
    value_bytes: int,
    matrix: list[float],
    luminance: list[float],
    gamut: str,
    highlights: str,
    thresholds: list[bytes],
    bits: int,
) -> bytes: ...
def rle_encode(pixels: bytes, width: int) -> bytes: ...
def rle_decode(data: bytes, width: int, height: int) -> bytes: ...
def nearest_entries(colors: bytes, palette: bytes) -> bytes: ...
def error_diffusion(pixels: bytes, width: int, palette: bytes) -> bytes: ...

@final
class ErrorDiffusion:
    """Error diffusion of a picture that comes a band of rows at a time."""

    def __new__(cls, width: int, palette: bytes) -> ErrorDiffusion: ...
    def rows(self, pixels: bytes) -> bytes: ...

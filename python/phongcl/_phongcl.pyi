# Type stubs of the extension module phongcl._phongcl (phongcl_module.cpp).
from typing import Any, Iterable, Mapping, NamedTuple, Sequence

import numpy as np
import numpy.typing as npt

class Error(RuntimeError):
    """Every problem phongcl reports: the library's one-line message."""

class DeviceInfo:
    index: int
    platform: str
    name: str
    version: str
    is_cpu: bool
    has_fp64: bool
    compute_units: int
    global_memory_bytes: int
    max_allocation_bytes: int

def devices() -> list[DeviceInfo]: ...

class ShadeStats:
    pairs_total: int
    pairs_evaluated: int
    tile_size: int
    tile_rows: int
    seconds_cull: float
    seconds_build: float
    seconds_upload: float
    seconds_kernel: float
    seconds_read_back: float
    bands: int

class ErrorStats:
    max_relative: float
    mean_relative: float
    max_absolute: float
    max_ulps: float
    worst_pixel: int
    worst_channel: str
    non_finite: int

class ShadeResult(NamedTuple):
    image: npt.NDArray[np.float32]
    channels: list[str]
    stats: ShadeStats | None

class Scene:
    def __init__(self, keys: Mapping[str, Any], where: str = "scene") -> None: ...
    @staticmethod
    def from_json(text: str, where: str = "scene") -> Scene: ...
    @property
    def observer(self) -> tuple[float, float, float]: ...
    @property
    def background(self) -> tuple[float, float, float]: ...
    @property
    def material_count(self) -> int: ...
    @property
    def light_count(self) -> int: ...
    @property
    def colour_passes(self) -> list[str]: ...

def load_scene(path: str) -> Scene: ...

class GBuffer:
    def __init__(
        self,
        positions: npt.ArrayLike,
        normals: npt.ArrayLike,
        material: npt.ArrayLike | None = None,
        colour_passes: Mapping[str, npt.ArrayLike] = {},
        name: str = "gbuffer",
    ) -> None: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def shape(self) -> tuple[int, int]: ...
    @property
    def colour_passes(self) -> list[str]: ...
    @property
    def positions(self) -> npt.NDArray[np.float32]: ...
    @property
    def normals(self) -> npt.NDArray[np.float32]: ...
    @property
    def material(self) -> npt.NDArray[np.int32] | None: ...

def load_gbuffer(
    path: str, scene: Scene | None = None, colour_passes: Sequence[str] | None = None
) -> GBuffer: ...
def save_gbuffer(gbuffer: GBuffer, path: str) -> None: ...

class Context:
    def __init__(self, device: int | None = None) -> None: ...
    @property
    def device(self) -> DeviceInfo: ...
    def shade(
        self,
        gbuffer: GBuffer,
        scene: Scene,
        mode: str = "precise",
        tolerance: float = 0.0,
        aov: bool = False,
        culling: str = "automatic",
        stats: bool = True,
    ) -> ShadeResult: ...

class DeviceGroup:
    def __init__(self, devices: str | Iterable[int] | None = None) -> None: ...
    @property
    def size(self) -> int: ...
    @property
    def last_band_rows(self) -> list[int]: ...
    def shade(
        self,
        gbuffer: GBuffer,
        scene: Scene,
        mode: str = "precise",
        tolerance: float = 0.0,
        aov: bool = False,
        culling: str = "automatic",
        stats: bool = True,
    ) -> ShadeResult: ...

def save_image(
    image: npt.ArrayLike,
    path: str,
    channels: Sequence[str] | None = None,
    exposure: float = 0.0,
    compression: str = "zip",
) -> None: ...
def load_image(path: str) -> tuple[npt.NDArray[np.float32], list[str]]: ...
def compare_images(
    image: npt.ArrayLike,
    reference: npt.ArrayLike,
    channels: Sequence[str] | None = None,
    reference_channels: Sequence[str] | None = None,
) -> ErrorStats: ...
def render_sequence(
    devices: DeviceGroup,
    gbuffer_pattern: str,
    scene_pattern: str,
    out_pattern: str,
    first_frame: int = 1,
    last_frame: int = 1,
    mode: str = "precise",
    tolerance: float = 0.0,
    aov: bool = False,
    culling: str = "automatic",
    exposure: float = 0.0,
    compression: str = "zip",
) -> None: ...
def shade_to_exr(
    devices: DeviceGroup,
    gbuffer: GBuffer,
    scene: Scene,
    path: str,
    mode: str = "precise",
    tolerance: float = 0.0,
    aov: bool = False,
    culling: str = "automatic",
    exposure: float = 0.0,
    compression: str = "zip",
    band_rows: int = 0,
) -> None: ...

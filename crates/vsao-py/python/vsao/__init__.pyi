"""Voxel-Space Ambient Occlusion (Penmatsa & Wyman, 2012) on the GPU, from Python.

Images are float32 NumPy arrays: AO (visibility, 1 = unoccluded) and depth `(H, W)`, normals
`(H, W, 3)`, NaN where no geometry covers the pixel. Bad input raises `ValueError` with the
library's one-line message; no usable GPU adapter raises `RuntimeError`.
"""

import os
from typing import Any, Literal, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str
#: Every method `Renderer.render` takes: vsao, vsao-full and the screen-space baselines.
METHODS: Tuple[str, ...]
#: Every preset: low, medium, high (the default), ultra, paper.
PRESETS: Tuple[str, ...]
#: The built-in scenes `load` takes by name.
SCENES: Tuple[str, ...]
#: Every setting `Renderer.render` takes as a keyword.
SETTINGS: Tuple[str, ...]
"""Every setting keyword `Renderer.render` takes: `"preset"`, then the table's settings but the radius."""
SETTING_TABLE: Tuple[dict[str, object], ...]
"""The settings table: per setting its name, kind, choices, auto, expected, help and applies."""
#: What `Renderer.render(outputs=...)` can return: ao, depth, normals.
OUTPUTS: Tuple[str, ...]

Vec3 = Tuple[float, float, float]
Image = npt.NDArray[np.float32]
ArrayLike = npt.ArrayLike
Output = Literal["ao", "depth", "normals"]

class Scene:
    """A triangle mesh in world space, with what `vsao render` frames it by."""

    @staticmethod
    def from_arrays(
        vertices: ArrayLike,
        faces: ArrayLike,
        normals: Optional[ArrayLike] = None,
        name: str = "arrays",
        floor: bool = False,
    ) -> "Scene":
        """A scene from `vertices` (N, 3) float32 or float64, `faces` (M, 3) integer indices and,
        optionally, per-vertex `normals` (N, 3); without them, normals are averaged across smooth
        edges only (split at 30 degrees). `floor` adds a floor slab under the object."""
    @staticmethod
    def from_trimesh(mesh: object, name: str = "trimesh", floor: bool = False) -> "Scene":
        """A scene from any object with `.vertices` and `.faces` arrays, such as a
        `trimesh.Trimesh` (trimesh is not imported)."""
    @property
    def name(self) -> str: ...
    @property
    def triangles(self) -> int: ...
    @property
    def vertices(self) -> npt.NDArray[np.float32]:
        """(N, 3), a copy."""
    @property
    def normals(self) -> npt.NDArray[np.float32]:
        """(N, 3), a copy."""
    @property
    def faces(self) -> npt.NDArray[np.int64]:
        """(M, 3), a copy."""
    @property
    def bounds(self) -> Tuple[Vec3, Vec3]:
        """((min x, y, z), (max x, y, z)), floor included."""
    @property
    def default_radius(self) -> float:
        """The radius when none is given: 8% of the object's bounding-box diagonal."""
    @property
    def floor(self) -> bool: ...
    @property
    def boundary_edges(self) -> int:
        """Edges used by one triangle only: 0 for a closed mesh."""
    @property
    def warnings(self) -> list[str]:
        """What was wrong in the file beside its geometry (raised as warnings on load too)."""
    @property
    def camera(self) -> Optional["Camera"]:
        """The file's own camera (glTF's first), or None."""

def load(path: Union[str, os.PathLike[str]], floor: bool = False) -> Scene:
    """A built-in scene by name (`SCENES`) or a .obj, .ply, .gltf or .glb file. A file with
    problems beside its geometry (a missing material library, say) loads with a warning; a
    missing file raises FileNotFoundError, a malformed one ValueError."""

class Camera:
    """A pinhole camera; `fov` is the vertical field of view in degrees. `near` and `far` left
    out are fitted to the scene at each render. (The CLI's `--eye`/`--target` keep the framed
    camera's field of view and up instead of these defaults.)"""

    def __init__(
        self,
        eye: Vec3,
        target: Vec3,
        up: Vec3 = (0.0, 1.0, 0.0),
        fov: float = 45.0,
        near: Optional[float] = None,
        far: Optional[float] = None,
    ) -> None: ...
    @staticmethod
    def frame(scene: Scene, aspect: float = 1.0) -> "Camera":
        """The camera `vsao render` takes for `scene` at `aspect` (width / height): the file's
        own, else one that frames the object."""
    @property
    def eye(self) -> Vec3: ...
    @property
    def target(self) -> Vec3: ...
    @property
    def up(self) -> Vec3: ...
    @property
    def fov(self) -> float: ...
    @property
    def near(self) -> Optional[float]: ...
    @property
    def far(self) -> Optional[float]: ...

class Renderer:
    """Picks a GPU adapter once (wgpu's WGPU_BACKEND / WGPU_ADAPTER_NAME choose one) and keeps
    its pipelines, and the GPU copies of the last scenes it rendered, across calls."""

    def __init__(self) -> None: ...
    @property
    def adapter(self) -> str:
        """The adapter's name."""
    @property
    def backend(self) -> str:
        """vulkan, metal or dx12."""
    @overload
    def render(
        self,
        scene: Scene,
        camera: Optional[Camera] = None,
        size: Optional[Sequence[int]] = None,
        method: str = "vsao",
        radius: Optional[float] = None,
        outputs: None = None,
        temporal: Optional[int] = None,
        orbit: float = 0.0,
        *,
        preset: str = "high",
        bins: int = ...,
        samples: int = ...,
        traversal: Literal["exact", "steps"] = ...,
        steps: int = ...,
        estimator: Literal["visibility", "area"] = ...,
        depth_range: Literal["view", "scene", "camera"] = ...,
        voxelizer: Literal["parity", "mask"] = ...,
        seed: int = ...,
        levels: int = ...,
        curvature_threshold: float = ...,
        depth_threshold: float = ...,
        surface_aware: Union[bool, Literal["on", "off"]] = ...,
        denoise: int = ...,
        history: int = ...,
        top_up: int = ...,
        guard_band: Union[float, Literal["auto"], None] = ...,
        world_grid: Union[bool, Literal["on", "off"]] = ...,
        near_field: Union[bool, Literal["on", "off"]] = ...,
        world_voxel: Union[float, Literal["auto"], None] = ...,
        thickness: Union[float, Literal["auto"], None] = ...,
        coarse_blend: float = ...,
    ) -> Image:
        """The AO of `scene` seen through `camera` (default: `Camera.frame(scene, w / h)`) at
        `size` = (width, height) (default 512 x 512), as float32 (H, W) visibility, NaN on
        background. `method` is one of `METHODS`; `radius` defaults to `scene.default_radius`.
        Every other keyword is a setting, named as the CLI's flag (`--guard-band` is
        `guard_band`), applied over `preset`'s settings. With `temporal=N`, frames 0 … N−1 of a
        sequence, each blended into the history of those before it (preset `temporal` unless
        `preset` is given), the camera turned `orbit` degrees in all about its up axis through
        the target (`vsao render --temporal N --orbit DEG`); the last frame's AO."""
    @overload
    def render(
        self,
        scene: Scene,
        camera: Optional[Camera] = None,
        size: Optional[Sequence[int]] = None,
        method: str = "vsao",
        radius: Optional[float] = None,
        outputs: Union[Output, Sequence[Output]] = ...,
        temporal: Optional[int] = None,
        orbit: float = 0.0,
        **settings: object,
    ) -> dict[str, npt.NDArray[np.float32]]:
        """With `outputs`, a dict of the arrays named: "ao" and "depth" (view depth) (H, W),
        "normals" (view space) (H, W, 3)."""

def reference(
    scene: Scene,
    camera: Optional[Camera] = None,
    size: Optional[Sequence[int]] = None,
    radius: Optional[float] = None,
    spp: int = 64,
    seed: int = 0,
) -> Image:
    """The ray-traced reference AO: `spp` cosine-weighted rays a pixel to `radius`, on the CPU's
    threads; the same kind of array as `Renderer.render`, from the same camera and size (512 x 512
    by default; the CLI's `vsao reference` defaults to 1024 x 1024 and 36 spp)."""

def compare(a: ArrayLike, b: ArrayLike) -> dict[str, Any]:
    """Metrics of `a` against `b` over the pixels both cover: pixels, mae, rmse, psnr (None when
    identical), bias (mean of a - b), ssim, flip, outliers (share off by more than 0.25), p99."""

def save_png(path: Union[str, os.PathLike[str]], ao: ArrayLike) -> None:
    """Writes `ao` as the project's AO PNG: 16-bit grey visibility, alpha 0 where `ao` is NaN."""

def read_png(path: Union[str, os.PathLike[str]]) -> Image:
    """Reads an AO PNG (as `vsao render` writes it): float32 (H, W), NaN on background."""

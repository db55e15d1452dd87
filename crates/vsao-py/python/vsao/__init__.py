"""Voxel-Space Ambient Occlusion (Penmatsa & Wyman, 2012) on the GPU, from Python.

Scenes come from files (`load`) or arrays (`Scene.from_arrays`, `Scene.from_trimesh`); a
`Renderer` renders their AO, depth and normals into NumPy arrays; `reference` ray-traces the AO
that the renderer approximates, and `compare` measures one against the other. Images are float32
`(H, W)` arrays, NaN where no geometry covers the pixel. See docs/python.md in the repository.
"""

from ._vsao import (
    METHODS,
    OUTPUTS,
    PRESETS,
    SCENES,
    SETTING_TABLE,
    SETTINGS,
    Camera,
    Renderer,
    Scene,
    __version__,
    compare,
    load,
    read_png,
    reference,
    save_png,
)

__all__ = [
    "Camera",
    "Renderer",
    "Scene",
    "load",
    "reference",
    "compare",
    "save_png",
    "read_png",
    "METHODS",
    "PRESETS",
    "SCENES",
    "SETTINGS",
    "SETTING_TABLE",
    "OUTPUTS",
    "__version__",
]

"""The scene description language (report section 5) and its resolved model."""

from portray.scene.loader import load, loads, read_csd
from portray.scene.model import (
    Ambient,
    Camera,
    Color,
    CsgBranch,
    CsgNode,
    Light,
    Material,
    Primitive,
    Scene,
    Transparency,
)

__all__ = [
    "Ambient",
    "Camera",
    "Color",
    "CsgBranch",
    "CsgNode",
    "Light",
    "Material",
    "Primitive",
    "Scene",
    "Transparency",
    "load",
    "loads",
    "read_csd",
]

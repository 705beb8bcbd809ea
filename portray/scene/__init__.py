"""The scene description language (report section 5) and its resolved model."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from portray.scene.loader import load, loads
    from portray.scene.model import (
        Ambient,
        Camera,
        Color,
        CsgBranch,
        CsgNode,
        Lens,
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
    "Lens",
    "Light",
    "Material",
    "Primitive",
    "Scene",
    "Transparency",
    "load",
    "loads",
]


def __getattr__(name: str) -> object:
    # Imported on use: rendering a compiled scene needs neither, and the
    # model's classes take 8 ms to define, on every command's start.
    if name in ("load", "loads"):
        from portray.scene import loader

        return getattr(loader, name)
    if name in __all__:
        from portray.scene import model

        return getattr(model, name)
    raise AttributeError(f"module 'portray.scene' has no attribute {name!r}")

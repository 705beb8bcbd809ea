"""PORTRAY: image synthesis and film output, after Peachey's 1984 report.

The package compiles scene descriptions (``.scn``) into compiled scenes
(``.csd``); later stages ray-trace them into CIE XYZ images and send them
to frame buffers and film recorders.

A scene comes three ways: :func:`compile_scene` compiles a ``.scn`` and
writes its ``.csd``; :func:`compiled_scene` gives the compiled scene the
renderer takes (from a ``.scn``, compiled when its ``.csd`` is stale, or a
``.csd``); :func:`load` and :func:`loads` give the Python scene model
(:class:`Scene`) of a file or of text, writing nothing.

Examples
--------
>>> import portray
>>> scene = portray.loads("object is red sphere at (0, 0, 0)")
>>> scene.materials[0].color.hsv
(0.0, 1.0, 0.6)
"""

from typing import TYPE_CHECKING

from portray._core import __version__
from portray.compiler import compile_scene, compiled_scene
from portray.errors import CsdError, PortrayError, SceneError, SettingsError

if TYPE_CHECKING:
    from portray.rendering import RenderResult, render, render_text
    from portray.scene import Scene, load, loads
    from portray.settings import RenderSettings

_LAZY = {
    "Scene": "portray.scene",
    "load": "portray.scene",
    "loads": "portray.scene",
    "RenderResult": "portray.rendering",
    "RenderSettings": "portray.settings",
    "render": "portray.rendering",
    "render_text": "portray.rendering",
    "spectral": "portray.spectral",
}


def __getattr__(name: str) -> object:
    # Rendering needs numpy and only loading needs the scene model; compiling
    # needs neither, so they are imported on use.
    if name in _LAZY:
        import importlib

        module = importlib.import_module(_LAZY[name])
        value = module if name == module.__name__.rsplit(".", 1)[1] else getattr(module, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'portray' has no attribute {name!r}")


__all__ = [
    "CsdError",
    "PortrayError",
    "RenderResult",
    "RenderSettings",
    "Scene",
    "SceneError",
    "SettingsError",
    "__version__",
    "compile_scene",
    "compiled_scene",
    "load",
    "loads",
    "render",
    "render_text",
]

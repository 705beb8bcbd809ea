"""The resolved scene: classes expanded, attributes complete, transforms set.

This is what :func:`portray.load` returns and what the ``.csd`` holds. All
colours are linear RGB with Rec.709 primaries; matrices are 3 x 4 row-major
affine maps named "destination from source" (``world_from_object`` takes
an object's local coordinates, the LCS, to global ones, the GCS).
"""

from __future__ import annotations

import colorsys
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from portray import _core

Vector = tuple[float, float, float]
Bounds = tuple[float, float, float, float, float, float]
"""``(min_x, min_y, min_z, max_x, max_y, max_z)``."""
Affine = tuple[float, ...]
"""Twelve numbers: the rows of ``[L | t]`` for ``p -> L p + t``."""


@dataclass(frozen=True)
class Color:
    """A linear RGB colour (Rec.709 primaries).

    Examples
    --------
    >>> Color.from_hsv(0.0, 1.0, 0.6)
    Color(red=0.6, green=0.0, blue=0.0)
    """

    red: float
    green: float
    blue: float

    @classmethod
    def from_hsv(cls, hue: float, saturation: float, value: float) -> Color:
        """Smith's hexcone, as the scene language defines colours."""
        return cls(*colorsys.hsv_to_rgb(hue, saturation, value))

    @property
    def hsv(self) -> Vector:
        """Hue, saturation and value (hue 0 for greys)."""
        return colorsys.rgb_to_hsv(self.red, self.green, self.blue)

    @property
    def rgb(self) -> Vector:
        return (self.red, self.green, self.blue)


@dataclass(frozen=True)
class Lens:
    """A thin lens (``aperture``, ``focus``): depth of field."""

    f_number: float
    """N: the lens's diameter is ``focal_length / N`` scene units."""
    focus: Vector
    """A point on the plane of sharp focus, parallel to the image plane."""


@dataclass(frozen=True)
class Camera:
    """Where the camera stands, what it looks at, and its lens."""

    position: Vector
    target: Vector
    focal_length: float
    """Millimetres on a 35 mm camera: the image's longer side spans 36 mm."""
    lens: Lens | None = None
    """A thin lens, or ``None`` for a pinhole."""


@dataclass(frozen=True)
class Ambient:
    """Light from everywhere, scaled by each surface's K_D."""

    intensity: float
    color: Color


@dataclass(frozen=True)
class Light:
    """A point, beam, spot, sphere or rectangle light source."""

    kind: Literal["point", "beam", "spot", "sphere", "rectangle"]
    fill: bool
    """Fill lights cast no shadows."""
    intensity: float
    color: Color
    position: Vector
    toward: Vector | None = None
    """Aim point of beams and spots; the point a rectangle faces."""
    concentration: float | None = None
    """Spot only: the exponent of the cosine fall-off."""
    angle: float | None = None
    """Spot only: the half-angle of the cone in degrees, 1 to 89."""
    radius: float | None = None
    """Sphere only: its radius."""
    width: float | None = None
    """Rectangle only: its extent along the horizontal across its normal."""
    height: float | None = None
    """Rectangle only: its extent along its normal times its width axis."""


@dataclass(frozen=True)
class Transparency:
    """How a transparent body takes light in: attenuation and refraction."""

    half_distance: float
    """Distance inside the body that halves the light."""
    refractive_index: float


@dataclass(frozen=True)
class Material:
    """A surface's reflection: Cook-Torrance specular with a Lambertian rest."""

    specular: float
    """K_S: shiniest 1.0 down to dullest 0.0."""
    diffuse: float
    """K_D = 1 - K_S; it also scales the ambient term."""
    roughness: float
    """Beckmann m: smoothest 0.05 up to roughest 0.5."""
    pure: bool
    color: Color
    transparency: Transparency | None = None
    glossy: bool = False
    """Reflects (and refracts) into its Beckmann lobe; never set when smoothest."""

    @property
    def is_mirror(self) -> bool:
        """Smoothest surfaces also get a traced mirror reflection."""
        return self.roughness <= _core.MIRROR_ROUGHNESS


@dataclass(frozen=True)
class Primitive:
    """A shape placed in the world, with its material and bounds."""

    shape: Literal["sphere", "cylinder", "cone", "block"]
    material: Material
    world_from_object: Affine
    object_from_world: Affine
    bounds: Bounds


@dataclass(frozen=True)
class CsgBranch:
    """A union (``+``), intersection (``&``) or difference (``-``) of two nodes."""

    operator: Literal["+", "&", "-"]
    left: CsgNode
    right: CsgNode
    bounds: Bounds | None
    """``None`` for an intersection that is provably empty."""


CsgNode = Primitive | CsgBranch


def leaves(node: CsgNode) -> Iterator[Primitive]:
    """The primitives of a CSG tree, left to right."""
    if isinstance(node, Primitive):
        yield node
    else:
        yield from leaves(node.left)
        yield from leaves(node.right)


def structure(node: CsgNode) -> str:
    """The tree as an expression of shape names, e.g. ``(cone - cone)``."""
    if isinstance(node, Primitive):
        return node.shape
    return f"({structure(node.left)} {node.operator} {structure(node.right)})"


@dataclass(frozen=True)
class Scene:
    """A whole resolved scene, as the ``.csd`` holds it."""

    camera: Camera
    ambient: Ambient
    background: Color
    fog: float | None
    """Distance that halves contrast, or ``None`` for clear air."""
    lights: tuple[Light, ...]
    objects: tuple[CsgNode, ...]
    source: Path | None = None
    includes: tuple[Path, ...] = field(default_factory=tuple)

    @property
    def primitives(self) -> Iterator[Primitive]:
        for node in self.objects:
            yield from leaves(node)

    @property
    def materials(self) -> tuple[Material, ...]:
        """Distinct materials in order of first use."""
        return tuple(dict.fromkeys(primitive.material for primitive in self.primitives))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Scene:
        """Builds the model from ``portray._core.CompiledScene.to_dict()``."""
        materials = [
            Material(
                specular=item["specular"],
                diffuse=item["diffuse"],
                roughness=item["roughness"],
                pure=item["pure"],
                color=Color(*item["color"]),
                transparency=(
                    Transparency(*item["transparency"]) if item["transparency"] else None
                ),
                glossy=item["glossy"],
            )
            for item in data["materials"]
        ]

        def node(item: dict[str, Any]) -> CsgNode:
            bounds: Any = tuple(item["bounds"]) if item["bounds"] is not None else None
            if "shape" in item:
                return Primitive(
                    shape=item["shape"],
                    material=materials[item["material"]],
                    world_from_object=tuple(item["world_from_object"]),
                    object_from_world=tuple(item["object_from_world"]),
                    bounds=bounds,
                )
            return CsgBranch(item["operator"], node(item["left"]), node(item["right"]), bounds)

        camera = data["camera"]
        ambient = data["ambient"]
        return cls(
            camera=Camera(
                tuple(camera["position"]),
                tuple(camera["target"]),
                camera["focal_length"],
                Lens(lens["f_number"], tuple(lens["focus"])) if (lens := camera["lens"]) else None,
            ),
            ambient=Ambient(ambient["intensity"], Color(*ambient["color"])),
            background=Color(*data["background"]),
            fog=data["fog"],
            lights=tuple(
                Light(
                    kind=item["kind"],
                    fill=item["fill"],
                    intensity=item["intensity"],
                    color=Color(*item["color"]),
                    position=tuple(item["position"]),
                    toward=tuple(item["toward"]) if item["toward"] else None,
                    concentration=item["concentration"],
                    angle=item["angle"],
                    radius=item["radius"],
                    width=item["width"],
                    height=item["height"],
                )
                for item in data["lights"]
            ),
            objects=tuple(node(item) for item in data["objects"]),
            source=Path(data["source"]) if data["source"] else None,
            includes=tuple(Path(path) for path in data["includes"]),
        )

"""A portray scene written as POV-Ray 3.7 scene language, for the speed
comparisons: the same primitives (POV-Ray's unit sphere, cylinder, cone and
box under each primitive's own matrix), the same CSG trees (`merge` for
union, so that no inner surfaces remain, as in portray), camera, lights,
fog, background and ambient, and materials as close as POV-Ray's model
allows (it has no Cook-Torrance highlight; Phong-like `specular` with the
Beckmann slope squared as `roughness` stands in).

POV-Ray is left-handed: every z is mirrored. Its camera `angle` is the
horizontal field of view, 2 atan(18 / f) for a focal length of f mm.

The distributed effects (docs/scene-language.md) map onto POV-Ray 3.7's:

- A lens (`aperture N`, `focus at p`) becomes `focal_blur`: `aperture` 2 f / N
  (POV-Ray's lens samples lie within a quarter of its `aperture` of the
  pinhole, so its lens is `aperture / 2` across, portray's f / N), a
  `focal_point` on the view axis at the focus point's distance along it (the
  plane of focus is the same whether POV-Ray measures that distance along
  the axis or straight), and `blur_samples` at most `blur_samples` rays a
  pixel, stopped early by POV-Ray's own `confidence` and `variance` test.
- A sphere light becomes an `area_light` disc of the sphere's diameter
  (`circular orient`: it turns to face each point it lights, as a sphere's
  outline does), `area` x `area` lights, `adaptive` and `jitter`.
- A rectangle light becomes an `area_light` of its width along the
  horizontal across its normal and its height along normal x width, aimed
  as a `spotlight` with `radius 90 falloff 90 tightness 1`: POV-Ray then
  attenuates by cos θ exactly (and gives nothing behind it), which makes it
  one-sided and Lambertian, as portray's is.
- Both keep the point light's inverse-square fade, so that from far away
  each is the point light of its intensity.
- Glossy surfaces: POV-Ray has no sampled reflection lobe; the usual stand-in
  is a mirror (or, for glass, the refraction it already has) under
  micro-normals, `normal { bumps m scale s }` with s a ten-thousandth of the
  camera's distance to its target (far below a pixel), which blurs only
  where POV-Ray supersamples the pixel (+A with +AM2 and a recursion level).
  A pure mirror's reflection is `metallic`, coloured as its highlights are
  (no older scene has one, so their text is as it was).
"""

from __future__ import annotations

import math
from typing import Any

MIRROR_ROUGHNESS = 0.05


def _vector(v: Any) -> str:
    x, y, z = v
    return f"<{x:.9g}, {y:.9g}, {-z:.9g}>"


def _colour(rgb: Any, scale: float = 1.0) -> str:
    r, g, b = (float(c) * scale for c in rgb)
    return f"rgb <{r:.9g}, {g:.9g}, {b:.9g}>"


def _matrix(world_from_object: list[float]) -> str:
    """POV-Ray's row-vector matrix for ``p_world = A p + t``, z mirrored."""
    rows = [world_from_object[0:4], world_from_object[4:8], world_from_object[8:12]]
    mirrored = [rows[0], rows[1], [-v for v in rows[2]]]
    # POV-Ray: new_j = sum_i p_i m[i][j] + m[3][j], so m[i][j] = A[j][i].
    entries = [mirrored[j][i] for i in range(3) for j in range(3)]
    entries += [mirrored[j][3] for j in range(3)]
    return "matrix <" + ", ".join(f"{v:.12g}" for v in entries) + ">"


UNIT = {
    "sphere": "sphere { <0, 0, 0>, 1 }",
    "cylinder": "cylinder { <0, 0, 0>, <1, 0, 0>, 1 }",
    "cone": "cone { <0, 0, 0>, 0, <1, 0, 0>, 1 }",
    "block": "box { <-1, -1, -1>, <1, 1, 1> }",
}
OPERATORS = {"+": "merge", "&": "intersection", "-": "difference"}


def _node(node: dict[str, Any], indent: str = "") -> str:
    if "shape" in node:
        shape = UNIT[node["shape"]].rstrip("}").rstrip()
        return (
            f"{indent}{shape} material {{ M{node['material']} }} "
            f"{_matrix(node['world_from_object'])} }}\n"
        )
    return (
        f"{indent}{OPERATORS[node['operator']]} {{\n"
        + _node(node["left"], indent + "  ")
        + _node(node["right"], indent + "  ")
        + f"{indent}}}\n"
    )


def _material(index: int, material: dict[str, Any], bump_scale: float) -> str:
    specular, diffuse = material["specular"], material["diffuse"]
    roughness = material["roughness"]
    finish = [f"ambient {diffuse:.9g}", f"diffuse {diffuse:.9g}"]
    if specular > 0:
        finish.append(f"specular {specular:.9g} roughness {max(roughness**2, 1e-4):.9g}")
    transparency = material["transparency"]
    glossy = bool(material.get("glossy")) and roughness > MIRROR_ROUGHNESS
    mirror = (roughness <= MIRROR_ROUGHNESS or glossy) and specular > 0
    # Micro-normals stand in for the sampled lobe (the module's docstring).
    normal = f" normal {{ bumps {roughness:.9g} scale {bump_scale:.9g} }}" if glossy else ""
    if transparency is not None:
        finish.append(f"reflection {{ 0 {specular:.9g} fresnel on }} conserve_energy")
        half, index_of_refraction = transparency
        fade = half / math.log(2.0)
        colour = material["color"]
        return (
            f"#declare M{index} = material {{\n"
            f"  texture {{ pigment {{ rgbf <{colour[0]:.9g}, {colour[1]:.9g}, "
            f"{colour[2]:.9g}, 1> }}{normal} finish {{ {' '.join(finish)} }} }}\n"
            f"  interior {{ ior {index_of_refraction:.9g} fade_distance {fade:.9g} "
            "fade_power 1001 }\n}\n"
        )
    if mirror:
        # A pure surface's reflection takes its colour, as its highlights do.
        if material["pure"]:
            finish.append(f"reflection {{ {specular:.9g} metallic }}")
        else:
            finish.append(f"reflection {specular:.9g}")
    return (
        f"#declare M{index} = material {{ texture {{ pigment {{ {_colour(material['color'])} }}"
        f"{normal} finish {{ {' '.join(finish)} }} }} }}\n"
    )


def _unit(v: Any) -> tuple[float, float, float]:
    x, y, z = (float(c) for c in v)
    length = math.sqrt(x * x + y * y + z * z)
    return (x / length, y / length, z / length)


def _cross(a: Any, b: Any) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def rectangle_axes(
    position: Any, toward: Any, width: float, height: float
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """A rectangle light's full width and height as GCS vectors: the width
    along the horizontal perpendicular to its normal (GCS +X when the normal
    is along Y), the height along normal x width.

    Examples
    --------
    >>> rectangle_axes((0, 10, 0), (0, 0, 0), 2.0, 3.0)
    ((2.0, 0.0, 0.0), (0.0, 0.0, 3.0))
    """
    normal = _unit([float(t) - float(p) for t, p in zip(toward, position, strict=True)])
    across = _cross((0.0, 1.0, 0.0), normal)
    if max(abs(c) for c in across) < 1e-12:
        across = (1.0, 0.0, 0.0)
    across = _unit(across)
    up = _cross(normal, across)
    # + 0.0 turns -0.0 into 0.0, for tidy POV-Ray text.
    return (
        (width * across[0] + 0.0, width * across[1] + 0.0, width * across[2] + 0.0),
        (height * up[0] + 0.0, height * up[1] + 0.0, height * up[2] + 0.0),
    )


def _light(light: dict[str, Any], area: int = 9, adaptive: int = 1) -> str:
    colour = light["color"]
    intensity = light["intensity"]
    extras = " shadowless" if light["fill"] else ""
    if light["kind"] == "beam":
        return (
            f"light_source {{ {_vector(light['position'])} {_colour(colour, intensity)} "
            f"parallel point_at {_vector(light['toward'])}{extras} }}\n"
        )
    # Inverse square with the intensity at distance 1: POV-Ray's fade gives
    # 2 / (1 + d^2) with fade_distance 1 and fade_power 2, so halve it.
    fall_off = " fade_distance 1 fade_power 2"
    grid = f"{area}, {area} adaptive {adaptive} jitter"
    if light["kind"] == "sphere":
        d = 2 * float(light["radius"])
        return (
            f"light_source {{ {_vector(light['position'])} {_colour(colour, intensity / 2)} "
            f"area_light {_vector((d, 0, 0))}, {_vector((0, 0, d))}, {grid} circular orient"
            f"{fall_off}{extras} }}\n"
        )
    if light["kind"] == "rectangle":
        across, up = rectangle_axes(
            light["position"], light["toward"], float(light["width"]), float(light["height"])
        )
        return (
            f"light_source {{ {_vector(light['position'])} {_colour(colour, intensity / 2)} "
            f"area_light {_vector(across)}, {_vector(up)}, {grid} "
            f"spotlight point_at {_vector(light['toward'])} radius 90 falloff 90 tightness 1"
            f"{fall_off}{extras} }}\n"
        )
    if light["kind"] == "spot":
        return (
            f"light_source {{ {_vector(light['position'])} {_colour(colour, intensity / 2)} "
            f"spotlight point_at {_vector(light['toward'])} radius 0 "
            f"falloff {light['angle']:.9g} tightness {light['concentration']:.9g}"
            f"{fall_off}{extras} }}\n"
        )
    return (
        f"light_source {{ {_vector(light['position'])} {_colour(colour, intensity / 2)}"
        f"{fall_off}{extras} }}\n"
    )


def _focal_blur(camera: dict[str, Any], blur_samples: int) -> list[str]:
    """The camera's `focal_blur` lines (none for a pinhole)."""
    lens = camera.get("lens")
    if lens is None:
        return []
    position = [float(c) for c in camera["position"]]
    axis = _unit([float(t) - p for t, p in zip(camera["target"], position, strict=True)])
    along = sum((float(f) - p) * a for f, p, a in zip(lens["focus"], position, axis, strict=True))
    point = tuple(p + along * a for p, a in zip(position, axis, strict=True))
    return [
        f"  aperture {2 * camera['focal_length'] / lens['f_number']:.9g}",
        f"  focal_point {_vector(point)}",
        f"  blur_samples {blur_samples}",
    ]


def pov_text(
    scene: dict[str, Any],
    width: int = 512,
    height: int = 512,
    *,
    blur_samples: int = 64,
    area: int = 9,
    adaptive: int = 1,
) -> str:
    """POV-Ray 3.7 text for a scene given as ``CompiledScene.to_dict()``.

    ``blur_samples`` caps the rays of a pixel under focal blur; sized lights
    become ``area`` x ``area`` area lights, ``adaptive`` and jittered (the
    module's docstring gives the whole mapping).
    """
    camera = scene["camera"]
    angle = math.degrees(2 * math.atan(18 / camera["focal_length"]))
    ambient = scene["ambient"]
    reach = math.dist(camera["position"], camera["target"])
    lines = [
        "// Written by bench/pov_scene.py from a portray scene.",
        "#version 3.7;",
        "global_settings {",
        "  assumed_gamma 1.0",
        "  max_trace_level 10",
        "  adc_bailout 1/512",
        f"  ambient_light {_colour(ambient['color'], ambient['intensity'])}",
        "}",
        "camera {",
        f"  location {_vector(camera['position'])}",
        f"  look_at {_vector(camera['target'])}",
        f"  right x * {width / height:.9g}",
        "  up y",
        f"  angle {angle:.9g}",
        *_focal_blur(camera, blur_samples),
        "}",
        f"background {{ {_colour(scene['background'])} }}",
    ]
    if scene["fog"] is not None:
        # portray fades by 2^(-t/D); POV-Ray's fog by exp(-t/distance).
        lines.append(
            f"fog {{ distance {scene['fog'] / math.log(2.0):.9g} "
            f"color {_colour(scene['background'])} }}"
        )
    text = "\n".join(lines) + "\n"
    text += "".join(_material(i, m, reach * 1e-4) for i, m in enumerate(scene["materials"]))
    text += "".join(_light(light, area, adaptive) for light in scene["lights"])
    text += "".join(_node(node) for node in scene["objects"])
    return text

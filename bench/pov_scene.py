"""A portray scene written as POV-Ray 3.7 scene language, for the speed
comparisons: the same primitives (POV-Ray's unit sphere, cylinder, cone and
box under each primitive's own matrix), the same CSG trees (`merge` for
union, so that no inner surfaces remain, as in portray), camera, lights,
fog, background and ambient, and materials as close as POV-Ray's model
allows (it has no Cook-Torrance highlight; Phong-like `specular` with the
Beckmann slope squared as `roughness` stands in).

POV-Ray is left-handed: every z is mirrored. Its camera `angle` is the
horizontal field of view, 2 atan(18 / f) for a focal length of f mm.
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


def _material(index: int, material: dict[str, Any]) -> str:
    specular, diffuse = material["specular"], material["diffuse"]
    roughness = material["roughness"]
    finish = [f"ambient {diffuse:.9g}", f"diffuse {diffuse:.9g}"]
    if specular > 0:
        finish.append(f"specular {specular:.9g} roughness {max(roughness**2, 1e-4):.9g}")
    transparency = material["transparency"]
    mirror = roughness <= MIRROR_ROUGHNESS and specular > 0
    if transparency is not None:
        finish.append(f"reflection {{ 0 {specular:.9g} fresnel on }} conserve_energy")
        half, index_of_refraction = transparency
        fade = half / math.log(2.0)
        colour = material["color"]
        return (
            f"#declare M{index} = material {{\n"
            f"  texture {{ pigment {{ rgbf <{colour[0]:.9g}, {colour[1]:.9g}, "
            f"{colour[2]:.9g}, 1> }} finish {{ {' '.join(finish)} }} }}\n"
            f"  interior {{ ior {index_of_refraction:.9g} fade_distance {fade:.9g} "
            "fade_power 1001 }\n}\n"
        )
    if mirror:
        finish.append(f"reflection {specular:.9g}")
    return (
        f"#declare M{index} = material {{ texture {{ pigment {{ {_colour(material['color'])} }} "
        f"finish {{ {' '.join(finish)} }} }} }}\n"
    )


def _light(light: dict[str, Any]) -> str:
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


def pov_text(scene: dict[str, Any], width: int = 512, height: int = 512) -> str:
    """POV-Ray 3.7 text for a scene given as ``CompiledScene.to_dict()``."""
    camera = scene["camera"]
    angle = math.degrees(2 * math.atan(18 / camera["focal_length"]))
    ambient = scene["ambient"]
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
    text += "".join(_material(i, m) for i, m in enumerate(scene["materials"]))
    text += "".join(_light(light) for light in scene["lights"])
    text += "".join(_node(node) for node in scene["objects"])
    return text

"""Every statement, attribute, colour word and default of report section 5
and the conventions file, checked through the resolved scene model."""

from __future__ import annotations

import math

import pytest

import portray
from portray.scene.model import Color, CsgBranch, Primitive, structure


def only_material(text: str) -> portray.scene.Material:
    scene = portray.loads(text)
    materials = scene.materials
    assert len(materials) == 1
    return materials[0]


def color_of(words: str) -> tuple[float, float, float]:
    return only_material(f"object is {words} sphere at (0, 0, 0)").color.hsv


# --- colours (report 5.1.3, conventions "Colours") -------------------------

HUES = {
    "red": 0.0,
    "orange": 1 / 12,
    "yellow": 1 / 6,
    "green": 1 / 3,
    "blue": 2 / 3,
    "purple": 5 / 6,
}
VALUES = {"very light": 1.0, "light": 0.8, "medium": 0.6, "dark": 0.4, "very dark": 0.2}
SATURATIONS = {"vivid": 1.0, "strong": 0.7 + 0.2 / 3, "moderate": 0.5 + 0.1 / 3, "grayish": 0.3}


@pytest.mark.parametrize("hue", HUES)
@pytest.mark.parametrize("value", [None, *VALUES])
@pytest.mark.parametrize("saturation", [None, *SATURATIONS])
def test_every_colour_name_resolves(hue: str, value: str | None, saturation: str | None) -> None:
    words = " ".join(word for word in (value, saturation, hue) if word)
    expected = Color.from_hsv(
        HUES[hue], SATURATIONS[saturation or "vivid"], VALUES[value or "medium"]
    )
    material = only_material(f"object is {words} sphere at (0, 0, 0)")
    assert material.color.rgb == pytest.approx(expected.rgb, abs=1e-15)


def test_named_examples_from_the_report() -> None:
    assert color_of("red") == (0.0, 1.0, 0.6)
    h, s, v = color_of("dark grayish blue")
    assert (h, s, v) == pytest.approx((2 / 3, 0.3, 0.4), abs=1e-12)
    assert color_of("very light vivid purple") == pytest.approx((5 / 6, 1.0, 1.0))
    assert color_of("medium gray") == (0.0, 0.0, 0.6)
    assert color_of("strong red")[1] == pytest.approx(0.7667, abs=1e-4)
    assert color_of("moderate red")[1] == pytest.approx(0.5333, abs=1e-4)


def test_black_white_gray_and_brown() -> None:
    assert only_material("object is black sphere at (0,0,0)").color.rgb == (0, 0, 0)
    assert only_material("object is white sphere at (0,0,0)").color.rgb == (1, 1, 1)
    assert only_material("object is gray sphere at (0,0,0)").color.rgb == (0.6, 0.6, 0.6)
    assert only_material("object is light gray sphere at (0,0,0)").color.rgb == (0.8,) * 3
    # Brown is orange with saturation x0.75 and value x0.5.
    assert color_of("brown") == pytest.approx((1 / 12, 0.75, 0.3))
    assert color_of("light strong brown") == pytest.approx((1 / 12, 0.575, 0.4))


def test_hsv_triple_and_keyword_case() -> None:
    assert color_of("HSV(0.25, 0.5, 0.75)") == pytest.approx((0.25, 0.5, 0.75))
    assert color_of("Very Light GRAYISH Blue") == pytest.approx((2 / 3, 0.3, 1.0))


def test_hexcone_matches_smith() -> None:
    # Smith (1978): hue 1/12 at full saturation lies halfway from red to yellow.
    assert Color.from_hsv(1 / 12, 1, 1).rgb == pytest.approx((1.0, 0.5, 0.0))
    assert only_material("object is orange sphere at (0,0,0)").color.rgb == pytest.approx(
        (0.6, 0.3, 0.0)
    )


# --- attributes (report 5.2) ----------------------------------------------

SHININESS = {
    "shiniest": 1.0,
    "shinier": 0.8,
    "shiny": 0.6,
    "dull": 0.4,
    "duller": 0.2,
    "dullest": 0.0,
}
SMOOTHNESS = {
    "smoothest": 0.05,
    "smoother": 0.1,
    "smooth": 0.2,
    "rough": 0.3,
    "rougher": 0.4,
    "roughest": 0.5,
}


@pytest.mark.parametrize(("word", "specular"), SHININESS.items())
def test_shininess_sets_ks_and_kd(word: str, specular: float) -> None:
    material = only_material(f"object is {word} sphere at (0,0,0)")
    assert material.specular == specular
    assert material.diffuse == pytest.approx(1 - specular)


@pytest.mark.parametrize(("word", "roughness"), SMOOTHNESS.items())
def test_smoothness_sets_beckmann_m(word: str, roughness: float) -> None:
    material = only_material(f"object is {word} sphere at (0,0,0)")
    assert material.roughness == roughness
    assert material.is_mirror == (word == "smoothest")


def test_defaults_of_built_in_primitives() -> None:
    material = only_material("object is sphere at (0,0,0)")
    assert (material.specular, material.diffuse, material.roughness) == (0.0, 1.0, 0.05)
    assert material.pure is False
    assert material.transparency is None
    assert material.color.rgb == (1.0, 1.0, 1.0)


def test_pure_and_trans() -> None:
    material = only_material("object is pure trans(1000, 1.65) orange sphere at (0,0,0)")
    assert material.pure is True
    assert material.transparency is not None
    assert material.transparency.half_distance == 1000
    assert material.transparency.refractive_index == 1.65
    assert material.color.hsv == pytest.approx((1 / 12, 1.0, 0.6))


def test_attributes_in_any_order() -> None:
    a = only_material("object is pure shiny rough red sphere at (0,0,0)")
    b = only_material("object is red rough pure shiny sphere at (0,0,0)")
    assert a == b


def test_instance_attributes_override_the_class() -> None:
    scene = portray.loads(
        "class c is shiny rough trans(10, 1.5) red sphere at (0,0,0)\n"
        "object is blue c at (0,0,0)\n"
        "object is dullest c at (0,0,0)\n"
        "object is c at (0,0,0)"
    )
    overridden, dulled, plain = (node.material for node in scene.objects)  # type: ignore[union-attr]
    # Colour and transparency are one attribute (report 5.2.3): a colour
    # alone replaces both, so the blue instance is opaque.
    assert overridden.color.hsv == pytest.approx((2 / 3, 1, 0.6))
    assert overridden.transparency is None
    assert overridden.specular == 0.6 and overridden.roughness == 0.3
    assert dulled.specular == 0.0 and dulled.transparency is not None
    assert plain.color.hsv == pytest.approx((0, 1, 0.6)) and plain.roughness == 0.3


# --- statements (report 5.3) ------------------------------------------------


def test_defaults_of_the_scene() -> None:
    scene = portray.loads("")
    assert scene.camera.position == (0.0, 0.0, 5000.0)
    assert scene.camera.target == (0.0, 0.0, 0.0)
    assert scene.camera.focal_length == 50.0
    assert scene.ambient.intensity == 0.30
    assert scene.ambient.color.rgb == (1.0, 1.0, 1.0)
    assert scene.background.rgb == (0.0, 0.0, 0.0)
    assert scene.fog is None
    assert scene.lights == ()
    assert scene.objects == ()


def test_global_statements() -> None:
    scene = portray.loads(
        "camera at (1000, 1000, 2000) target at (0, 1000, 0) focal length 80\n"
        "ambient intensity 0.5 light red background light moderate blue fog 5000"
    )
    assert scene.camera.position == (1000.0, 1000.0, 2000.0)
    assert scene.camera.target == (0.0, 1000.0, 0.0)
    assert scene.camera.focal_length == 80.0
    assert scene.ambient.intensity == 0.5
    assert scene.ambient.color.hsv == pytest.approx((0, 1, 0.8))
    assert scene.background.hsv == pytest.approx((2 / 3, 0.5 + 0.1 / 3, 0.8))
    assert scene.fog == 5000.0


def test_lights_of_every_kind() -> None:
    scene = portray.loads(
        "light point intensity 2 dark red at (1, 2, 3)\n"
        "light fill beam intensity 0.8 white at (0, 1000, -100) toward (0, 0, -2000)\n"
        "light spot(1, 45) intensity 0.8 white at (1000, 2000, 1000) toward (0, 0, 0)\n"
        "light fill spot(0, 1) intensity 1 blue at (0, 0, 1) toward (0, 0, 0)\n"
        "light spot(2.5, 89) intensity 1 blue at (0, 0, 1) toward (0, 0, 0)"
    )
    point, beam, spot, narrow, wide = scene.lights
    assert (point.kind, point.fill, point.intensity, point.position) == (
        "point",
        False,
        2,
        (1, 2, 3),
    )
    assert point.toward is None
    # Light colours have their value forced to 1.
    assert point.color.hsv == pytest.approx((0, 1, 1))
    assert (beam.kind, beam.fill, beam.toward) == ("beam", True, (0, 0, -2000))
    assert (spot.kind, spot.concentration, spot.angle) == ("spot", 1, 45)
    assert narrow.fill and narrow.angle == 1 and narrow.concentration == 0
    assert wide.angle == 89 and wide.concentration == 2.5


def test_more_than_sixteen_lights() -> None:
    text = "\n".join(f"light point intensity 1 white at ({i}, 0, 0)" for i in range(40))
    assert len(portray.loads(text).lights) == 40


def test_numbers_of_the_report() -> None:
    # 45.E21 rather than the report's 45.E41: coordinates stop at 1e30.
    scene = portray.loads("camera at (9.80, 345, 6e-8) target at (.50, 45.E21, -1000) fog 1.0e3")
    assert scene.camera.position == (9.8, 345.0, 6e-8)
    assert scene.camera.target == (0.5, 4.5e22, -1000.0)
    assert scene.fog == 1000.0


def test_signed_allows_space_after_minus() -> None:
    assert portray.loads("camera at (- 10, 0, 1)").camera.position == (-10.0, 0.0, 1.0)


def test_comments_and_whitespace_are_insignificant() -> None:
    a = portray.loads("camera/*x*/at(1,2,3)")
    b = portray.loads("/* a\n comment */ CAMERA\n\tAT ( 1 , 2 , 3 )\n")
    assert a.camera == b.camera


# --- solids and classes (report 5.2, 5.3.9, 5.3.10) --------------------------


def test_instance_transform_order() -> None:
    scene = portray.loads("object is sphere at (10, 20, 30) scale (2, 3, 4) rotate (90, 0, 90)")
    (primitive,) = scene.objects
    assert isinstance(primitive, Primitive)
    m = primitive.world_from_object
    # p = T . Rz(90) . Ry(0) . Rx(90) . S p_lcs: LCS x -> (0, 2, 0), y -> (0, 0, 3).
    assert (m[0], m[4], m[8]) == pytest.approx((0, 2, 0))
    assert (m[1], m[5], m[9]) == pytest.approx((0, 0, 3))
    assert (m[3], m[7], m[11]) == (10, 20, 30)


def test_csg_operators_and_parentheses() -> None:
    scene = portray.loads(
        "object is sphere at (0,0,0) + cone at (0,0,0)\n"
        "object is sphere at (0,0,0) & block at (0,0,0)\n"
        "object is (sphere at (0,0,0) - cylinder at (0,0,0)) + (block at (0,0,0))"
    )
    assert [structure(node) for node in scene.objects] == [
        "(sphere + cone)",
        "(sphere & block)",
        "((sphere - cylinder) + block)",
    ]


def test_class_names_are_case_insensitive_on_ten_characters() -> None:
    scene = portray.loads(
        "class Long_identifier is sphere at (0,0,0)\n"
        "object is LONG_IDENTIFIED at (0,0,0)\n"
        "object is long_ident at (1,0,0)"
    )
    assert len(scene.objects) == 2


def test_classes_expand_into_their_leaves() -> None:
    scene = portray.loads(
        "class tube is cylinder at (0,0,0) scale (1,1,1) -"
        " cylinder at (-0.1,0,0) scale (1.2,0.8,0.8)\n"
        "class pair is tube at (0,0,0) + tube at (0,5,0)\n"
        "object is red pair at (100, 0, 0) scale (10, 10, 10)"
    )
    (pair,) = scene.objects
    assert isinstance(pair, CsgBranch)
    assert structure(pair) == "((cylinder - cylinder) + (cylinder - cylinder))"
    leaf = pair.right.right  # type: ignore[union-attr]
    assert isinstance(leaf, Primitive)
    # The inner tube of the upper instance: x from -0.1 scaled by 10, moved to 100.
    assert leaf.world_from_object[3] == pytest.approx(99.0)
    assert leaf.world_from_object[7] == pytest.approx(50.0)
    assert leaf.world_from_object[0] == pytest.approx(12.0)


def test_inverse_matrices_invert(scenes) -> None:  # type: ignore[no-untyped-def]
    scene = portray.load(scenes / "everything.scn")
    for primitive in scene.primitives:
        m, inverse = primitive.world_from_object, primitive.object_from_world
        for row in range(3):
            for column in range(4):
                value = sum(m[row * 4 + k] * inverse[k * 4 + column] for k in range(3))
                if column == 3:
                    value += m[row * 4 + 3]
                assert value == pytest.approx(float(row == column), abs=1e-12)


def test_glass8(scenes) -> None:  # type: ignore[no-untyped-def]
    scene = portray.load(scenes / "glass8.scn")
    glass, liquid, floor, wall = scene.objects
    assert structure(glass) == "((cone + cylinder) + (cylinder + (cone - cone)))"
    assert isinstance(liquid, Primitive) and liquid.shape == "cone"
    assert liquid.material.color.hsv == pytest.approx((1 / 12, 1, 0.6))
    assert liquid.material.transparency.refractive_index == 1.36  # type: ignore[union-attr]
    assert scene.background.rgb == (0.8, 0.8, 0.8)
    assert scene.lights[0].kind == "beam"
    assert math.isclose(scene.ambient.intensity, 0.3)
    assert floor.bounds == (-2000, -40, -2000, 2000, 0, 2000)
    assert wall.bounds == (-2000, 0, -2020, 2000, 4000, -1980)
    assert glass.bounds == (-300, 0, -300, 300, 700, 300)

"""Issue 22's front end: `aperture`, `focus`, sphere and rectangle lights and
`glossy` in the language, the compiled scene and the `.csd`; every error at
its line and column; round trips byte for byte; moved and scaled scenes."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

import portray
from portray import _core
from portray.compiler import compile_scene
from portray.scene.model import Lens

SCENES = Path(__file__).resolve().parents[2] / "scenes"
NEW_SCENES = ["dof", "soft-shadows", "glossy", "distributed"]
BASE = "camera at (0, 100, 1000)\nobject is sphere at (0, 0, 0)\n"


def scene_of(text: str) -> portray.Scene:
    return portray.loads(BASE + text, name="t.scn")


def csd_of(text: str) -> str:
    return _core.compile_text(BASE + text, "t.scn", ".").to_csd(".")


def error_of(text: str) -> portray.SceneError:
    with pytest.raises(portray.SceneError) as caught:
        portray.loads(BASE + text, name="t.scn")
    return caught.value


def test_aperture_with_and_without_focus() -> None:
    assert scene_of("").camera.lens is None
    assert scene_of("aperture 2.8\n").camera.lens == Lens(2.8, (0.0, 0.0, 0.0))
    lens = scene_of("target at (0, 0, 10)\nAPERTURE 4 FOCUS at (1, -2, -300)\n").camera.lens
    assert lens == Lens(4.0, (1.0, -2.0, -300.0))
    assert "\nK 4 1 -2 -300\n" in csd_of("Aperture 4\nfocus at (1, -2, -300)\n")
    assert "\nK" not in csd_of("")


def test_sphere_and_rectangle_lights() -> None:
    scene = scene_of(
        "light sphere(20) intensity 1e6 white at (0, 500, 0)\n"
        "light fill SPHERE(0.5) intensity 2 red at (1, 2, 3)\n"
        "light rectangle(30, 40) intensity 1e6 white at (0, 500, 0) toward (0, 0, 0)\n"
        "light fill Rectangle(1, 2) intensity 3 blue at (0, 5, 0) toward (1, 5, 0)\n"
    )
    sphere, small, rectangle, fill = scene.lights
    assert (sphere.kind, sphere.radius, sphere.toward, sphere.fill) == ("sphere", 20.0, None, False)
    assert (small.kind, small.radius, small.fill) == ("sphere", 0.5, True)
    assert (rectangle.kind, rectangle.width, rectangle.height) == ("rectangle", 30.0, 40.0)
    assert rectangle.toward == (0.0, 0.0, 0.0) and rectangle.radius is None
    assert (fill.kind, fill.fill, fill.toward) == ("rectangle", True, (1.0, 5.0, 0.0))
    text = csd_of(
        "light sphere(20) intensity 1e6 white at (0, 500, 0)\n"
        "light fill rectangle(30, 40) intensity 1e6 white at (0, 500, 0) toward (0, 0, 0)\n"
    )
    assert "\nL sphere 0 1000000 1 1 1 0 500 0 20\n" in text
    assert "\nL rectangle 1 1000000 1 1 1 0 500 0 0 0 0 30 40\n" in text
    # `sphere` stays the built-in primitive everywhere else.
    assert scene_of("object is sphere at (1, 1, 1)\n").primitives


def test_glossy_materials() -> None:
    scene = scene_of(
        "object is glossy shiny rough red sphere at (0, 0, 0)\n"
        "object is shiny rough red sphere at (1, 0, 0)\n"
        "object is glossy smoothest shiny red sphere at (2, 0, 0)\n"
        "object is glossy shiny smooth trans(10, 1.5) white sphere at (3, 0, 0)\n"
    )
    materials = [primitive.material for primitive in scene.primitives]
    assert [m.glossy for m in materials] == [False, True, False, False, True]
    # Differing only in glossy: distinct materials; glossy smoothest is smoothest.
    assert materials[1] != materials[2] and materials[1].roughness == materials[2].roughness
    assert (
        materials[3] == scene_of("object is smoothest shiny red sphere at (2, 0, 0)\n").materials[1]
    )
    lines = [line for line in csd_of("object is glossy rough sphere at (0, 0, 0)\n").splitlines()]
    assert [line for line in lines if line.startswith("M ")] == [
        "M opaque 0 1 0.05 0 1 1 1",
        "M opaque 0 1 0.3 0 1 1 1 1",
    ]


def test_an_instance_makes_its_class_glossy() -> None:
    scene = scene_of(
        "class pair is rough sphere at (0, 0, 0) + smoothest sphere at (1, 0, 0)\n"
        "object is glossy pair at (0, 0, 0)\n"
        "class shiny_pair is glossy rough sphere at (0, 0, 0) + rough cone at (1, 0, 0)\n"
        "object is red shiny_pair at (0, 5, 0)\n"
    )
    assert [p.material.glossy for p in scene.primitives] == [False, True, False, True, False]


# (name, text after BASE, line, column, words the message must contain)
ERRORS = [
    ("focus without aperture", "focus at (0, 0, 0)\n", 3, 1, ["focus needs an aperture"]),
    ("zero aperture", "aperture 0\n", 3, 10, ["found 0 for the aperture's f-number", "than 0"]),
    ("huge aperture", "aperture 2e30\n", 3, 10, ["beyond the 1e30"]),
    (
        "second aperture",
        "aperture 2\naperture 3\n",
        4,
        1,
        ["second aperture statement (the first is at t.scn:3:1)"],
    ),
    (
        "second focus",
        "aperture 2\nfocus at (0,0,0)\nfocus at (0,0,1)\n",
        5,
        1,
        ["second focus statement (the first is at t.scn:4:1)"],
    ),
    (
        "focus behind the camera",
        "aperture 2\nfocus at (0, 0, 2000)\n",
        4,
        1,
        ["the focus point must lie in front of the camera"],
    ),
    ("focus level with the camera", "aperture 2\nfocus at (5, 100, 1000)\n", 4, 1, ["in front"]),
    ("focus beyond the limit", "aperture 2\nfocus at (0, 0, -2e30)\n", 4, 17, ["beyond the 1e30"]),
    (
        "lens too wide",
        "aperture 1e-30\n",
        3,
        1,
        ["gives a lens of radius 2.5e31", "an f-number of at least 2.5e-29"],
    ),
    (
        "a class as a light type",
        "light ball(3) intensity 1 white at (0,0,0)\n",
        3,
        7,
        ["found the light type 'ball'", "sphere(radius) or rectangle(width, height)"],
    ),
    (
        "a misspelt sphere light",
        "light sphre(3) intensity 1 white at (0,0,0)\n",
        3,
        7,
        ["did you mean 'sphere'?"],
    ),
    (
        "zero radius",
        "light sphere(0) intensity 1 white at (0,0,0)\n",
        3,
        14,
        ["found 0 for a sphere light's radius, expected a number greater than 0"],
    ),
    (
        "tiny radius",
        "light sphere(1e-31) intensity 1 white at (0,0,0)\n",
        3,
        14,
        ["found 1e-31 for a sphere light's radius", "from 1e-30 to 1e30"],
    ),
    (
        "huge width",
        "light rectangle(2e30, 1) intensity 1 white at (0,0,0) toward (0,1,0)\n",
        3,
        17,
        ["rectangle light's width", "from 1e-30 to 1e30"],
    ),
    (
        "zero height",
        "light rectangle(2, 0) intensity 1 white at (0,0,0) toward (0,1,0)\n",
        3,
        20,
        ["found 0 for a rectangle light's height"],
    ),
    (
        "sphere with toward",
        "light sphere(2) intensity 1 white at (0,0,0) toward (1,1,1)\n",
        3,
        53,
        ["a sphere light shines in all directions and takes no 'toward'"],
    ),
    (
        "rectangle without toward",
        "light rectangle(2, 3) intensity 1 white at (0,0,0)\n",
        3,
        51,
        ["a rectangle light needs a direction", "expected 'toward (x, y, z)'"],
    ),
    (
        "rectangle toward itself",
        "light rectangle(2, 3) intensity 1 white at (1,1,1) toward (1,1,1)\n",
        3,
        59,
        ["the rectangle light points toward its own position"],
    ),
    (
        "rectangle with one size",
        "light rectangle(2) intensity 1 white at (0,0,0)\n",
        3,
        18,
        ["expected ','"],
    ),
    (
        "a keyword as a light type",
        "light red(2) intensity 1 white at (0,0,0)\n",
        3,
        7,
        ["expected a light type (point, beam, spot(concentration, angle), sphere(radius)"],
    ),
    (
        "second glossy",
        "object is glossy rough glossy sphere at (0,0,0)\n",
        3,
        24,
        ["second glossy attribute 'glossy' (the first, 'glossy', is at line 3, column 11)"],
    ),
    (
        "a new keyword as a class name",
        "class rectangle is sphere at (0,0,0)\n",
        3,
        7,
        ["'rectangle' is a keyword, and keywords cannot be class names"],
    ),
    (
        "aperture without a number",
        "aperture\n",
        3,
        9,
        ["found the end of the file, expected a number"],
    ),
]


@pytest.mark.parametrize(
    ("text", "line", "column", "words"),
    [case[1:] for case in ERRORS],
    ids=[case[0] for case in ERRORS],
)
def test_errors_name_their_place(text: str, line: int, column: int, words: list[str]) -> None:
    error = error_of(text)
    assert (error.line, error.column) == (line, column), str(error)
    assert str(error).startswith(f"t.scn:{line}:{column}: "), str(error)
    for part in words:
        assert part in str(error), str(error)


def test_a_statement_is_expected_with_the_new_ones_named() -> None:
    error = error_of("5\n")
    assert "a statement (include, background, target, camera, focal length, aperture, focus" in (
        str(error)
    )


@pytest.mark.parametrize("name", NEW_SCENES)
def test_new_scenes_round_trip_byte_for_byte(tmp_path: Path, name: str) -> None:
    csd = compile_scene(SCENES / f"{name}.scn", tmp_path / f"{name}.csd").csd
    text = csd.read_text()
    again = _core.read_csd_text(text, str(csd), str(tmp_path)).to_csd(str(tmp_path))
    assert again == text
    assert portray.load(csd) == portray.load(SCENES / f"{name}.scn")


def test_the_new_scenes_use_every_new_form() -> None:
    texts = {name: (SCENES / f"{name}.scn").read_text().lower() for name in NEW_SCENES}
    assert "aperture" in texts["dof"] and "focus at" in texts["dof"]
    assert "light sphere(" in texts["soft-shadows"] and "light rectangle(" in texts["soft-shadows"]
    assert "glossy" in texts["glossy"] and "trans(" in texts["glossy"]
    everything = texts["distributed"]
    for form in ["aperture", "focus at", "light sphere(", "light rectangle(", "glossy"]:
        assert form in everything, form
    scene = portray.load(SCENES / "distributed.scn")
    assert scene.camera.lens is not None
    assert {light.kind for light in scene.lights} == {"sphere", "rectangle"}
    assert any(material.glossy for material in scene.materials)


def test_old_scenes_write_none_of_the_new_lines(tmp_path: Path) -> None:
    for name in ["glass8", "everything", "spotlit"]:
        text = compile_scene(SCENES / f"{name}.scn", tmp_path / f"{name}.csd").csd.read_text()
        assert not re.search(r"^K|^L (sphere|rectangle)", text, re.MULTILINE)
        for line in text.splitlines():
            if line.startswith("M "):
                assert len(line.split()) == (11 if "transparent" in line else 9), line


def test_summary_and_dict_carry_the_new_fields() -> None:
    compiled = _core.compile_text(
        BASE + "aperture 2\nlight sphere(3) intensity 1 white at (0, 9, 0)\n"
        "object is glossy rough sphere at (0, 0, 0)\n",
        "t.scn",
        ".",
    )
    summary = compiled.summary()
    assert summary["camera"]["lens"] == {"f_number": 2.0, "focus": (0.0, 0.0, 0.0)}
    assert summary["lights"][0] | {} == {
        "kind": "sphere",
        "fill": False,
        "intensity": 1.0,
        "color": (1.0, 1.0, 1.0),
        "position": (0.0, 9.0, 0.0),
        "toward": None,
        "concentration": None,
        "angle": None,
        "radius": 3.0,
        "width": None,
        "height": None,
    }
    assert [m["glossy"] for m in summary["materials"]] == [False, True]


@pytest.mark.parametrize(
    ("scale", "translate"),
    [
        (1.0, (1e6, -1e6, 1e6)),
        (1e-3, (0.0, 0.0, 0.0)),
        (1e-3, (1e6, 1e6, -1e6)),
        (1e4, (5.0, 0, 0)),
    ],
)
def test_moved_and_scaled_scenes_carry_lens_and_sized_lights(
    scale: float, translate: tuple[float, float, float]
) -> None:
    compiled = _core.compile_text(
        "camera at (0, 100, 1000)\naperture 2\nfocus at (0, 0, -100)\n"
        "light sphere(20) intensity 1e6 white at (0, 500, 0)\n"
        "light rectangle(30, 40) intensity 1e6 white at (0, 500, 10) toward (0, 0, 0)\n"
        "object is glossy rough sphere at (0, 0, 0) scale (50, 50, 50)\n",
        "t.scn",
        ".",
    )
    before = compiled.to_dict()
    after = compiled.transformed(scale, (0.0, 0.0, 0.0), translate).to_dict()

    def moved(point: tuple[float, float, float]) -> tuple[float, ...]:
        return tuple(scale * p + t for p, t in zip(point, translate, strict=True))

    def close(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
        return all(
            math.isclose(x, y, rel_tol=1e-12, abs_tol=1e-9 * scale)
            for x, y in zip(a, b, strict=True)
        )

    lens, was = after["camera"]["lens"], before["camera"]["lens"]
    assert close(lens["focus"], moved(was["focus"]))
    # The lens's diameter f / N scene units is a length: N divides by the scale.
    assert math.isclose(lens["f_number"], was["f_number"] / scale, rel_tol=1e-15)
    sphere, rectangle = after["lights"]
    assert close(sphere["position"], moved(before["lights"][0]["position"]))
    assert math.isclose(sphere["radius"], 20 * scale, rel_tol=1e-15)
    assert math.isclose(sphere["intensity"], 1e6 * scale**2, rel_tol=1e-15)
    assert close(rectangle["position"], moved(before["lights"][1]["position"]))
    assert close(rectangle["toward"], moved(before["lights"][1]["toward"]))
    assert math.isclose(rectangle["width"], 30 * scale, rel_tol=1e-15)
    assert math.isclose(rectangle["height"], 40 * scale, rel_tol=1e-15)
    assert [m["glossy"] for m in after["materials"]] == [True]
    # And the moved scene's .csd reads back to itself.
    text = compiled.transformed(scale, (0.0, 0.0, 0.0), translate).to_csd(".")
    assert _core.read_csd_text(text, "moved.csd", ".").to_csd(".") == text

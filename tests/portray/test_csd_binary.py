"""The binary ``.csd``: it reads back exactly what the text form says (every
field, bit for bit), the compiler chooses and keeps its form, freshness
works for both forms, and damaged files are refused with a ``CsdError``."""

from __future__ import annotations

import os
import random
import struct
from pathlib import Path

import pytest

import portray
from portray import _core, compiler
from portray.cli import run
from portray.compiler import compile_scene, compiled_scene, csd_form

SCENES = Path(__file__).resolve().parents[2] / "scenes"


def exactly(scene: _core.CompiledScene) -> str:
    """Every field of ``scene``; ``repr`` tells -0.0 from 0.0, so equal
    strings mean equal bits."""
    return repr(scene.to_dict())


@pytest.mark.parametrize(
    "name", ["glass8", "everything", "spotlit", "dof", "soft-shadows", "glossy", "distributed"]
)
def test_shipped_scenes_read_the_same_in_both_forms(tmp_path: Path, name: str) -> None:
    text = compile_scene(SCENES / f"{name}.scn", tmp_path / "t.csd", form="text")
    binary = compile_scene(SCENES / f"{name}.scn", tmp_path / "b.csd", form="binary")
    assert (text.form, binary.form) == ("text", "binary")
    assert (csd_form(text.csd), csd_form(binary.csd)) == ("text", "binary")
    from_text, from_binary = compiled_scene(text.csd), compiled_scene(binary.csd)
    assert exactly(from_binary) == exactly(from_text)
    # text -> binary -> text, byte for byte, and binary -> text -> binary.
    written = text.csd.read_text()
    assert from_binary.to_csd(str(tmp_path)) == written
    data = from_text.to_csd_binary(str(tmp_path))
    assert data == binary.csd.read_bytes()
    again = _core.read_csd_binary(data, "x.csd", str(tmp_path))
    assert again.to_csd(str(tmp_path)) == written
    assert portray.load(binary.csd) == portray.load(text.csd)


def random_scene(seed: int) -> str:
    """A scene description with every kind of light and material, CSG and
    numbers of every length."""
    rng = random.Random(seed)

    def number(low: float, high: float) -> str:
        value = rng.uniform(low, high)
        return rng.choice([f"{value:.0f}", f"{value:.2f}", repr(value)])

    def point() -> str:
        return f"({number(-500, 500)}, {number(-500, 500)}, {number(-500, 500)})"

    def placement() -> str:
        scale = f"({number(1, 90)}, {number(1, 90)}, {number(1, 90)})"
        rotate = f"({number(-180, 180)}, {number(0, 90)}, {number(-45, 45)})"
        return f"at {point()} scale {scale} rotate {rotate}"

    colours = ["red", "dark grayish blue", "light green", "white", "orange", "black"]
    lines = [
        f"camera at (10, {number(100, 900)}, 3000)",
        "target at (0, 0, 0)",
        f"ambient intensity {number(0, 1)} {rng.choice(colours)}",
        f"background {rng.choice(colours)}",
    ]
    if rng.random() < 0.5:
        lines.append(f"fog {number(1000, 90000)}")
    if rng.random() < 0.5:
        lines.append(f"aperture {number(0.5, 22)}")
        if rng.random() < 0.5:
            lines.append(f"focus at (0, {number(-50, 50)}, {number(-900, 900)})")
    for _ in range(rng.randrange(4)):
        fill = rng.choice(["", "fill "])
        kind = rng.choice(["point", "beam", "spot", "sphere", "rectangle"])
        where = f"at (1, {number(600, 900)}, 3) toward (0, 0, 0)"
        if kind == "point":
            where = f"at {point()}"
        elif kind == "sphere":
            kind = f"sphere({number(1, 300)})"
            where = f"at {point()}"
        elif kind == "rectangle":
            kind = f"rectangle({number(1, 900)}, {number(1, 900)})"
        elif kind == "spot":
            kind = f"spot({number(0, 30)}, {number(1, 89)})"
        lines.append(f"light {fill}{kind} intensity {number(0, 1e6)} white {where}")
    surfaces = [
        "",
        "shiny ",
        "dull ",
        "smoothest shiniest trans(1000, 1.5) ",
        "pure shiny ",
        "glossy shiny ",
        "glossy trans(800, 1.4) ",
    ]
    shapes = ["sphere", "cylinder", "cone", "block"]
    lines.append(
        f"class thing is ({rng.choice(shapes)} {placement()} + {rng.choice(shapes)} "
        f"{placement()}) - {rng.choice(shapes)} {placement()}"
    )
    for _ in range(1 + rng.randrange(12)):
        shape = rng.choice([*shapes, "thing"])
        lines.append(f"object is {rng.choice(surfaces)}{rng.choice(colours)} {shape} {placement()}")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("seed", range(40))
def test_seeded_random_scenes_read_the_same_in_both_forms(tmp_path: Path, seed: int) -> None:
    scene = tmp_path / "random.scn"
    scene.write_text(random_scene(seed))
    text = compile_scene(scene, tmp_path / "t.csd", form="text").csd
    binary = compile_scene(scene, tmp_path / "b.csd", form="binary").csd
    from_text, from_binary = compiled_scene(text), compiled_scene(binary)
    assert exactly(from_binary) == exactly(from_text)
    assert from_binary.to_csd(str(tmp_path)) == text.read_text()
    assert from_text.to_csd_binary(str(tmp_path)) == binary.read_bytes()


def test_damaged_binary_files_are_refused_with_one_error(tmp_path: Path) -> None:
    binary = compile_scene(SCENES / "glass8.scn", tmp_path / "b.csd", form="binary").csd
    data = binary.read_bytes()
    rng = random.Random(22)
    damaged = tmp_path / "damaged.csd"
    for round_ in range(300):
        if round_ % 2:
            edited = data[: rng.randrange(len(data))]
        else:
            changed = bytearray(data)
            changed[rng.randrange(len(data))] ^= rng.randrange(1, 256)
            edited = bytes(changed)
        damaged.write_bytes(edited)
        with pytest.raises(portray.CsdError) as caught:
            compiled_scene(damaged)
        assert caught.value.file == str(damaged)
        assert str(caught.value).startswith(f"{damaged}: ")
        with pytest.raises(portray.CsdError):
            _core.read_csd_binary(edited, "x.csd")
    # A damage the checksum catches is named as damage.
    changed = bytearray(data)
    changed[-100] ^= 1
    damaged.write_bytes(bytes(changed))
    with pytest.raises(portray.CsdError, match=r"header 0: the checksum .* the file is damaged"):
        compiled_scene(damaged)


def test_freshness_works_for_the_binary_form(tmp_path: Path) -> None:
    scene = tmp_path / "ball.scn"
    include = tmp_path / "lib.inc"
    include.write_text("class ball is red sphere at (0, 0, 0)\n")
    scene.write_text('include "lib.inc"\nobject is ball at (0, 0, 0)\n')
    first = compile_scene(scene, form="binary")
    assert first.compiled and csd_form(first.csd) == "binary"
    head = compiler._read_head(first.csd)
    assert head == ["V portray-csd 1", "S ball.scn", "I lib.inc"]
    # Up to date: kept, in whatever form it is, unless another is asked.
    assert not compile_scene(scene).compiled
    assert not compile_scene(scene, form="binary").compiled
    stamp = include.stat().st_mtime_ns - 10**9
    os.utime(first.csd, ns=(stamp, stamp))
    again = compile_scene(scene, form="binary")
    assert again.compiled and again.reason.endswith(f" is newer than {first.csd}")
    shown = compile_scene(scene, form="text")
    assert shown.compiled and shown.reason == f"{first.csd} is binary, the text form was asked"
    assert first.csd.read_text().startswith("V portray-csd 1\n")


def test_the_compiler_writes_binary_above_the_primitive_count(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scene = tmp_path / "two.scn"
    scene.write_text("object is red sphere at (0, 0, 0)\nobject is blue cone at (5, 0, 0)\n")
    monkeypatch.setattr(compiler, "TEXT_MOST_PRIMITIVES", 2)
    assert compile_scene(scene, force=True).form == "text"
    monkeypatch.setattr(compiler, "TEXT_MOST_PRIMITIVES", 1)
    assert compile_scene(scene, force=True).form == "binary"
    assert csd_form(scene.with_suffix(".csd")) == "binary"
    # Overwriting a binary .csd is overwriting a .csd.
    assert compile_scene(scene, force=True).compiled


def test_portray_compile_format(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = tmp_path / "ball.scn"
    scene.write_text("object is red sphere at (0, 0, 0)\n")
    assert run(["compile", str(scene), "--format", "binary"]) == 0
    csd = scene.with_suffix(".csd")
    assert csd.read_bytes().startswith(_core.CSD_BINARY_MAGIC)
    assert run(["compile", str(scene)]) == 0
    assert "up to date" in capsys.readouterr().out
    assert run(["compile", str(scene), "--format", "text"]) == 0
    assert "is binary, the text form was asked" in capsys.readouterr().out
    assert csd.read_text().startswith("V portray-csd 1\n")
    assert run(["compile", str(scene), "--format", "bits"]) == 2


def test_the_binary_header_is_as_documented(tmp_path: Path) -> None:
    binary = compile_scene(SCENES / "glass8.scn", tmp_path / "b.csd", form="binary").csd
    data = binary.read_bytes()
    assert data[:16] == bytes.fromhex("89 70 6F 72 74 72 61 79 2D 63 73 64 0D 0A 1A 0A")
    version, flags, path_bytes, lights, materials, nodes, primitives, boxes = struct.unpack_from(
        "<IIQIIQQQ", data, 16
    )
    assert (version, flags, lights, materials) == (_core.CSD_FORMAT_VERSION, 0, 1, 3)
    assert (nodes, primitives, boxes) == (16, 8, 8)
    size = 64 + path_bytes + 168 + 104 * lights + 72 * materials
    size += (nodes + 7) // 8 * 8 + 248 * primitives + 48 * boxes + 8
    assert len(data) == size
    words = struct.unpack_from(f"<{len(data) // 8 - 1}Q", data)
    total = 0
    for index, word in enumerate(words):
        mixed = (word ^ (index * 0x9E3779B97F4A7C15 % 2**64)) * 0xD6E8FEB86659FD93
        total = (total + mixed) % 2**64
    assert struct.unpack_from("<Q", data, len(data) - 8)[0] == total

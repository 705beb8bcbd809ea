"""A damaged picture is refused whole, in one message: files cut short at
seeded random points and files with random bytes changed, in every format
portray writes, through the reader every command uses."""

from __future__ import annotations

import random
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from portray.errors import PortrayError
from portray.imageio import read_image_and_format, write_image

FORMATS = {
    ".png": np.uint8,
    ".jpg": np.uint8,
    ".tif": np.uint16,
    ".exr": np.float32,
}
CUTS = 60
FLIPS = 60


def _picture(kind: type, seed: int) -> np.ndarray:
    generator = np.random.default_rng(seed)
    # Smooth with noise: compresses to a few kB, so that cuts land in data.
    y, x = np.mgrid[0:96, 0:128]
    base = np.stack([x / 128, y / 96, (x + y) / 224], axis=2)
    values = np.clip(base + generator.normal(0, 0.05, base.shape), 0, 1)
    if kind is np.float32:
        return values.astype(np.float32)
    top = np.iinfo(kind).max
    return np.round(values * top).astype(kind)


@pytest.fixture(scope="module")
def encoded(tmp_path_factory: pytest.TempPathFactory) -> dict[str, bytes]:
    folder = tmp_path_factory.mktemp("encoded")
    files = {}
    for suffix, kind in FORMATS.items():
        path = folder / f"picture{suffix}"
        write_image(path, _picture(kind, 1))
        files[suffix] = path.read_bytes()
    return files


@pytest.fixture(params=list(FORMATS))
def suffix(request: pytest.FixtureRequest) -> str:
    name: str = request.param
    return name


@pytest.fixture
def whole(
    suffix: str, encoded: dict[str, bytes], capfd: pytest.CaptureFixture[str]
) -> Iterator[bytes]:
    """The picture's file in the format of ``suffix``; after the test, a
    check that nothing of the libraries' own reached the terminal."""
    yield encoded[suffix]
    assert capfd.readouterr().err == ""


def test_a_file_cut_short_is_refused(suffix: str, whole: bytes, tmp_path: Path) -> None:
    generator = random.Random(f"cut{suffix}")
    for cut in sorted(generator.randrange(1, len(whole)) for _ in range(CUTS)):
        path = tmp_path / f"cut-{cut}{suffix}"
        path.write_bytes(whole[:cut])
        with pytest.raises(PortrayError, match=f"{path.name}: cannot read the image: ") as caught:
            read_image_and_format(path)
        assert "\n" not in str(caught.value)


def test_changed_bytes_are_refused_or_read_as_finite_pixels(
    suffix: str, whole: bytes, tmp_path: Path
) -> None:
    generator = random.Random(f"flip{suffix}")
    for case in range(FLIPS):
        damaged = bytearray(whole)
        for _ in range(generator.randrange(1, 8)):
            damaged[generator.randrange(len(damaged))] = generator.randrange(256)
        path = tmp_path / f"flip-{case}{suffix}"
        path.write_bytes(bytes(damaged))
        try:
            pixels, _, _ = read_image_and_format(path)
        except PortrayError as error:
            assert str(error).startswith(f"{path}: cannot read the image: ")
            assert "\n" not in str(error)
            continue
        # Some changes leave a valid file (a JPEG's entropy-coded data has
        # no checksum); what is read must still be pixels.
        if suffix != ".exr":
            assert np.all(np.isfinite(pixels))


def test_the_whole_files_read_back(encoded: dict[str, bytes], tmp_path: Path) -> None:
    for suffix, data in encoded.items():
        path = tmp_path / f"whole{suffix}"
        path.write_bytes(data)
        pixels, _, _ = read_image_and_format(path)
        assert pixels.shape == (96, 128, 3)

"""LIBIMG files: both forms round-trip exactly, the run-length bytes are
what docs/image-files.md says, and damage is reported, never guessed at."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from portray.libimg import (
    ImageFileError,
    channel_paths,
    decode_plane,
    encode_plane,
    read_libimg,
    read_plane,
    write_libimg,
    write_plane,
)


@st.composite
def planes(draw: st.DrawFn, square: bool = False) -> np.ndarray:
    """Planes from flat to noisy: runs of random lengths and values."""
    height = draw(st.integers(1, 40))
    width = height if square else draw(st.integers(1, 300))
    seed = draw(st.integers(0, 2**32 - 1))
    longest = draw(st.sampled_from([1, 2, 3, 5, 50, 400]))
    random = np.random.default_rng(seed)
    values = []
    while len(values) < width * height:
        values += [int(random.integers(0, 256))] * int(random.integers(1, longest + 1))
    return np.array(values[: width * height], dtype=np.uint8).reshape(height, width)


@settings(max_examples=200, deadline=None)
@given(plane=planes())
def test_run_length_round_trips(plane: np.ndarray) -> None:
    data = encode_plane(plane, run_length=True)
    decoded, was_run_length = decode_plane(data, "x")
    assert was_run_length
    assert np.array_equal(decoded, plane)
    # Re-encoding the decoded plane gives the same bytes.
    assert encode_plane(decoded, run_length=True) == data


@settings(max_examples=100, deadline=None)
@given(plane=planes(square=True))
def test_expanded_round_trips(plane: np.ndarray) -> None:
    data = encode_plane(plane, run_length=False)
    assert data == plane.tobytes()
    decoded, was_run_length = decode_plane(data, "x")
    assert not was_run_length
    assert np.array_equal(decoded, plane)


def test_a_hand_built_run_length_file() -> None:
    plane = np.array([[5, 5, 5], [1, 2, 2]], dtype=np.uint8)
    expected = (
        b"PRLE\x01\x00\x00\x00"
        + struct.pack("<III", 3, 2, zlib.crc32(bytes([5, 5, 5, 1, 2, 2])))
        # Row 0: a run of three 5s. Row 1: 1, 2, 2 as one literal (the pair
        # of 2s follows a pending literal).
        + bytes([254, 5])
        + bytes([2, 1, 2, 2])
    )
    assert encode_plane(plane, run_length=True) == expected
    assert np.array_equal(decode_plane(expected, "x")[0], plane)


def test_three_files_round_trip(tmp_path: Path) -> None:
    random = np.random.default_rng(3)
    square = random.integers(0, 256, (32, 32, 3)).astype(np.uint8)
    for run_length in (False, True):
        paths = write_libimg(tmp_path / "thing", square, run_length=run_length)
        assert [path.name for path in paths] == ["thing.red", "thing.grn", "thing.blu"]
        assert np.array_equal(read_libimg(tmp_path / "thing"), square)
        assert np.array_equal(read_libimg(tmp_path / "thing.grn"), square)
    assert (tmp_path / "thing.red").read_bytes()[:4] == b"PRLE"
    wide = random.integers(0, 4, (10, 30, 3)).astype(np.uint8)
    write_libimg(tmp_path / "wide", wide, run_length=True)
    assert np.array_equal(read_libimg(tmp_path / "wide"), wide)


def test_expanded_form_is_square_only(tmp_path: Path) -> None:
    with pytest.raises(ImageFileError, match=r"square images only.*run-length"):
        write_libimg(tmp_path / "wide", np.zeros((10, 30, 3), dtype=np.uint8))
    assert list(tmp_path.iterdir()) == [], "nothing is half-written"


def test_wrong_sizes_and_mismatches_are_refused(tmp_path: Path) -> None:
    odd = tmp_path / "odd.red"
    odd.write_bytes(bytes(1000))
    with pytest.raises(ImageFileError, match=r"1000 bytes is neither.*square"):
        read_plane(odd)
    write_libimg(tmp_path / "pair", np.zeros((16, 16, 3), dtype=np.uint8))
    write_plane(tmp_path / "pair.blu", np.zeros((8, 8), dtype=np.uint8), run_length=False)
    with pytest.raises(ImageFileError, match=r"channel files do not match: pair.red 16x16"):
        read_libimg(tmp_path / "pair")
    (tmp_path / "pair.grn").unlink()
    with pytest.raises(ImageFileError, match=r"pair.grn: no such file"):
        read_libimg(tmp_path / "pair")


def test_damage_is_reported(tmp_path: Path) -> None:
    plane = np.tile(np.arange(40, dtype=np.uint8), (20, 1))
    data = encode_plane(plane, run_length=True)
    for cut in (4, 19, 20, 21, len(data) // 2, len(data) - 1):
        with pytest.raises(ImageFileError, match=r"cut short|truncated"):
            decode_plane(data[:cut], "f.red")
    flipped = bytearray(data)
    flipped[30] ^= 0x01  # a literal byte: lengths still agree
    with pytest.raises(ImageFileError, match="CRC-32"):
        decode_plane(bytes(flipped), "f.red")
    with pytest.raises(ImageFileError, match="follow the last row"):
        decode_plane(data + b"\x00", "f.red")
    newer = bytearray(data)
    newer[4] = 2
    with pytest.raises(ImageFileError, match="version 2"):
        decode_plane(bytes(newer), "f.red")
    huge = data[:8] + struct.pack("<II", 0, 5) + data[16:]
    with pytest.raises(ImageFileError, match="0x5 pixels"):
        decode_plane(huge, "f.red")
    with pytest.raises(ImageFileError, match=r"f.red: damaged run-length data"):
        decode_plane(data[:20] + bytes([128]) + data[21:], "f.red")


def test_channel_paths_from_any_member() -> None:
    for name in ("a/thing", "a/thing.red", "a/thing.blu"):
        assert [p.name for p in channel_paths(name)] == ["thing.red", "thing.grn", "thing.blu"]

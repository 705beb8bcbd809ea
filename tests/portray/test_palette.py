"""DITHER and MCLUT: the palette, the clustered-dot pattern, median cut on
pictures of known colour counts, and the index-plus-table files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from portray.display import load_profile
from portray.display.transfer import decode
from portray.palette import (
    diffused_dither,
    dither_palette,
    median_cut,
    median_cut_palette,
    ordered_dither,
    read_indexed,
    write_indexed,
)
from portray.palette.dither import CLUSTERED_DOT

SRGB = load_profile("srgb")


def test_the_fixed_palette() -> None:
    palette = dither_palette()
    assert palette.shape == (216, 3)
    assert sorted(set(palette.ravel().tolist())) == [0, 51, 102, 153, 204, 255]
    assert len({tuple(entry) for entry in palette}) == 216
    # Index 36 r + 6 g + b holds levels r, g, b.
    assert palette[36 * 2 + 6 * 4 + 5].tolist() == [102, 204, 255]


def test_palette_colours_come_out_flat() -> None:
    for color in ([0, 0, 0], [51, 204, 255], [255, 255, 255], [153, 0, 102]):
        picture = np.full((8, 12, 3), color, dtype=np.uint8)
        result = ordered_dither(picture, SRGB)
        assert np.all(result.to_rgb() == color)
        assert result.used == 216


@pytest.mark.parametrize("code", [10, 60, 77, 128, 200, 250])
def test_the_dot_grows_from_the_centre_of_each_cell(code: int) -> None:
    picture = np.full((16, 16, 3), code, dtype=np.uint8)
    shown = ordered_dither(picture, SRGB).to_rgb()[..., 0]
    low, high = (code // 51) * 51, (code // 51 + 1) * 51
    assert set(np.unique(shown).tolist()) <= {low, high}
    # The share of pixels at the upper level is the share of the light step.
    light = decode(np.array([low, code, high]) / 255.0, SRGB.transfers[0])
    share = (light[1] - light[0]) / (light[2] - light[0])
    on = shown == high
    count = round(share * 16)
    cell = on[:4, :4]
    assert cell.sum() == pytest.approx(count, abs=1)
    # Which pixels: the first ones in the cluster order, in every cell.
    expected = cell.sum() > CLUSTERED_DOT
    assert np.array_equal(cell, expected)
    assert np.array_equal(on, np.tile(cell, (4, 4)))


def test_dithered_light_averages_to_the_source() -> None:
    # One 4 x 4 cell per code value, side by side.
    codes = np.repeat(np.arange(256, dtype=np.uint8), 4)
    picture = np.repeat(np.tile(codes, (4, 1))[..., None], 3, axis=2)
    shown = ordered_dither(picture, SRGB).to_rgb()[..., 0]
    light_in = decode(np.arange(256) / 255.0, SRGB.transfers[0])
    light_out = decode(shown / 255.0, SRGB.transfers[0]).reshape(4, 256, 4).mean(axis=(0, 2))
    # Each cell's mean light is the code's light within half a sixteenth
    # of the light step it falls in.
    levels = decode(np.arange(0, 256, 51) / 255.0, SRGB.transfers[0])
    step = np.diff(levels)[np.minimum(np.arange(256) // 51, 4)]
    assert np.all(np.abs(light_out - light_in) <= step / 32 + 1e-12)


def test_error_diffusion_uses_the_fixed_palette() -> None:
    random = np.random.default_rng(1)
    picture = random.integers(0, 256, (20, 30, 3)).astype(np.uint8)
    result = diffused_dither(picture)
    assert set(np.unique(result.to_rgb()).tolist()) <= {0, 51, 102, 153, 204, 255}
    assert abs(result.to_rgb().astype(float).mean() - picture.mean()) < 2.0


@settings(max_examples=40, deadline=None)
@given(count=st.integers(1, 256), seed=st.integers(0, 2**32 - 1), diffusion=st.booleans())
def test_few_colours_are_reproduced_exactly(count: int, seed: int, diffusion: bool) -> None:
    random = np.random.default_rng(seed)
    colors = random.integers(0, 256, (count, 3)).astype(np.uint8)
    picture = colors[random.integers(0, count, (24, 24))]
    result = median_cut(picture, diffusion=diffusion)
    assert np.array_equal(result.to_rgb(), picture)
    assert result.used == len({tuple(c) for c in picture.reshape(-1, 3).tolist()})


def test_many_colours_get_the_whole_table() -> None:
    random = np.random.default_rng(2)
    colors = random.integers(0, 256, (1000, 3)).astype(np.uint8)
    picture = colors[random.integers(0, 1000, (64, 64))]
    palette = median_cut_palette(picture)
    assert palette.shape == (256, 3)
    assert len({tuple(entry) for entry in palette.tolist()}) == 256
    result = median_cut(picture)
    assert result.used == 256
    assert len(np.unique(result.indices)) > 240
    # Each pixel maps to its nearest entry.
    flat = picture.reshape(-1, 3).astype(float)
    distances = ((flat[:, None, :] - palette[None, :, :].astype(float)) ** 2).sum(axis=2)
    chosen = distances[np.arange(len(flat)), result.indices.ravel()]
    assert np.allclose(chosen, distances.min(axis=1))


def test_median_cut_spends_entries_where_the_colours_are() -> None:
    # Two clusters, one of 3/4 of the pixels: each gets entries, none lost
    # on the empty space between them.
    random = np.random.default_rng(4)
    dark = random.normal(40, 6, (3000, 3))
    bright = random.normal(200, 6, (1000, 3))
    picture = np.clip(np.vstack([dark, bright]), 0, 255).astype(np.uint8).reshape(40, 100, 3)
    palette = median_cut_palette(picture, 16)
    brightness = palette.mean(axis=1)
    assert np.all((brightness < 80) | (brightness > 160))
    assert (brightness < 80).sum() >= 4 and (brightness > 160).sum() >= 4


def test_indexed_files_round_trip(tmp_path: Path) -> None:
    random = np.random.default_rng(6)
    picture = random.integers(0, 256, (32, 32, 3)).astype(np.uint8)
    image = median_cut(picture)
    for run_length in (False, True):
        _, table_path = write_indexed(tmp_path / "pic", image, run_length=run_length)
        assert table_path.stat().st_size == 768
        again = read_indexed(tmp_path / "pic")
        assert np.array_equal(again.indices, image.indices)
        assert np.array_equal(again.table, image.table)
        assert np.array_equal(again.to_rgb(), image.to_rgb())
    (tmp_path / "pic.clut").write_bytes(bytes(700))
    with pytest.raises(ValueError, match="768 bytes, not 700"):
        read_indexed(tmp_path / "pic")

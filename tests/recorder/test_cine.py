"""The motion-picture stock (Kodak VISION3 50D printed on 2383/3383) and
its developed roll: the published curves read back, a synthetic roll
developed against them, the video and the film-strip sheet."""

from __future__ import annotations

import doctest
import importlib
import tracemalloc
from pathlib import Path

import cv2
import numpy as np
import pytest

from portray.display import DisplayOptions, load_profile
from portray.pictures import Picture, device_codes
from recorder.films import FILMS
from recorder.sim import cine, lab, physics
from recorder.sim.roll import STATE, Roll
from recorder.sim.strip import GAUGES, LIGHT_TABLE, StripSheet

CHANNELS = ((1, "red"), (2, "green"), (3, "blue"))


def shoot_frame(roll: Roll, video: np.ndarray) -> None:
    """Exposes the frame in the gate as a shoot does: each channel of
    ``video`` (codes ``(h, w, 3)``) through its filter for the film
    table's time, then advances."""
    for position, channel in CHANNELS:
        grey = np.repeat(video[:, :, position - 1 : position], 3, axis=2)
        seconds = FILMS[roll.film].exposure_ms[channel] / 1000
        roll.expose(
            physics.film_exposure_of(grey, position, seconds, roll.film), channel[0].upper()
        )
    roll.current += 1


def chart(size: int, frame: int) -> np.ndarray:
    """Grey steps over the top half, red, green, blue, cyan, magenta,
    yellow patches below, moving one pixel a frame."""
    codes = np.zeros((size, size, 3))
    steps = np.linspace(0, 255, 8)
    codes[: size // 2] = steps[(np.arange(size) * 8 // size)][None, :, None]
    colours = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 1, 1], [1, 0, 1], [1, 1, 0]]) * 255.0
    codes[size // 2 :] = colours[(np.arange(size) * 6 // size)][None, :, :]
    return np.roll(codes, frame, axis=1)


def chart_roll(film: str, frames: int, size: int = 48, store: Path | None = None) -> Roll:
    roll = Roll(film=film, length=100, height=size, width=size, store=store)
    for frame in range(frames):
        shoot_frame(roll, chart(size, frame))
    roll.save()
    return roll


def csv_rows(name: str) -> np.ndarray:
    text = (Path(physics.__file__).parents[1] / "data" / name).read_text()
    rows = [line for line in text.splitlines() if line and not line.startswith("#")]
    return np.loadtxt(rows[1:], delimiter=",")


class TestStockData:
    def test_curves_read_back_from_recorder_data(self) -> None:
        log_h, densities = lab.negative_curves()
        table = csv_rows("vision3-50d-characteristic.csv")
        assert np.array_equal(log_h, table[:, 0])
        assert np.array_equal(densities, table[:, 1:4].T)
        # Points of the published curves: the mask at D-min, the straight section.
        assert densities[:, 0].tolist() == [0.163, 0.572, 0.852]
        assert densities[:, np.flatnonzero(log_h == 0.247)[0]].tolist() == [1.053, 1.593, 1.839]
        print_h, prints = lab.print_curves()
        table = csv_rows("kodak-2383-characteristic.csv")
        assert np.array_equal(print_h, table[:, 0]) and np.array_equal(prints, table[:, 1:4].T)
        assert np.all(np.diff(log_h) > 0) and np.all(np.diff(print_h) > 0)
        assert np.all(np.diff(densities, axis=1) >= 0) and np.all(np.diff(prints, axis=1) >= 0)
        assert prints[:, -1].min() > 4.0 and prints[:, 0].max() < 0.12

    def test_spectra_peak_where_the_sheets_show(self) -> None:
        negative = physics.negative_table()
        peaks = physics.WAVELENGTHS[np.argmax(negative[:, 1:7], axis=0)].tolist()
        # Sensitivities red, green, blue; dyes cyan, magenta, yellow.
        assert peaks == [650, 550, 470, 690, 540, 450]
        printed = lab.print_table()
        # The print's red layer, past its silver halide's own blue and UV
        # tail (cut by the printer's UV filter), peaks in the deep red.
        visible = physics.WAVELENGTHS >= 420
        peaks = physics.WAVELENGTHS[visible][np.argmax(printed[visible, 1:4], axis=0)]
        assert peaks.tolist() == [695, 550, 465]
        assert np.allclose(lab.print_dyes().max(axis=1), 1.0)

    def test_the_film_table_is_the_models(self) -> None:
        for film in ("V16", "V35"):
            assert physics.balanced_exposure_ms(film) == FILMS[film].exposure_ms
            assert FILMS[film].motion_picture and FILMS[film].gauge_mm == int(film[1:])

    def test_reciprocity_follows_the_published_table(self) -> None:
        assert physics.film_reciprocity_factor(10.0, "V16") == 1.0
        # A metered 30 s needs 40 s: 30 s counts as 30 x 30/40 (as for
        # Kodachrome, the table's times are the metered ones).
        assert physics.film_reciprocity_factor(30.0, "V16") == pytest.approx(0.75)
        assert physics.film_reciprocity_factor(500.0, "V16") == pytest.approx(500 / 950)
        assert physics.film_reciprocity_factor(2.0, "K25") == physics.reciprocity_factor(2.0)


class TestDevelopment:
    def test_full_drive_white_lands_at_the_top_of_the_straight_section(self) -> None:
        roll = Roll(film="V16", length=2, height=8, width=8)
        shoot_frame(roll, np.full((8, 8, 3), 255.0))
        log_h = np.log10(roll.latent(0)[:, 0, 0] / physics.reference_exposures("V16"))
        assert np.allclose(log_h, physics.NEGATIVE_WHITE_LOG_EXPOSURE, atol=2e-3)

    def test_grey_steps_develop_on_the_published_curves(self) -> None:
        table = csv_rows("vision3-50d-characteristic.csv")
        reference = physics.reference_exposures("V35")
        latent = reference[:, None] * 10.0 ** table[:, 0][None, :]
        assert np.allclose(lab.negative_densities(latent, "V35"), table[:, 1:4].T, atol=1e-12)
        # A shot grey step: the curve at its log exposure, grain averaging out.
        roll = chart_roll("V35", 1, size=64)
        latent = roll.latent(0)
        grained = lab.negative_densities(latent, "V35", frame=0)
        log_h = np.log10(latent[:, 0, 60] / reference)  # the top step: full drive
        expected = [np.interp(log_h[i], table[:, 0], table[:, 1 + i]) for i in range(3)]
        patch = grained[:, 2:30, 57:63].reshape(3, -1)
        sigma = lab.grain_sigma("V35", 64, 64) * np.sqrt(patch.mean(axis=1))
        assert np.allclose(
            patch.mean(axis=1), expected, atol=4 * sigma.max() / np.sqrt(patch.shape[1])
        )
        assert np.allclose(patch.std(axis=1), sigma, rtol=0.3)

    def test_colour_patches_record_in_their_own_layer(self) -> None:
        roll = chart_roll("V16", 1, size=48)
        densities = lab.negative_densities(roll.latent(0), "V16")
        _, curves = lab.negative_curves()
        floor = curves[:, 0]
        red, green, blue = (densities[:, 40, 8 * i + 4] - floor for i in range(3))
        # Each patch far denser in its own layer; the filters' crosstalk
        # (about 1 %) still reaches the long straight section of the others.
        for own, patch in enumerate((red, green, blue)):
            others = np.delete(patch, own)
            assert patch[own] > 1.2 and patch[own] - others.max() > 0.8

    def test_white_prints_as_the_labs_neutral(self) -> None:
        white = physics.reference_exposures("V16") * 10.0**physics.NEGATIVE_WHITE_LOG_EXPOSURE
        prints = lab.print_densities(lab.negative_densities(white[:, None, None], "V16"))
        xyz, adapted = lab.projected_frame(prints)
        assert xyz[0, 0, 1] == pytest.approx(lab.PRINT_WHITE_Y, abs=1e-5)
        assert np.allclose(xyz[0, 0] / xyz[0, 0, 1], adapted / adapted[1], atol=1e-4)
        # No light: the negative at D-min prints at the print's D-max.
        black = lab.print_densities(lab.negative_densities(np.zeros((3, 1)), "V16"))
        assert black.min() > 3.9


class TestRollFiles:
    def test_the_video_holds_the_projected_frames(self, tmp_path: Path) -> None:
        roll = chart_roll("V16", 5, size=32)
        roll.fps = 25.0
        files = cine.write_cine_roll_files(tmp_path, roll)
        assert [p.name for p in files] == ["projected.mkv", "film-strip.png"]
        import av

        with av.open(str(files[0])) as container:
            stream = container.streams.video[0]
            assert stream.codec_context.name == "ffv1"
            assert (stream.width, stream.height, stream.average_rate) == (32, 32, 25)
        decoded = list(cine.decoded_frames(files[0]))
        expected = [codes for _, codes in cine.projected_frames(roll)]
        assert len(decoded) == 5
        assert all(np.array_equal(a, b) for a, b in zip(decoded, expected, strict=True))
        # Each is its frame developed, printed, moved by the gate, in sRGB.
        srgb = load_profile("srgb")
        for index in range(5):
            negative = lab.negative_densities(roll.latent(index), "V16", index)
            xyz, white = lab.projected_frame(lab.print_densities(negative))
            dx, dy = cine.gate_weave(index)
            moved = Picture(xyz=cine.shifted(xyz, dx * 32, dy * 32), white=white)
            assert np.array_equal(decoded[index], device_codes(moved, srgb, DisplayOptions()))
        # The weave is a fraction of a pixel: the frame barely moves.
        still = device_codes(Picture(xyz=xyz, white=white), srgb, DisplayOptions())
        assert np.abs(decoded[4][2:-2, 2:-2].astype(int) - still[2:-2, 2:-2]).max() < 48

    def test_same_roll_same_bytes(self, tmp_path: Path) -> None:
        roll = chart_roll("V35", 3, size=24)
        first = cine.write_cine_roll_files(_made(tmp_path / "a"), roll)
        second = cine.write_cine_roll_files(_made(tmp_path / "b"), roll)
        assert [p.read_bytes() for p in first] == [p.read_bytes() for p in second]

    def test_the_strip_sheet_shows_every_frame(self, tmp_path: Path) -> None:
        frames = 14  # more than a strip
        roll = Roll(film="V16", length=100, height=40, width=40)
        for _ in range(frames):
            shoot_frame(roll, np.full((40, 40, 3), 255.0))
        sheet_path = cine.write_cine_roll_files(tmp_path, roll)[1]
        sheet = cv2.imread(str(sheet_path), cv2.IMREAD_UNCHANGED)
        assert sheet is not None
        assert (sheet.shape[1], sheet.shape[0]) == StripSheet(16, frames, 40, 40).size()
        # Pictures: white prints well below the light table's level.
        pictures = np.all((sheet > 120) & (sheet < LIGHT_TABLE - 10), axis=2).astype(np.uint8)
        _, _, stats, _ = cv2.connectedComponentsWithStats(pictures)
        area = np.prod(StripSheet(16, frames, 40, 40).picture)
        # 16 mm frame lines are thin (0.13 mm): a picture may touch the next.
        covered = stats[1:, cv2.CC_STAT_AREA][stats[1:, cv2.CC_STAT_AREA] > area // 2].sum()
        assert round(covered / area) == frames
        # One perforation a frame on 16 mm: holes in the film, light-table bright.
        holes = np.all(sheet == LIGHT_TABLE, axis=2).astype(np.uint8)
        _, _, stats, _ = cv2.connectedComponentsWithStats(holes, connectivity=4)
        across, along = (round(mm * GAUGES[16].pixels_per_mm) for mm in GAUGES[16].perforation)
        sizes = stats[1:, cv2.CC_STAT_WIDTH : cv2.CC_STAT_HEIGHT + 1].tolist()
        assert sizes.count([across, along]) == frames

    def test_nothing_exposed_writes_nothing(self, tmp_path: Path) -> None:
        assert cine.write_cine_roll_files(tmp_path, Roll(film="V16", length=4)) == []
        assert list(tmp_path.iterdir()) == []

    def test_memory_does_not_grow_with_the_roll(self, tmp_path: Path) -> None:
        # Once first, so that what is loaded once (the stock's tables) is.
        cine.write_cine_roll_files(_made(tmp_path / "warm"), chart_roll("V16", 1, size=64))
        peaks = []
        for frames in (2, 10):
            chart_roll("V16", frames, size=64, store=tmp_path / f"store{frames}")
            roll = Roll.open(tmp_path / f"store{frames}")
            assert roll is not None
            tracemalloc.start()
            cine.write_cine_roll_files(_made(tmp_path / f"out{frames}"), roll)
            peaks.append(tracemalloc.get_traced_memory()[1])
            tracemalloc.stop()
        assert peaks[1] < 1.3 * peaks[0]

    def test_a_motion_picture_roll_keeps_its_rate(self, tmp_path: Path) -> None:
        roll = Roll(film="V35", length=10, store=tmp_path / "cine", fps=25.0)
        roll.save()
        reopened = Roll.open(tmp_path / "cine")
        assert reopened is not None and reopened.fps == 25.0
        still = Roll(film="K25", length=36, store=tmp_path / "still")
        still.save()
        assert "fps" not in (tmp_path / "still" / STATE).read_text()


def test_gate_weave_is_small_and_repeatable() -> None:
    moves = np.array([cine.gate_weave(frame) for frame in range(2000)])
    assert np.array_equal(moves, np.array([cine.gate_weave(frame) for frame in range(2000)]))
    assert moves[:, 0].std() == pytest.approx(cine.WEAVE_RMS, rel=0.1)
    assert moves[:, 1].std() == pytest.approx(cine.JUMP_RMS, rel=0.1)
    assert np.abs(moves).max() < 0.01


def _made(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    return folder


@pytest.mark.parametrize(
    "name", ["recorder.sim.cine", "recorder.sim.lab", "recorder.sim.strip", "recorder.sim.physics"]
)
def test_docstring_examples(name: str) -> None:
    """recorder.sim has no __init__, so tests/portray/test_doctests.py's
    walk of the packages does not reach these modules: their examples run
    here."""
    module = importlib.import_module(name)
    with np.printoptions(precision=8, sign="-", floatmode="maxprec", legacy=False):
        failures, _ = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert failures == 0

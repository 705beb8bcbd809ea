"""Each physical stage of the simulated recorder: phosphor, filters and
crosstalk, reciprocity failure, characteristic curves, accumulation of
exposures, development and projection."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from devices.matrix3000.protocol import Flags
from devices.sim.matrix3000 import CameraFaults, Matrix3000Simulator
from recorder.films import FILMS
from recorder.sim import physics
from recorder.sim.camera_back import CameraBack
from recorder.sim.roll import Roll, projected_slide


def grey_video(levels: np.ndarray) -> np.ndarray:
    """A 512 x 512 video picture of vertical bands of the given levels."""
    band = np.repeat(np.asarray(levels, dtype=np.uint8), 512 // len(levels))
    return np.repeat(np.tile(band, (512, 1))[..., None], 3, axis=2)


def shoot_frame(roll: Roll, video: np.ndarray, filters: tuple[int, ...] = (1, 2, 3)) -> None:
    for position in filters:
        name = physics.FILTER_POSITIONS[position]
        seconds = FILMS["K25"].exposure_ms[name] / 1000
        roll.expose(physics.exposure_of(video, position, seconds), name[0].upper())


def test_phosphor_is_p4_white() -> None:
    xyz = physics.observer() @ physics.phosphor()
    assert xyz[:2] / xyz.sum() == pytest.approx([0.270, 0.300], abs=0.002)


def test_filters_are_the_wratten_tables() -> None:
    filters = physics.filters()
    at = {w: i for i, w in enumerate(physics.WAVELENGTHS)}
    assert filters[1][at[650.0]] == pytest.approx(0.870)
    assert filters[2][at[530.0]] == pytest.approx(0.520)
    assert filters[3][at[440.0]] == pytest.approx(0.513)
    assert filters[0].max() == 0 and filters[4].min() == 1


def test_a_grey_wedge_gives_a_monotone_density_wedge() -> None:
    levels = np.linspace(0, 255, 16).round()
    roll = Roll(film="K25", length=1)
    shoot_frame(roll, grey_video(levels))
    developed = roll.develop(0, seed=1)
    # The mean of the middle of each band (grain averages out).
    densities = developed[:, 200:300].reshape(3, 100, 16, 32)[:, :, :, 8:24].mean(axis=(1, 3))
    for layer in range(3):
        steps = np.diff(densities[layer])
        # Reversal film: density falls as exposure rises; the darkest steps
        # are all in the flat toe at Dmax.
        assert np.all(steps < 0.005), densities[layer]
        assert np.all(steps[2:] < -0.02), densities[layer]
    _, curves = physics.characteristic_curves()
    # Black is near Dmax, white at the top of the straight section.
    assert densities[:, 0] == pytest.approx(curves[:, 0], abs=0.05)
    assert densities[:, -1] == pytest.approx(
        physics.density_of(np.array([0.5, 0.5, 0.5]), 0), abs=0.1
    )
    # Projected, the wedge's luminance rises monotonically.
    xyz, white = projected_slide(developed)
    luminance = xyz[200:300, :, 1].reshape(100, 16, 32)[:, :, 8:24].mean(axis=(0, 2))
    assert np.all(np.diff(luminance)[2:] > 0) and np.all(np.diff(luminance) > -1e-3)
    assert white[1] == pytest.approx(1.0)


def test_a_red_exposure_reaches_other_layers_only_by_crosstalk() -> None:
    exposure = physics.exposure_of(grey_video([255]), 1, 1.0)
    response = physics.layer_response(1)
    ratios = exposure[:, 100, 100] / exposure[0, 100, 100]
    assert ratios == pytest.approx(response / response[0])
    assert ratios[1] == pytest.approx(0.104, abs=0.002)  # docs/film-simulation.md
    assert ratios[2] < 0.005
    # Through the green filter the red layer sees 17.5% (documented crosstalk).
    green = physics.layer_response(2)
    assert green[0] / green[1] == pytest.approx(0.175, abs=0.002)


def test_reciprocity_failure_follows_the_table() -> None:
    assert physics.reciprocity_factor(0.05) == 1.0
    assert physics.reciprocity_factor(1.0) == pytest.approx(2**-0.5)
    assert physics.reciprocity_factor(8.0) == pytest.approx(2**-1.5)
    assert physics.reciprocity_factor(60.0) == pytest.approx(2**-3.5)
    # One eighth of the light for eight times as long gives less exposure
    # by the difference of the corrections, 1.5 - 0.5 = 1 stop.
    short = physics.exposure_of(grey_video([255]), 2, 1.0)
    dim = grey_video([round(255 * (1 / 8) ** (1 / 2.4))])
    long = physics.exposure_of(dim, 2, 8.0)
    light_ratio = physics.crt_light(dim)[100, 100] * 8
    assert long[1, 100, 100] / short[1, 100, 100] == pytest.approx(light_ratio * 2**-1.0, rel=1e-6)
    # On film that stop is a density step along the curve.
    roll = Roll(film="K25", length=2)
    roll.expose(short, "G")
    roll.current = 1
    roll.expose(long, "G")
    d_short, d_long = roll.develop(0)[1, 100, 100], roll.develop(1)[1, 100, 100]
    log_short = np.log10(short[1, 100, 100] / physics.REFERENCE_EXPOSURE)
    log_long = np.log10(long[1, 100, 100] / physics.REFERENCE_EXPOSURE)
    assert d_long - d_short == pytest.approx(
        physics.density_of(np.array(log_long), 1) - physics.density_of(np.array(log_short), 1),
        abs=0.05,
    )
    assert d_long > d_short


def test_exposures_accumulate_on_a_frame() -> None:
    video = grey_video([128])
    once, twice, missing = (
        Roll(film="K25", length=1),
        Roll(film="K25", length=1),
        Roll(film="K25", length=1),
    )
    shoot_frame(once, video)
    shoot_frame(twice, video, (1, 1, 2, 3))
    shoot_frame(missing, video, (1, 3))
    base = once.develop(0)[:, 200, 200]
    assert twice.develop(0)[0, 200, 200] < base[0] - 0.3, "a repeated red exposure shows"
    assert missing.develop(0)[1, 200, 200] > base[1] + 0.5, "a missing green exposure shows"
    assert twice.frames[0].exposures == "RRGB"


def test_a_white_frame_projects_near_white_and_black_dark() -> None:
    roll = Roll(film="K25", length=1)
    shoot_frame(roll, grey_video([0, 255]))
    xyz, white = projected_slide(roll.develop(0))
    assert xyz[256, 400, 1] == pytest.approx(0.9, abs=0.12)
    assert xyz[256, 100, 1] < 0.002
    # The white is near neutral under the xenon lamp.
    assert white[:2] / white.sum() == pytest.approx([0.32, 0.34], abs=0.02)


def test_the_film_physics_answers_the_protocol_as_the_protocol_film_does(tmp_path: Path) -> None:
    """The same dialogue, faults included, on the protocol simulator's own
    film and on the film physics (kept in a folder): the same replies, and
    the physics' film holds the light."""

    class Video:
        frame_number = 1

        def video(self) -> np.ndarray:
            return grey_video([64, 255])

    lines = ["S", "X", "LK25,03", "LXYZ,03", "M1", "ER00100", "X", "S", "M3", "X", "S", "A"]
    lines += ["X", "S", "A", "A", "S", "X", "LK25,02", "M4", "X", "S"]
    replies = []
    for physical in (False, True):
        out = bytearray()
        faults = CameraFaults(at={10: "sync_loss", 13: "door"})
        film = CameraBack(tmp_path) if physical else None
        device = Matrix3000Simulator(out.extend, Video(), film, camera_faults=faults)
        for line in lines:
            device.receive(line.encode("ascii") + b"\r")
            if line == "S" and device.status().flags & Flags.DOOR_OPEN:
                device.close_door()
        replies.append(dict(enumerate(out.decode("ascii").split("\r"))))
    assert replies[0] == replies[1]
    refusals = [replies[1][n] for n in (1, 3, 9, 12, 15, 17)]
    assert refusals == ["E20", "E81", "E40", "E08", "E04", "E04"]
    assert replies[1][10] == "R F=001 L=002 W=3 H=0 E=Rb T=K25 B=128 C=200 X=00"
    assert replies[1][13].endswith("X=48"), "the door open, the frame fogged"
    roll = Roll.open(tmp_path)
    assert roll is not None and roll.length == 2 and roll.frames[0].exposures == "N"
    assert roll.latent(0)[:, :, 300].min() > roll.latent(0)[:, :, 100].max() > 0

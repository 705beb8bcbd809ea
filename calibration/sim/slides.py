"""Slides of calibration targets from the simulated film recorder, and
their photographs on the light box.

A target sheet's code values are exposed onto a frame exactly as
``portray shoot`` exposes a picture (each channel shown as grey, through
its filter), the frame is developed, and the slide's spectral
transmittance, seen on the light box by the simulated camera, makes the
photograph. The slide's true XYZ on the light box is the ground truth a
calibration is judged against."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from calibration import spectra
from calibration.sim.camera import Camera


def shoot_sheet(picture: np.ndarray, roll: Path, framebuffer: str = "comtal") -> np.ndarray:
    """Exposes ``picture`` (512 x 512 x 3 code values) on the simulated
    recorder and returns the developed frame's ``(3, 512, 512)`` densities."""
    return shoot_sheets(picture[None], roll, framebuffer)[0]


def shoot_sheets(pictures: np.ndarray, roll: Path, framebuffer: str = "comtal") -> list[np.ndarray]:
    """Exposes ``(n, 512, 512, 3)`` pictures on one simulated roll, a frame
    each, as ``portray calibrate --shoot-targets`` does, and returns every
    picture's developed densities."""
    from recorder.exposure import Shoot
    from recorder.films import FILMS
    from recorder.journal import Journal
    from recorder.rig import simulated_rig

    with simulated_rig(roll, framebuffer) as rig:
        Shoot(
            rig.recorder, rig.framebuffer, Journal.open(roll), pictures, len(pictures), FILMS["K25"]
        ).run()
        assert rig.camera is not None and rig.camera.roll is not None
        frames = Journal.open(roll).done_pictures()
        return [rig.camera.roll.develop(frames[index] - 1) for index in range(len(pictures))]


def transmittance(densities: np.ndarray) -> np.ndarray:
    """``(h, w, 81)`` spectral transmittance of a slide from its layer densities."""
    from recorder.sim import physics

    dye = np.moveaxis(np.maximum(densities - physics.BASE_DENSITY, 0.0), 0, -1)
    result: np.ndarray = np.power(10.0, -(dye @ physics.dyes() + physics.BASE_DENSITY)).astype(
        np.float32
    )
    return result


def true_xyz(densities: np.ndarray) -> np.ndarray:
    """The slide's XYZ on the light box (Y = 1 for the bare light box)."""
    return spectra.xyz_under_light_box(transmittance(densities))


def photograph_slide(densities: np.ndarray, camera: Camera) -> np.ndarray:
    """The camera's photograph of the slide on the light box."""
    return camera.shoot(camera.raw(transmittance(densities)))


def photograph_light_box(camera: Camera, side: int = 512) -> np.ndarray:
    """The flat field: the bare light box where the slide would be."""
    return camera.shoot(
        np.broadcast_to(camera.raw(np.ones(len(spectra.WAVELENGTHS))), (side, side, 3)).copy()
    )

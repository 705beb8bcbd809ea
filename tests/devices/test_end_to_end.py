"""Both frame buffers end to end through the real transports (a
pseudo-terminal for serial, a pyusb backend for USB) with glass8's render:
loaded, read back bit-exact, one channel shown as grey, and the video
picture as the frame buffer should show it."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from devices.comtal import PRODUCT_ID, VENDOR_ID, ComtalDriver
from devices.fb8 import Fb8Driver
from devices.serial_transport import SerialTransport
from devices.sim.fb8 import PtyServer
from devices.sim.usb_backend import SimulatedUsbBackend
from devices.usb_transport import UsbTransport

if TYPE_CHECKING:
    from conftest import SimServe

SCENES = Path(__file__).resolve().parents[2] / "scenes"


@pytest.fixture(scope="module")
def glass8_codes() -> np.ndarray:
    from portray.display import load_profile, xyz_to_device_codes
    from portray.rendering import RenderSettings, render

    result = render(str(SCENES / "glass8.scn"), RenderSettings(width=512, height=512))
    return xyz_to_device_codes(result.xyz, load_profile("srgb"), result.white)


@pytest.fixture
def fb8() -> Iterator[tuple[Fb8Driver, PtyServer]]:
    with PtyServer() as server, SerialTransport(server.port, baudrate=38400, timeout=0.5) as line:
        yield Fb8Driver(line), server


@pytest.fixture
def comtal() -> Iterator[tuple[ComtalDriver, SimulatedUsbBackend]]:
    backend = SimulatedUsbBackend()
    with UsbTransport(VENDOR_ID, PRODUCT_ID, backend=backend, timeout=0.5) as usb:
        yield ComtalDriver(usb), backend


def test_fb8_shows_glass8(
    fb8: tuple[Fb8Driver, PtyServer], glass8_codes: np.ndarray, tmp_path: Path
) -> None:
    from portray.imageio import read_image, write_image
    from portray.palette import median_cut

    driver, server = fb8
    assert driver.identify().startswith("PORTRAY FB8")
    indexed = median_cut(glass8_codes)
    driver.load_indexed(indexed.indices, indexed.table)
    assert np.array_equal(driver.read_back(), indexed.indices)
    assert np.array_equal(driver.read_lut(), indexed.table)
    video = server.device.video()
    assert np.array_equal(video, indexed.to_rgb())
    write_image(tmp_path / "video.png", video)
    saved, _ = read_image(tmp_path / "video.png")
    assert np.array_equal(np.round(saved * 255).astype(np.uint8), video)
    # One channel as grey: the channel's bytes, a grey ramp in the table.
    driver.show_channel_grey(glass8_codes, 1)
    video = server.device.video()
    for gun in range(3):
        assert np.array_equal(video[..., gun], glass8_codes[..., 1])
    # Through a calibration table instead of the ramp.
    curve = (255 * (np.arange(256) / 255) ** 0.8).round().astype(np.uint8)
    driver.show_channel_grey(glass8_codes, 2, lut=curve)
    assert np.array_equal(server.device.video()[..., 0], curve[glass8_codes[..., 2]])
    assert not driver.status().lost


def test_comtal_shows_glass8(
    comtal: tuple[ComtalDriver, SimulatedUsbBackend], glass8_codes: np.ndarray
) -> None:
    driver, backend = comtal
    assert driver.identify().startswith("COMTAL VISION ONE/20")
    driver.load_image(glass8_codes)
    assert np.array_equal(driver.read_back(), glass8_codes)
    assert np.array_equal(backend.device.video(), glass8_codes)
    driver.show_channel_grey(glass8_codes, 0)
    video = backend.device.video()
    for gun in range(3):
        assert np.array_equal(video[..., gun], glass8_codes[..., 0])
    assert driver.status().route == (0, 0, 0)
    driver.clear(0)
    assert not backend.device.video().any()


def test_a_person_can_talk_to_the_served_simulator(sim_serve: SimServe) -> None:
    """What `portray sim serve fb8` + miniterm does: the documented ID reply."""
    with sim_serve("fb8") as served:
        port = served.ports["fb8"]
        with SerialTransport(port, baudrate=38400, timeout=2.0) as terminal:
            terminal.write(b"ID\r\n")
            assert terminal.read_until(b"\r\n") == b"PORTRAY FB8 512x512x8 LUT256 V1\r\n"
            terminal.write(b"status\r")
            assert terminal.read_until(b"\r\n").startswith(b"READY LOST=1 MASK=FF")
    assert "python -m serial.tools.miniterm" in served.errors


def test_drivers_refuse_values_that_do_not_fit_a_byte(
    fb8: tuple[Fb8Driver, PtyServer], comtal: tuple[ComtalDriver, SimulatedUsbBackend]
) -> None:
    too_big = np.full((512, 512), 300, dtype=np.uint16)
    with pytest.raises(ValueError, match="0 to 255"):
        fb8[0].show_grey(too_big)
    with pytest.raises(ValueError, match="0 to 255"):
        comtal[0].show_grey(too_big)

"""devices.connection.open_framebuffer: each frame buffer, simulated or
real, opened with the timing asked for and closed with everything opened
for it, also when opening fails half-way."""

from __future__ import annotations

import numpy as np
import pytest

from devices.comtal import ComtalDriver
from devices.connection import Timing, open_framebuffer
from devices.errors import DeviceError
from devices.fb8 import Fb8Driver
from devices.framebuffer import FRAMEBUFFERS


@pytest.mark.parametrize("kind", FRAMEBUFFERS)
def test_a_simulated_frame_buffer_shows_what_is_loaded(kind: str) -> None:
    plane = np.arange(512 * 512, dtype=np.uint32).reshape(512, 512).astype(np.uint8)
    with open_framebuffer(kind, simulated=True) as connection:
        assert isinstance(connection.driver, {"comtal": ComtalDriver, "fb8": Fb8Driver}[kind])
        connection.driver.show_grey(plane)
        assert connection.device is not None
        assert np.array_equal(connection.device.video()[..., 1], plane)
    assert connection.closers == [], "everything closed"


def test_the_timing_and_baud_reach_the_drivers() -> None:
    timing = Timing(serial_timeout=0.2, paced=False, fb8_resync_delay=0.06)
    with open_framebuffer("fb8", simulated=True, baud=115200, timing=timing) as fb8:
        assert isinstance(fb8.driver, Fb8Driver)
        assert fb8.driver.transport.timeout == 0.2 and fb8.driver.seconds_per_byte == 0.0
        assert fb8.driver.resync_delay == 0.06
    with open_framebuffer("fb8", simulated=True, baud=9600) as fb8:
        assert isinstance(fb8.driver, Fb8Driver)
        assert fb8.driver.transport.timeout == 1.0 and fb8.driver.seconds_per_byte == 10 / 9600
    timing = Timing(usb_timeout=0.2, comtal_resync_delay=0.05, reconnect_timeout=0.5)
    with open_framebuffer("comtal", simulated=True, timing=timing) as comtal:
        assert isinstance(comtal.driver, ComtalDriver)
        assert comtal.driver.transport.timeout == 0.2
        assert (comtal.driver.resync_delay, comtal.driver.reconnect_timeout) == (0.05, 0.5)


def test_hardware_that_is_not_there_leaves_nothing_open() -> None:
    with pytest.raises(DeviceError, match="/dev/nonexistent"):
        open_framebuffer("fb8", port="/dev/nonexistent")
    with pytest.raises(DeviceError, match="usb 1234:5678"):
        open_framebuffer("comtal", usb="1234:5678")
    with pytest.raises(ValueError, match="needs its serial port"):
        open_framebuffer("fb8")
    with pytest.raises(ValueError, match="expected one of comtal, fb8"):
        open_framebuffer("vga", simulated=True)

"""Under injected faults a load either completes bit-exact or fails with a
clear message: never is a wrong picture reported as loaded."""

from __future__ import annotations

import random
from collections.abc import Iterator

import numpy as np
import pytest

from devices.comtal import PRODUCT_ID, VENDOR_ID, ComtalDriver
from devices.errors import DeviceError, LoadFailed
from devices.fb8 import Fb8Driver
from devices.serial_transport import SerialTransport
from devices.sim.comtal import ComtalSimulator
from devices.sim.faults import Faults
from devices.sim.fb8 import PtyServer
from devices.sim.usb_backend import SimulatedUsbBackend
from devices.usb_transport import UsbTransport

FAULT_KINDS = (
    "drop_byte",
    "corrupt_byte",
    "lose_reply",
    "ignore_command",
    "busy",
    "disconnect",
    "power_cycle",
)


def random_faults(chooser: random.Random, seed: int) -> Faults:
    """One to three kinds of fault at random rates (line faults per byte)."""
    rates: dict[str, float] = {}
    for kind in chooser.sample(FAULT_KINDS, chooser.randint(1, 3)):
        per_byte = kind in ("drop_byte", "corrupt_byte")
        rates[kind] = chooser.uniform(0, 2e-4 if per_byte else 0.08)
    return Faults(seed=seed, outage=0.15, **rates)


@pytest.fixture
def fb8_line() -> Iterator[tuple[Fb8Driver, PtyServer]]:
    with PtyServer() as server, SerialTransport(server.port, baudrate=115200, timeout=0.08) as line:
        yield Fb8Driver(line, resync_delay=0.06), server


def test_200_fb8_loads_under_random_faults(fb8_line: tuple[Fb8Driver, PtyServer]) -> None:
    driver, server = fb8_line
    chooser = random.Random(1984)
    outcomes = {"loaded": 0, "failed": 0}
    for trial in range(200):
        generator = np.random.default_rng(trial)
        rows, columns = generator.integers(8, 48, 2)
        x, y = generator.integers(0, 512 - 48, 2)
        # Flat patches and noise, so that both RUNS and PIXELS are sent.
        plane = generator.integers(0, 256, (rows, columns)).astype(np.uint8)
        plane[: rows // 2] = plane[0, 0]
        table = generator.integers(0, 256, (256, 3)).astype(np.uint8)
        server.device.faults = random_faults(chooser, trial)
        try:
            driver.load_indexed(plane, table, int(x), int(y))
        except DeviceError as error:
            message = str(error)
            assert message.startswith("fb8 /dev/") and (
                "not answering" in message or "does not show it" in message
            ), message
            outcomes["failed"] += 1
            continue
        finally:
            server.device.faults = Faults()
        # Reported loaded: the device really shows it.
        shown = server.device.memory[y : y + rows, x : x + columns]
        assert np.array_equal(shown, plane), f"trial {trial}: a wrong picture reported as loaded"
        assert np.array_equal(server.device.lut, table), (
            f"trial {trial}: a wrong table reported as loaded"
        )
        assert not server.device.lost
        outcomes["loaded"] += 1
    assert driver.resent > 100, "the faults were exercised"
    assert outcomes["loaded"] >= 150, outcomes


@pytest.mark.parametrize("kind", FAULT_KINDS)
def test_each_fault_alone_is_survived(kind: str, fb8_line: tuple[Fb8Driver, PtyServer]) -> None:
    driver, server = fb8_line
    generator = np.random.default_rng(5)
    plane = generator.integers(0, 256, (40, 100)).astype(np.uint8)
    rate = 3e-4 if kind in ("drop_byte", "corrupt_byte") else 0.08
    # Loads until one that met the fault has been verified. A power cycle
    # can cost all three loads of one try: that try must then say so.
    for seed in range(30):
        table = generator.integers(0, 256, (256, 3)).astype(np.uint8)
        faults = Faults(seed=seed, outage=0.15, **{kind: rate})
        server.device.faults = faults
        try:
            driver.load_indexed(plane, table, 7, 9)
        except LoadFailed as error:
            assert kind == "power_cycle" and "does not show it" in str(error), str(error)
            continue
        finally:
            server.device.faults = Faults()
        assert np.array_equal(server.device.memory[9:49, 7:107], plane)
        assert np.array_equal(server.device.lut, table)
        if faults.injected:
            break
    else:
        pytest.fail("no load that met the fault was verified")
    assert np.array_equal(driver.read_back(7, 9, 40, 100), plane)


def test_a_dead_line_fails_with_the_state_said(fb8_line: tuple[Fb8Driver, PtyServer]) -> None:
    driver, server = fb8_line
    server.device.faults = Faults(ignore_command=1.0)
    with pytest.raises(
        DeviceError, match=r"no valid reply to IDENT after 6 tries .* not answering"
    ):
        driver.load_indexed(np.zeros((4, 4), np.uint8), np.zeros((256, 3), np.uint8))
    # Power lost at every command: the load can never be verified.
    server.device.faults = Faults(power_cycle=0.5, seed=2)
    with pytest.raises(DeviceError) as caught:
        driver.load_indexed(np.ones((4, 4), np.uint8), np.zeros((256, 3), np.uint8))
    assert "does not show it" in str(caught.value) or "not answering" in str(caught.value)


def test_comtal_loads_under_random_faults() -> None:
    device = ComtalSimulator()
    backend = SimulatedUsbBackend(device)
    chooser = random.Random(7)
    loaded = 0
    with UsbTransport(VENDOR_ID, PRODUCT_ID, backend=backend, timeout=0.1) as usb:
        driver = ComtalDriver(usb, resync_delay=0.05)
        for trial in range(40):
            plane = np.random.default_rng(trial).integers(0, 256, (512, 512)).astype(np.uint8)
            plane[:300] = trial
            faults = random_faults(chooser, trial)
            # Per-byte rates are per byte of 262,144-byte messages here.
            faults.drop_byte /= 100
            faults.corrupt_byte /= 100
            device.faults = faults
            try:
                driver.show_grey(plane)
            except DeviceError as error:
                assert "not answering" in str(error) or "does not show it" in str(error), str(error)
                continue
            finally:
                device.faults = Faults()
                device.absent_until = 0.0
            video = device.video()
            assert all(np.array_equal(video[..., gun], plane) for gun in range(3)), f"trial {trial}"
            loaded += 1
    assert loaded >= 30
    assert driver.resent > 10


def test_comtal_comes_back_after_a_disconnect() -> None:
    device = ComtalSimulator()
    backend = SimulatedUsbBackend(device)
    with UsbTransport(VENDOR_ID, PRODUCT_ID, backend=backend, timeout=0.1) as usb:
        driver = ComtalDriver(usb, resync_delay=0.05)
        driver.reset()
        device.faults = Faults(disconnect=1.0, outage=0.2)
        plane = np.full((512, 512), 77, dtype=np.uint8)
        with pytest.raises(DeviceError):
            driver.show_grey(plane)
        device.faults = Faults()
        device.absent_until = 0.0
        driver.show_grey(plane)
        assert np.array_equal(device.video()[..., 1], plane)


@pytest.mark.parametrize("kind", ["drop_byte", "corrupt_byte"])
def test_a_noisy_line_loads_in_smaller_blocks(
    kind: str, fb8_line: tuple[Fb8Driver, PtyServer]
) -> None:
    """Per-byte noise at rates where a whole 4096-pixel block almost never
    arrives intact (1 - (1 - p)^4100 is 0.6 to 0.998): every load still
    completes, verified, because a block that keeps failing is halved."""
    driver, server = fb8_line
    chooser = np.random.default_rng(2026 + len(kind))
    for trial in range(6):
        rate = float(chooser.uniform(2e-4, 1.5e-3))
        rows, columns = (int(n) for n in chooser.integers(20, 80, 2))
        plane = chooser.integers(0, 256, (rows, columns)).astype(np.uint8)
        table = chooser.integers(0, 256, (256, 3)).astype(np.uint8)
        server.device.faults = Faults(seed=trial, **{kind: rate})
        try:
            driver.load_indexed(plane, table, 3, 5)
        finally:
            server.device.faults = Faults()
        assert np.array_equal(server.device.memory[5 : 5 + rows, 3 : 3 + columns], plane), (
            f"trial {trial}, {kind} = {rate:.2g}"
        )
        assert np.array_equal(server.device.lut, table)


def test_a_noisy_usb_line_loads_in_smaller_messages() -> None:
    """The Comtal's 262,144-byte PIXELS messages under per-byte noise at
    which a whole one almost never arrives intact (e^-2.6 to e^-10): each
    load completes, verified, in halved messages."""
    device = ComtalSimulator()
    backend = SimulatedUsbBackend(device)
    chooser = np.random.default_rng(1985)
    with UsbTransport(VENDOR_ID, PRODUCT_ID, backend=backend, timeout=0.1) as usb:
        driver = ComtalDriver(usb, resync_delay=0.01)
        for trial in range(3):
            plane = chooser.integers(0, 256, (512, 512)).astype(np.uint8)
            kind = ("drop_byte", "corrupt_byte")[trial % 2]
            device.faults = Faults(seed=trial, **{kind: float(chooser.uniform(1e-5, 4e-5))})
            try:
                driver.show_grey(plane)
            finally:
                device.faults = Faults()
            video = device.video()
            assert all(np.array_equal(video[..., gun], plane) for gun in range(3)), trial

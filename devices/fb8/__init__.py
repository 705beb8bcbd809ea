"""The 8-bit CLUT frame buffer on a serial line (docs/protocols/fb8.md)."""

from devices.fb8.driver import Fb8Driver
from devices.fb8.protocol import HEIGHT, WIDTH

__all__ = ["HEIGHT", "WIDTH", "Fb8Driver"]

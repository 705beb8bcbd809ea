"""Transfer curves: device code values to relative light and back.

Encoding through the inverse of the device's curve is the compensation
Catmull describes (report section 2.3): the code sent is the one whose
light is the linear value wanted.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Transfer:
    """How a channel's code value ``v`` in [0, 1] becomes light.

    ``kind`` is ``"gamma"`` (``v ** gamma``), ``"srgb"`` (IEC 61966-2-1) or
    ``"table"`` (``table[i]`` is the light at ``v = i / (len - 1)``, linear
    in between). The light is relative: 0 at code 0, 1 at full code; the
    profile's black level is added on top of it by the device.
    """

    kind: str
    gamma: float = 1.0
    table: tuple[float, ...] = ()

    def to_json(self) -> dict[str, Any]:
        if self.kind == "gamma":
            return {"kind": "gamma", "gamma": self.gamma}
        if self.kind == "table":
            return {"kind": "table", "table": list(self.table)}
        return {"kind": self.kind}


def quantize(codes: np.ndarray, bits: int) -> np.ndarray:
    """Code values in [0, 1] as integers of ``bits`` bits (uint8 or uint16)."""
    top = (1 << bits) - 1
    dtype = np.uint8 if bits <= 8 else np.uint16
    result: np.ndarray = np.round(np.clip(codes, 0.0, 1.0) * top).astype(dtype)
    return result


def dequantize(codes: np.ndarray, bits: int) -> np.ndarray:
    """Integer code values of ``bits`` bits as fractions of full code, in
    [0, 1] (what :func:`quantize` rounded).

    Examples
    --------
    >>> import numpy as np
    >>> dequantize(np.array([0, 51, 255], np.uint8), 8).tolist()
    [0.0, 0.2, 1.0]
    """
    result: np.ndarray = np.asarray(codes, dtype=float) / ((1 << bits) - 1)
    return result


def decode(codes: np.ndarray, transfer: Transfer) -> np.ndarray:
    """Relative light (0 to 1) of code values in [0, 1]."""
    return np.asarray(_decode(np.clip(np.asarray(codes, dtype=float), 0.0, 1.0), transfer))


def _decode(codes: np.ndarray, transfer: Transfer) -> Any:
    if transfer.kind == "gamma":
        return np.power(codes, transfer.gamma)
    if transfer.kind == "srgb":
        return np.where(codes <= 0.04045, codes / 12.92, np.power((codes + 0.055) / 1.055, 2.4))
    grid = np.linspace(0.0, 1.0, len(transfer.table))
    return np.interp(codes, grid, np.asarray(transfer.table))


def encode(light: np.ndarray, transfer: Transfer) -> np.ndarray:
    """Code values in [0, 1] whose light is ``light`` (relative, clipped
    to [0, 1] first: callers map the gamut before this)."""
    return np.asarray(_encode(np.clip(np.asarray(light, dtype=float), 0.0, 1.0), transfer))


def _encode(light: np.ndarray, transfer: Transfer) -> Any:
    if transfer.kind == "gamma":
        return np.power(light, 1.0 / transfer.gamma)
    if transfer.kind == "srgb":
        return np.where(
            light <= 0.0031308,
            12.92 * light,
            1.055 * np.power(np.maximum(light, 0.0031308), 1 / 2.4) - 0.055,
        )
    grid = np.linspace(0.0, 1.0, len(transfer.table))
    return np.interp(light, np.asarray(transfer.table), grid)


def encode_channels(light: np.ndarray, transfers: Sequence[Transfer]) -> np.ndarray:
    """Each channel of ``(..., 3)`` light through its own inverse curve
    (``transfers``: red, green, blue)."""
    return _each_channel(encode, light, transfers)


def decode_channels(codes: np.ndarray, transfers: Sequence[Transfer]) -> np.ndarray:
    """Each channel of ``(..., 3)`` code values through its own curve
    (``transfers``: red, green, blue)."""
    return _each_channel(decode, codes, transfers)


def _each_channel(
    curve: Callable[[np.ndarray, Transfer], np.ndarray],
    values: np.ndarray,
    transfers: Sequence[Transfer],
) -> np.ndarray:
    out = np.empty(np.shape(values), dtype=float)
    for channel, transfer in enumerate(transfers):
        out[..., channel] = curve(values[..., channel], transfer)
    return out


@lru_cache(maxsize=64)
def code_thresholds(transfer: Transfer, bits: int) -> np.ndarray:
    """For codes 1 to ``2**bits - 1``, the least light in [0, 1] that
    encodes to that code or more: the code of any light is then the number
    of thresholds at or below it, exactly as ``encode`` and rounding give
    it, since both are monotonic. Found by bisecting the binary
    representations of floats (which order them) from a bracket a few
    floats either side of where the curve itself puts each code's start,
    or, where rounding leaves it outside, from all of [0, 1]: 16 bits in
    10-30 ms rather than 130-180 ms."""
    top = (1 << bits) - 1
    wanted = np.arange(1, top + 1)

    def codes(bits_of_light: np.ndarray) -> np.ndarray:
        return quantize(encode(bits_of_light.view(np.float64), transfer), bits)

    zero, one = np.int64(0), np.float64(1.0).view(np.int64)
    # Every curve takes light 0 to code 0 and light 1 to the top code, so
    # each code's threshold lies between them.
    ends = codes(np.array([zero, one]))
    if ends[0] != 0 or ends[1] != top:
        raise ValueError(f"the {transfer.kind} curve does not span codes 0 to {top}")
    guess = np.ascontiguousarray(decode((wanted - 0.5) / top, transfer)).view(np.int64)
    low = np.clip(guess - 64, zero, one)
    high = np.clip(guess + 64, zero, one)
    outside = (codes(low) >= wanted) | (codes(high) < wanted)
    low[outside], high[outside] = zero, one
    while np.any(high - low > 1):
        middle = low + (high - low) // 2
        reaches = codes(middle) >= wanted
        high = np.where(reaches, middle, high)
        low = np.where(reaches, low, middle)
    thresholds: np.ndarray = high.view(np.float64)
    thresholds.flags.writeable = False  # shared by every caller, through the cache
    return thresholds

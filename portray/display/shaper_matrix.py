"""Shaper-and-matrix profiles: a device whose light is its primaries at
the drive of a per-channel transfer curve, lifted onto its black level
(displays). Encoding is the whole of ``portray._core.device_codes``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from portray.display.gamut import DisplayOptions, check_methods
from portray.display.profile import DeviceProfile
from portray.display.transfer import code_thresholds, decode_channels


@dataclass(frozen=True)
class ShaperMatrixProfile(DeviceProfile):
    """A device whose light is a 3 x 3 matrix of per-channel curves:
    primaries, white, black level, transfer curves (see
    :class:`DeviceProfile` for the attributes).

    Examples
    --------
    >>> import numpy as np
    >>> from portray.display import ShaperMatrixProfile, Transfer
    >>> linear = Transfer("gamma", gamma=1.0)
    >>> profile = ShaperMatrixProfile(
    ...     "rec709-linear",
    ...     ((0.64, 0.33), (0.30, 0.60), (0.15, 0.06)),
    ...     (0.3127, 0.3290),
    ...     (linear, linear, linear),
    ... )
    >>> profile.shown_xyz(np.array([1.0, 1.0, 1.0])).round(4).tolist()
    [0.9505, 1.0, 1.0891]
    """

    def device_codes(
        self, xyz: np.ndarray, scene_white: np.ndarray, options: DisplayOptions, bits: int
    ) -> np.ndarray:
        """What ``quantize(encode_channels(xyz_to_device_linear(...)), bits)``
        gives, bit for bit, from ``portray._core.device_codes``: the same
        arithmetic in one pass, and each curve's inverse as a search among
        the linear values where its codes begin. spotlit's 512 x 512 render
        takes 7 ms against 44 ms in 8 bits (most of them the power function)
        and 12 ms against 52 ms in 16; the same picture tiled to
        4096 x 4096, 0.46 s and 0.66 s against 3.2 s and 3.1 s."""
        from portray import _core

        check_methods(options.gamut, options.highlights)
        values = np.ascontiguousarray(xyz, dtype=np.float32 if xyz.dtype == np.float32 else float)
        matrix = self.xyz_to_device_matrix(scene_white)
        codes = _core.device_codes(
            values.tobytes(),
            values.itemsize,
            [float(value) for value in matrix.ravel()],
            [float(value) for value in self.rgb_to_xyz_matrix()[1]],
            options.gamut,
            options.highlights,
            [code_thresholds(transfer, bits).tobytes() for transfer in self.transfers],
            bits,
        )
        dtype = np.uint8 if bits <= 8 else np.uint16
        return np.frombuffer(codes, dtype=dtype).reshape(values.shape)

    def shown_xyz(self, codes: np.ndarray) -> np.ndarray:
        """Each channel's light through its curve, lifted onto the black
        level, through the matrix."""
        light = decode_channels(codes, self.transfers)
        emitted = self.black_level + (1.0 - self.black_level) * light
        result: np.ndarray = emitted @ self.rgb_to_xyz_matrix().T
        return result

    def decoded_xyz(self, codes: np.ndarray) -> np.ndarray:
        """Each channel's light through its curve, through the matrix (the
        black level left out, as encoding leaves it out)."""
        result: np.ndarray = decode_channels(codes, self.transfers) @ self.rgb_to_xyz_matrix().T
        return result

    def model_fields(self) -> dict[str, Any]:
        """None: the shared fields are the whole model."""
        return {}

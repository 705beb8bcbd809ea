"""Profile files: versioned JSON (``docs/display.md`` describes every
field), shipped in ``portray/data/profiles`` or the user's. A document
with a ``table`` field is a :class:`~portray.display.table.TableProfile`,
one without a :class:`~portray.display.shaper_matrix.ShaperMatrixProfile`.
Unknown fields are errors, so a typing mistake never silently falls back
to a default.

Examples
--------
>>> from portray.display import load_profile
>>> type(load_profile("srgb")).__name__
'ShaperMatrixProfile'
"""

from __future__ import annotations

import json
import os
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from devices.framebuffer import CHANNELS
from portray.display.profile import (
    FORMAT,
    FORMAT_VERSION,
    DeviceProfile,
    Primaries,
    ProfileError,
)
from portray.display.shaper_matrix import ShaperMatrixProfile
from portray.display.table import TableProfile
from portray.display.transfer import Transfer
from portray.errors import PortrayError

if TYPE_CHECKING:
    from portray.atomic import AtomicGroup


def shipped_profiles() -> list[str]:
    """The names of the profiles shipped with portray."""
    folder = resources.files("portray").joinpath("data/profiles")
    return sorted(
        entry.name.removesuffix(".json")
        for entry in folder.iterdir()
        if entry.name.endswith(".json")
    )


def load_profile(name_or_path: str | Path) -> DeviceProfile:
    """A shipped profile by name (``srgb``, ``comtal-crt``, ``film-recorder``)
    or a profile file by path."""
    text_name = str(name_or_path)
    if isinstance(name_or_path, str) and text_name in shipped_profiles():
        resource = resources.files("portray").joinpath(f"data/profiles/{text_name}.json")
        return parse_profile(resource.read_text(encoding="utf-8"), f"shipped profile {text_name}")
    path = Path(name_or_path)
    # os.path.exists, unlike Path.exists, answers False for a name the
    # system cannot even look up (too long, not UTF-8).
    if not os.path.exists(path):
        raise ProfileError(
            f"{text_name}: no such profile: neither a shipped one ("
            + ", ".join(shipped_profiles())
            + ") nor a file"
        )
    return read_profile(path)


def read_profile(path: Path) -> DeviceProfile:
    """Reads a profile file."""
    from portray.inputs import read_input_text

    try:
        text = read_input_text(path, "the profile")
    except PortrayError as error:
        raise ProfileError(str(error)) from None
    return parse_profile(text, str(path))


def write_profile(path: Path, profile: DeviceProfile, group: AtomicGroup | None = None) -> None:
    """Writes a profile file through :mod:`portray.atomic`, alone or as one
    file of ``group``."""
    from portray.atomic import write_text_atomically

    write_text_atomically(path, json.dumps(profile.to_json(), indent=2) + "\n", group)


def parse_profile(text: str, where: str) -> DeviceProfile:
    """A profile from JSON text; ``where`` names it in error messages."""
    try:
        document = json.loads(text)
    except json.JSONDecodeError as error:
        raise ProfileError(
            f"{where}:{error.lineno}:{error.colno}: not valid JSON: {error.msg}"
        ) from None
    reader = _Reader(where)
    return reader.profile(document)


class _Reader:
    """Checks a profile document field by field, naming the field at fault."""

    KEYS: ClassVar[set[str]] = {
        "format",
        "version",
        "name",
        "description",
        "source",
        "placeholder",
        "primaries",
        "primary_spectra",
        "white",
        "black_level",
        "bits",
        "transfer",
        "table",
        "calibration",
    }

    def __init__(self, where: str) -> None:
        self.where = where

    def fail(self, key: str, problem: str) -> ProfileError:
        return ProfileError(f"{self.where}: {key}: {problem}")

    def profile(self, document: Any) -> DeviceProfile:
        if not isinstance(document, dict):
            raise ProfileError(f"{self.where}: expected a JSON object at the top")
        unknown = sorted(set(document) - self.KEYS)
        if unknown:
            raise self.fail(
                unknown[0], "unknown field (expected one of " + ", ".join(sorted(self.KEYS)) + ")"
            )
        if document.get("format") != FORMAT:
            raise self.fail("format", f"expected {FORMAT!r}, not {document.get('format')!r}")
        if document.get("version") != FORMAT_VERSION:
            raise self.fail(
                "version",
                f"this portray reads version {FORMAT_VERSION}, not {document.get('version')!r}",
            )
        name = self.string(document, "name", required=True)
        if "primaries" in document and "primary_spectra" in document:
            raise self.fail("primary_spectra", "give primaries or primary_spectra, not both")
        if "primaries" in document:
            primaries = self.primaries(document["primaries"])
            if "white" not in document:
                raise self.fail("white", "required with primaries")
            white = self.chromaticity(document["white"], "white")
        elif "primary_spectra" in document:
            primaries, spectral_white = self.spectra(document["primary_spectra"])
            white = (
                self.chromaticity(document["white"], "white")
                if "white" in document
                else spectral_white
            )
        else:
            raise self.fail("primaries", "required (or primary_spectra)")
        black_level = self.number(document, "black_level", 0.0)
        if not 0.0 <= black_level < 1.0:
            raise self.fail("black_level", f"expected a value in [0, 1), not {black_level}")
        bits = document.get("bits", 8)
        if not isinstance(bits, int) or isinstance(bits, bool) or bits not in (8, 10, 12, 16):
            raise self.fail("bits", f"expected 8, 10, 12 or 16, not {bits!r}")
        placeholder = document.get("placeholder", False)
        if not isinstance(placeholder, bool):
            raise self.fail("placeholder", f"expected true or false, not {placeholder!r}")
        if "transfer" not in document:
            raise self.fail("transfer", "required")
        transfers = self.transfers(document["transfer"])
        description = self.string(document, "description")
        source = self.string(document, "source")
        table = None if document.get("table") is None else self.table(document["table"])
        shaper = ShaperMatrixProfile(
            name=name,
            primaries=primaries,
            white=white,
            transfers=transfers,
            black_level=black_level,
            bits=bits,
            description=description,
            source=source,
            placeholder=placeholder,
            extra=self.calibration(document.get("calibration")),
        )
        try:
            shaper.rgb_to_xyz_matrix()
        except np.linalg.LinAlgError:
            raise self.fail("primaries", "the three primaries lie on one line") from None
        if table is None:
            return shaper
        return TableProfile.from_shaper(shaper, table_size=table[0], table_xyz=table[1])

    def calibration(self, value: Any) -> dict[str, Any]:
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise self.fail("calibration", "expected an object (the session's record)")
        return {"calibration": value}

    def table(self, value: Any) -> tuple[int, tuple[float, ...]]:
        if not isinstance(value, dict) or set(value) != {"size", "xyz"}:
            raise self.fail("table", "expected an object with size and xyz")
        size = value["size"]
        if isinstance(size, bool) or not isinstance(size, int) or not 2 <= size <= 65:
            raise self.fail("table.size", f"expected a whole number from 2 to 65, not {size!r}")
        try:
            xyz = np.asarray(value["xyz"], dtype=float)
        except (TypeError, ValueError):
            raise self.fail("table.xyz", "expected a list of numbers") from None
        if xyz.shape != (3 * size**3,) or not np.all(np.isfinite(xyz)) or np.any(xyz < 0):
            raise self.fail("table.xyz", f"expected {3 * size**3} finite, non-negative numbers")
        return size, tuple(float(v) for v in xyz)

    def string(self, document: dict[str, Any], key: str, required: bool = False) -> str:
        value = document.get(key, None if required else "")
        if not isinstance(value, str) or (required and not value):
            raise self.fail(
                key,
                f"expected a non-empty string, not {value!r}"
                if required
                else f"expected a string, not {value!r}",
            )
        return value

    def number(self, document: dict[str, Any], key: str, default: float) -> float:
        value = document.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
            raise self.fail(key, f"expected a number, not {value!r}")
        return float(value)

    def chromaticity(self, value: Any, key: str) -> tuple[float, float]:
        if (
            not isinstance(value, list)
            or len(value) != 2
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        ):
            raise self.fail(key, f"expected [x, y], not {value!r}")
        x, y = float(value[0]), float(value[1])
        if not (0.0 <= x <= 1.0 and 0.0 < y <= 1.0 and x + y <= 1.0):
            raise self.fail(key, f"[{x}, {y}] is not a chromaticity (x, y >= 0, y > 0, x + y <= 1)")
        return x, y

    def primaries(self, value: Any) -> Primaries:
        if not isinstance(value, dict) or set(value) != set(CHANNELS):
            raise self.fail(
                "primaries", f"expected an object with red, green and blue, not {value!r}"
            )
        red, green, blue = (self.chromaticity(value[c], f"primaries.{c}") for c in CHANNELS)
        return red, green, blue

    def spectra(self, value: Any) -> tuple[Primaries, tuple[float, float]]:
        keys = {"wavelengths_nm", *CHANNELS}
        if not isinstance(value, dict) or set(value) != keys:
            raise self.fail(
                "primary_spectra", "expected an object with wavelengths_nm, red, green, blue"
            )
        arrays = {}
        for key in keys:
            try:
                arrays[key] = np.asarray(value[key], dtype=float)
            except (TypeError, ValueError):
                raise self.fail(f"primary_spectra.{key}", "expected a list of numbers") from None
            if arrays[key].ndim != 1 or not np.all(np.isfinite(arrays[key])):
                raise self.fail(f"primary_spectra.{key}", "expected a list of finite numbers")
        wavelengths = arrays["wavelengths_nm"]
        if len(wavelengths) < 2 or not np.all(np.diff(wavelengths) > 0):
            raise self.fail("primary_spectra.wavelengths_nm", "expected increasing wavelengths")
        for channel in CHANNELS:
            if arrays[channel].shape != wavelengths.shape:
                raise self.fail(f"primary_spectra.{channel}", "expected one value per wavelength")
            if np.any(arrays[channel] < 0) or not np.any(arrays[channel] > 0):
                raise self.fail(
                    f"primary_spectra.{channel}", "expected non-negative values, not all zero"
                )
        from portray.display.colorimetry import chromaticity_of_spectrum

        xyz = [chromaticity_of_spectrum(wavelengths, arrays[c]) for c in CHANNELS]
        chromaticities = tuple(
            self.chromaticity(list(xy), f"primary_spectra.{c}")
            for (xy, _), c in zip(xyz, CHANNELS, strict=True)
        )
        white_xyz: np.ndarray = np.sum([total for _, total in xyz], axis=0)
        white = (float(white_xyz[0] / white_xyz.sum()), float(white_xyz[1] / white_xyz.sum()))
        return chromaticities, white  # type: ignore[return-value]

    def transfers(self, value: Any) -> tuple[Transfer, Transfer, Transfer]:
        if isinstance(value, dict) and set(value) == set(CHANNELS):
            red, green, blue = (self.transfer(value[c], f"transfer.{c}") for c in CHANNELS)
            return red, green, blue
        one = self.transfer(value, "transfer")
        return one, one, one

    def transfer(self, value: Any, key: str) -> Transfer:
        if not isinstance(value, dict) or "kind" not in value:
            raise self.fail(
                key, "expected an object with a kind (gamma, srgb or table), or one per channel"
            )
        kind = value["kind"]
        allowed = {"gamma": {"kind", "gamma"}, "srgb": {"kind"}, "table": {"kind", "table"}}
        if kind not in allowed:
            raise self.fail(f"{key}.kind", f"expected gamma, srgb or table, not {kind!r}")
        unknown = sorted(set(value) - allowed[kind])
        if unknown:
            raise self.fail(f"{key}.{unknown[0]}", f"unknown field for a {kind} transfer")
        if kind == "gamma":
            gamma = value.get("gamma")
            if (
                isinstance(gamma, bool)
                or not isinstance(gamma, int | float)
                or not 0.1 <= gamma <= 10
            ):
                raise self.fail(f"{key}.gamma", f"expected a number from 0.1 to 10, not {gamma!r}")
            return Transfer("gamma", gamma=float(gamma))
        if kind == "table":
            table = value.get("table")
            if not isinstance(table, list) or len(table) < 2:
                raise self.fail(f"{key}.table", "expected a list of at least 2 numbers")
            try:
                values = np.asarray(table, dtype=float)
            except (TypeError, ValueError):
                raise self.fail(f"{key}.table", "expected a list of numbers") from None
            if not np.all(np.isfinite(values)):
                raise self.fail(f"{key}.table", "expected finite numbers")
            if values[0] != 0.0 or values[-1] != 1.0:
                raise self.fail(
                    f"{key}.table", "expected relative light from 0 (code 0) to 1 (full code)"
                )
            if np.any(np.diff(values) <= 0):
                raise self.fail(
                    f"{key}.table", "expected strictly increasing values (a monotonic device)"
                )
            return Transfer("table", table=tuple(float(v) for v in values))
        return Transfer("srgb")

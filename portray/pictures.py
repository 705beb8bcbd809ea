"""Pictures in and out of every format portray handles, for ``render``,
``convert``, ``dither`` and ``mclut``.

A picture read is either scene-referred colour (float images: CIE XYZ
marked by the OpenEXR chromaticities attribute, or linear RGB with the
primaries that attribute gives, Rec. 709 when it is absent) or device code
values (8- and 16-bit images, LIBIMG files, index-plus-table pictures),
which belong to a display profile: ``--from-display``, sRGB by default.

What is written follows the output's name:

* ``.exr``: float CIE XYZ (white E), or, with an explicit display
  profile, the device's linear RGB with the profile's chromaticities;
* ``.png``, ``.jpg``: 8-bit code values, ``.tif``/``.tiff``: 16-bit;
* no suffix, or ``.red``/``.grn``/``.blu``: a LIBIMG picture (8-bit).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from portray.atomic import AtomicGroup, check_name, check_writable
from portray.display import (
    EQUAL_ENERGY_WHITE,
    DeviceProfile,
    DisplayOptions,
    ShaperMatrixProfile,
    quantize,
    xyz_to_device_codes,
    xyz_to_device_linear,
)
from portray.display.colorimetry import bradford_adaptation
from portray.display.pipeline import CHUNK_PIXELS
from portray.display.transfer import dequantize
from portray.errors import PortrayError
from portray.imageio import XYZ_CHROMATICITIES, image_stream, read_image_and_format
from portray.libimg import (
    CHANNEL_SUFFIXES,
    channel_paths,
    checked_channel_paths,
    libimg_stem,
    libimg_stream,
    read_libimg,
)

FLOAT_SUFFIXES = (".exr", ".hdr")
EIGHT_BIT_SUFFIXES = (".png", ".jpg", ".jpeg")
SIXTEEN_BIT_SUFFIXES = (".tif", ".tiff")
DEFAULT_OPTIONS = DisplayOptions()
REC709_CHROMATICITIES = (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290)


@dataclass(frozen=True)
class Picture:
    """Scene colour (``xyz`` relative to ``white``, Y = 1 for white) or
    device ``codes`` of ``bits`` bits for ``profile``; never both."""

    xyz: np.ndarray | None = None
    white: np.ndarray = field(default_factory=lambda: EQUAL_ENERGY_WHITE.copy())
    codes: np.ndarray | None = None
    bits: int = 8
    profile: DeviceProfile | None = None
    attributes: dict[str, Any] | None = None

    def to_xyz(self) -> tuple[np.ndarray, np.ndarray]:
        """XYZ and its white; device codes are decoded through their
        profile's curves (relative light, black level excluded, the inverse
        of the black-point compensation of encoding)."""
        if self.xyz is not None:
            return self.xyz, self.white
        assert self.codes is not None and self.profile is not None
        return self.profile.decoded_xyz(dequantize(self.codes, self.bits)), self.profile.white_xyz


def is_libimg_name(path: Path) -> bool:
    """Whether an output name means a LIBIMG picture."""
    return path.suffix == "" or path.suffix in CHANNEL_SUFFIXES


def read_picture(path: Path, source_display: DeviceProfile) -> Picture:
    """Reads any picture; code values are taken as ``source_display``'s."""
    from portray.inputs import checked_input, checked_name

    path = checked_name(path, "a picture")
    if path.suffix in CHANNEL_SUFFIXES or (
        path.suffix == "" and os.path.exists(channel_paths(path)[0])
    ):
        return Picture(codes=read_libimg(libimg_stem(path)), bits=8, profile=source_display)
    if path.suffix in (".idx", ".clut"):
        from portray.palette import read_indexed

        return Picture(codes=read_indexed(path).to_rgb(), bits=8, profile=source_display)
    pixels, attributes, format_name = read_image_and_format(checked_input(path, "the picture"))
    if pixels.shape[2] < 3:
        pixels = np.repeat(pixels[..., :1], 3, axis=2)
    pixels = pixels[..., :3]
    if format_name in ("float", "half", "double"):
        if not np.all(np.isfinite(pixels)):
            raise PortrayError(f"{path}: the image holds NaN or infinite values")
        chromaticities = tuple(attributes.get("chromaticities", REC709_CHROMATICITIES))
        if np.allclose(chromaticities, XYZ_CHROMATICITIES, atol=1e-6):
            return Picture(
                xyz=pixels.astype(float), white=EQUAL_ENERGY_WHITE, attributes=attributes
            )
        profile = linear_profile(chromaticities, str(path))
        xyz = pixels.astype(float) @ profile.rgb_to_xyz_matrix().T
        return Picture(xyz=xyz, white=profile.white_xyz, attributes=attributes)
    bits = 16 if format_name in ("uint16", "int16") else 8
    scale = (1 << bits) - 1
    codes = np.round(np.clip(pixels, 0.0, 1.0) * scale).astype(
        np.uint16 if bits == 16 else np.uint8
    )
    return Picture(codes=codes, bits=bits, profile=source_display, attributes=attributes)


def linear_profile(chromaticities: tuple[float, ...], where: str) -> ShaperMatrixProfile:
    """The linear RGB a float file's ``chromaticities`` describe, as a profile."""
    from portray.display import Transfer

    values = [float(v) for v in chromaticities]
    if len(values) != 8:
        raise PortrayError(f"{where}: a chromaticities attribute has 8 numbers, not {len(values)}")
    transfer = Transfer("gamma", gamma=1.0)
    try:
        profile = ShaperMatrixProfile(
            name="linear",
            primaries=((values[0], values[1]), (values[2], values[3]), (values[4], values[5])),
            white=(values[6], values[7]),
            transfers=(transfer, transfer, transfer),
        )
        profile.rgb_to_xyz_matrix()
    except (np.linalg.LinAlgError, ZeroDivisionError):
        raise PortrayError(
            f"{where}: its chromaticities attribute is not a usable RGB space"
        ) from None
    return profile


def output_bits(path: Path) -> int:
    """Bits per channel an output of this name holds (0 for float)."""
    suffix = path.suffix.lower()
    if suffix in FLOAT_SUFFIXES:
        return 0
    if suffix in SIXTEEN_BIT_SUFFIXES:
        return 16
    return 8


def check_output_name(path: Path) -> None:
    """Refuses an output name whose format portray does not write."""
    suffix = path.suffix.lower()
    known = FLOAT_SUFFIXES + EIGHT_BIT_SUFFIXES + SIXTEEN_BIT_SUFFIXES
    if not (is_libimg_name(path) or suffix in known):
        raise PortrayError(
            f"{path}: cannot write {suffix!r} files: expected .exr, .png, .jpg, .tif, or a name "
            "without a suffix (LIBIMG .red/.grn/.blu files)"
        )


def check_output(output: str | Path) -> list[Path]:
    """The check before long work: a usable name (as typed: a trailing slash
    is a folder), a format portray writes (:func:`check_output_name`), and
    every file the output is (three for LIBIMG) passes
    :func:`portray.atomic.check_writable`. Returns those files."""
    path = check_name(output)
    check_output_name(path)
    files = list(checked_channel_paths(path)) if is_libimg_name(path) else [path]
    for file in files:
        check_writable(file)
    return files


def write_picture(
    path: Path,
    picture: Picture,
    profile: DeviceProfile,
    explicit_display: bool,
    options: DisplayOptions = DEFAULT_OPTIONS,
    run_length: bool = False,
    attributes: dict[str, Any] | None = None,
    group: AtomicGroup | None = None,
) -> list[Path]:
    """Writes ``picture`` for ``profile``; returns the files written. With
    ``group`` the files land with that group's (:mod:`portray.atomic`)."""
    check_output_name(path)
    if picture.xyz is not None or output_bits(path) == 0:
        xyz, white = picture.to_xyz()
        height, width = xyz.shape[:2]
        rows = max(1, CHUNK_PIXELS // max(width, 1))
        bands = (xyz[top : top + rows] for top in range(0, height, rows))
        return write_xyz_bands(
            path,
            bands,
            (width, height),
            white,
            profile,
            explicit_display,
            options,
            run_length,
            attributes,
            group,
        )
    codes = device_codes(picture, profile, options, output_bits(path))
    height, width = codes.shape[:2]
    return write_code_bands(
        path, [codes], (width, height), profile, options, run_length, attributes, group
    )


def write_xyz_bands(
    path: Path,
    bands: Iterable[np.ndarray],
    size: tuple[int, int],
    white: np.ndarray,
    profile: DeviceProfile,
    explicit_display: bool,
    options: DisplayOptions = DEFAULT_OPTIONS,
    run_length: bool = False,
    attributes: dict[str, Any] | None = None,
    group: AtomicGroup | None = None,
) -> list[Path]:
    """Writes a picture of ``size`` ``(width, height)`` that comes as
    ``bands``, ``(rows, width, 3)`` scene XYZ relative to ``white`` from
    the top (a :class:`portray.rendering.BandedRender`, say), as
    :func:`write_picture` writes it whole: the same file, byte for byte,
    with a band or two in memory. Each band goes through the display
    pipeline and into the file as it comes; every step of the pipeline is
    per pixel (device codes, gamut and highlight mapping: nothing is taken
    from the whole picture's statistics), so bands give the numbers the
    whole picture does. A failure before the last band, the bands' own
    included, leaves nothing at the destination.

    Examples
    --------
    >>> import tempfile
    >>> from portray.display import load_profile
    >>> path = Path(tempfile.mkdtemp()) / "grey.png"
    >>> bands = [np.full((2, 4, 3), 0.18), np.full((1, 4, 3), 0.18)]
    >>> srgb = load_profile("srgb")
    >>> write_xyz_bands(path, bands, (4, 3), EQUAL_ENERGY_WHITE, srgb, False) == [path]
    True
    """
    check_output_name(path)
    attributes = dict(attributes or {})
    if path.suffix.lower() in FLOAT_SUFFIXES:
        if explicit_display:
            primaries = [v for xy in profile.primaries for v in xy]
            attributes["portray:display"] = f"{profile.describe()}, linear, {options.describe()}"
            attributes = {"chromaticities": (*primaries, *profile.white), **attributes}

            def linear(xyz: np.ndarray) -> np.ndarray:
                converted = xyz_to_device_linear(xyz, profile, white, options)
                return converted.astype(np.float32)

            _write_bands(path, bands, size, np.float32, linear, attributes, group)
        else:
            # XYZ files are relative to equal-energy white, like renders.
            # In float32, and not at all for a render's own white.
            adaptation = bradford_adaptation(white, EQUAL_ENERGY_WHITE)
            same = np.allclose(adaptation, np.eye(3), rtol=0.0, atol=1e-12)

            def adapted(xyz: np.ndarray) -> np.ndarray:
                xyz = np.asarray(xyz, dtype=np.float32)
                return xyz if same else _adapted_float32(xyz, adaptation)

            attributes = {"chromaticities": XYZ_CHROMATICITIES, **attributes}
            _write_bands(path, bands, size, np.float32, adapted, attributes, group)
        return [path]
    bits = output_bits(path)
    coded = (xyz_to_device_codes(band, profile, white, options, bits) for band in bands)
    return write_code_bands(path, coded, size, profile, options, run_length, attributes, group)


def write_code_bands(
    path: Path,
    bands: Iterable[np.ndarray],
    size: tuple[int, int],
    profile: DeviceProfile,
    options: DisplayOptions = DEFAULT_OPTIONS,
    run_length: bool = False,
    attributes: dict[str, Any] | None = None,
    group: AtomicGroup | None = None,
) -> list[Path]:
    """Writes a picture of ``size`` that comes as ``bands`` of ``profile``'s
    device codes (uint8, or uint16 for a 16-bit file), from the top: a
    LIBIMG picture, or an image file whose metadata names the display."""
    width, height = size
    if is_libimg_name(path):
        with libimg_stream(path, width, height, run_length, group) as pictured:
            for band in bands:
                pictured.write(band)
        return list(pictured.paths)
    attributes = dict(attributes or {})
    attributes["portray:display"] = f"{profile.describe()}, {options.describe()}"
    dtype = np.uint8 if output_bits(path) <= 8 else np.uint16
    _write_bands(path, bands, size, dtype, lambda codes: codes, attributes, group)
    return [path]


def _write_bands(
    path: Path,
    bands: Iterable[np.ndarray],
    size: tuple[int, int],
    dtype: type[np.generic],
    convert: Callable[[np.ndarray], np.ndarray],
    attributes: dict[str, Any],
    group: AtomicGroup | None,
) -> None:
    width, height = size
    with image_stream(path, width, height, 3, dtype, attributes, group) as image:
        for band in bands:
            image.write(convert(band))


def _adapted_float32(xyz: np.ndarray, adaptation: np.ndarray) -> np.ndarray:
    """``xyz @ adaptation.T`` in float32, never infinite: a render saturates
    its brightest samples at float32's largest value, which the adaptation
    may scale past it; those rows are worked out again in float64 and
    saturated there."""
    with np.errstate(over="ignore", invalid="ignore"):
        adapted: np.ndarray = xyz @ adaptation.T.astype(np.float32)
    if np.isfinite(adapted).all():
        return adapted
    largest = float(np.finfo(np.float32).max)
    flat_in, flat_out = xyz.reshape(-1, 3), adapted.reshape(-1, 3)
    rows = np.flatnonzero(~np.isfinite(flat_out).all(axis=1))
    exact = flat_in[rows].astype(np.float64) @ adaptation.T
    flat_out[rows] = np.clip(np.nan_to_num(exact, nan=0.0), -largest, largest)
    return adapted


def device_codes(
    picture: Picture, profile: DeviceProfile, options: DisplayOptions, bits: int = 8
) -> np.ndarray:
    """The picture as ``bits``-bit code values for ``profile``; codes that
    are already this profile's are kept exactly (only rescaled in depth)."""
    if picture.codes is not None and picture.profile == profile:
        if picture.bits == bits:
            return picture.codes
        scaled = picture.codes.astype(float) / ((1 << picture.bits) - 1)
        return quantize(scaled, bits)
    xyz, white = picture.to_xyz()
    return xyz_to_device_codes(xyz, profile, white, options, bits)


__all__ = [
    "Picture",
    "check_output",
    "check_output_name",
    "device_codes",
    "is_libimg_name",
    "output_bits",
    "read_picture",
    "write_code_bands",
    "write_picture",
    "write_xyz_bands",
]

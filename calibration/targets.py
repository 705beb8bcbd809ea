"""Calibration targets: 512 x 512 pictures of device code values (what the
frame buffer shows) with an ArUco marker in each corner for geometry and
square patches with gaps between them, and the layout saved beside them so
that measurement never guesses (docs/calibration.md).

The patch sets: per-channel ramps (17 steps each), a neutral wedge (17
steps), primaries and secondaries with black and white, a few hundred
colours spread through the device cube for fitting (a Halton sequence),
and a separate verification set the fit never sees (given by the caller,
e.g. the 24 ColorChecker colours in the device's code values).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

SIDE = 512
MARKER = 48  # marker side in target pixels
QUIET = 8  # white border around each marker
PATCH = 18
GAP = 4
RAMP_STEPS = 17
LAYOUT_FORMAT = "portray-calibration-target"
LAYOUT_VERSION = 1
MARKER_DICTIONARY = "DICT_4X4_50"


@dataclass(frozen=True)
class Patch:
    """A patch: its top-left corner and side in target pixels, the code
    values shown, and the set it belongs to."""

    x: int
    y: int
    size: int
    rgb: tuple[int, int, int]
    group: str


@dataclass(frozen=True)
class Marker:
    """An ArUco marker: its id and its four corners (top-left, top-right,
    bottom-right, bottom-left) in the pixel-centre coordinates OpenCV
    reports detections in."""

    id: int
    corners: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Sheet:
    """One target picture and its layout."""

    index: int
    markers: tuple[Marker, ...]
    patches: tuple[Patch, ...]
    background: int = 128

    def picture(self) -> np.ndarray:
        """The ``(512, 512, 3)`` uint8 picture to load into the frame buffer."""
        import cv2

        image = np.full((SIDE, SIDE, 3), self.background, dtype=np.uint8)
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, MARKER_DICTIONARY))
        for marker in self.markers:
            x0, y0 = (round(v) for v in marker.corners[0])
            image[y0 - QUIET : y0 + MARKER + QUIET, x0 - QUIET : x0 + MARKER + QUIET] = 255
            pattern = cv2.aruco.generateImageMarker(dictionary, marker.id, MARKER)
            image[y0 : y0 + MARKER, x0 : x0 + MARKER] = pattern[..., None]
        for patch in self.patches:
            image[patch.y : patch.y + patch.size, patch.x : patch.x + patch.size] = patch.rgb
        return image


def _markers(sheet: int) -> tuple[Marker, ...]:
    """Four markers in the corners; ids 4 * sheet .. 4 * sheet + 3, so that
    photographs of different sheets cannot be mistaken for each other."""
    low, high = QUIET, SIDE - QUIET - MARKER
    markers = []
    for number, (x0, y0) in enumerate([(low, low), (high, low), (high, high), (low, high)]):
        x1, y1 = x0 + MARKER - 1, y0 + MARKER - 1
        corners = ((x0, y0), (x1, y0), (x1, y1), (x0, y1))
        markers.append(Marker(4 * sheet + number, tuple((float(x), float(y)) for x, y in corners)))
    return tuple(markers)


def _slots() -> list[tuple[int, int]]:
    """Patch positions on a sheet: a grid clear of the corner markers."""
    pitch = PATCH + GAP
    reserved = QUIET * 2 + MARKER + GAP
    slots = []
    for y in range(QUIET, SIDE - QUIET - PATCH + 1, pitch):
        for x in range(QUIET, SIDE - QUIET - PATCH + 1, pitch):
            in_corner = (x < reserved or x + PATCH > SIDE - reserved) and (
                y < reserved or y + PATCH > SIDE - reserved
            )
            if not in_corner:
                slots.append((x, y))
    return slots


def _halton(count: int, base: int) -> np.ndarray:
    values = np.zeros(count)
    for index in range(count):
        fraction, value, number = 1.0, 0.0, index + 1
        while number:
            fraction /= base
            value += fraction * (number % base)
            number //= base
        values[index] = value
    return values


def patch_sets(spread: int = 300) -> list[tuple[str, tuple[int, int, int]]]:
    """The fitting patches: (group, code values)."""
    steps = np.round(np.linspace(0, 255, RAMP_STEPS)).astype(int)
    patches: list[tuple[str, tuple[int, int, int]]] = []
    for channel, name in enumerate(("red", "green", "blue")):
        for value in steps:
            levels = [0, 0, 0]
            levels[channel] = int(value)
            patches.append((f"ramp-{name}", (levels[0], levels[1], levels[2])))
    patches += [("neutral", (int(v), int(v), int(v))) for v in steps]
    for rgb in [(255, 0, 0), (0, 255, 0), (0, 0, 255), (0, 255, 255), (255, 0, 255), (255, 255, 0)]:
        patches.append(("primaries", rgb))
    points = np.stack([_halton(spread, base) for base in (2, 3, 5)], axis=1)
    for point in np.round(points * 255).astype(int):
        patches.append(("spread", (int(point[0]), int(point[1]), int(point[2]))))
    return patches


def make_target(verification: list[tuple[int, int, int]], spread: int = 300) -> list[Sheet]:
    """The sheets holding every fitting patch and the verification set."""
    return sheets_of(patch_sets(spread) + [("verification", (r, g, b)) for r, g, b in verification])


def sheets_of(wanted: list[tuple[str, tuple[int, int, int]]], first_sheet: int = 0) -> list[Sheet]:
    """Sheets holding ``(group, code values)`` patches in order, numbered
    from ``first_sheet`` (which sets their marker ids)."""
    slots = _slots()
    sheets = []
    for number, start in enumerate(range(0, len(wanted), len(slots))):
        chunk = wanted[start : start + len(slots)]
        patches = tuple(
            Patch(x, y, PATCH, rgb, group)
            for (x, y), (group, rgb) in zip(slots, chunk, strict=False)
        )
        index = first_sheet + number
        sheets.append(Sheet(index, _markers(index), patches))
    return sheets


def layout_document(sheets: list[Sheet]) -> dict[str, object]:
    """The sheets as a JSON-ready layout document."""
    return {
        "format": LAYOUT_FORMAT,
        "version": LAYOUT_VERSION,
        "side": SIDE,
        "marker_dictionary": MARKER_DICTIONARY,
        "sheets": [asdict(sheet) for sheet in sheets],
    }


def save_layout(path: Path, sheets: list[Sheet]) -> None:
    from portray.atomic import write_text_atomically

    write_text_atomically(path, json.dumps(layout_document(sheets)) + "\n")


def sheets_from_document(document: object, name: str) -> list[Sheet]:
    """The sheets of a layout document; a clear error naming ``name`` for
    anything else."""
    from portray.errors import PortrayError

    if (
        not isinstance(document, dict)
        or document.get("format") != LAYOUT_FORMAT
        or document.get("version") != LAYOUT_VERSION
    ):
        raise PortrayError(f"{name}: not a version-{LAYOUT_VERSION} portray target layout")
    try:
        sheets = []
        for sheet in document["sheets"]:
            markers = tuple(
                Marker(int(m["id"]), tuple((float(c[0]), float(c[1])) for c in m["corners"]))
                for m in sheet["markers"]
            )
            patches = tuple(
                Patch(
                    int(p["x"]),
                    int(p["y"]),
                    int(p["size"]),
                    (int(p["rgb"][0]), int(p["rgb"][1]), int(p["rgb"][2])),
                    str(p["group"]),
                )
                for p in sheet["patches"]
            )
            sheets.append(Sheet(int(sheet["index"]), markers, patches, int(sheet["background"])))
    except (KeyError, TypeError, ValueError, IndexError) as error:
        raise PortrayError(f"{name}: a malformed target layout ({error!r})") from None
    return sheets


def load_layout(path: Path) -> list[Sheet]:
    from portray.errors import PortrayError

    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise PortrayError(f"{path}: cannot read the target layout: {error}") from None
    return sheets_from_document(document, str(path))

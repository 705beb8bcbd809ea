"""Finding a target in a photograph and measuring its patches with OpenCV:
ArUco markers, a homography from the target's layout to the photograph,
and a robust mean over the central part of every patch.

OpenCV 5.x API (``cv2.aruco.ArucoDetector``; the free ``detectMarkers``
of 4.x is gone), pinned in pyproject.toml.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from calibration.targets import MARKER_DICTIONARY, Sheet
from portray.errors import PortrayError

# The share of a patch's side sampled around its centre.
SAMPLED_SHARE = 0.6
# A patch whose robust spread (in linear units relative to its level)
# exceeds this is flagged: a speck, a reflection, a marker edge.
SPREAD_LIMIT = 0.08
# ... or when this share of its samples lies far from the rest (a speck the
# robust mean leaves out, but which says the patch is dirty).
OUTLIER_SHARE = 0.01


class MeasurementError(PortrayError):
    """A photograph that cannot be measured; the message names it."""


@dataclass(frozen=True)
class PatchReading:
    """A patch's robust mean (per channel, the photograph's own values),
    its spread, and whether that spread is suspicious."""

    mean: tuple[float, float, float]
    spread: tuple[float, float, float]
    flagged: bool


@dataclass(frozen=True)
class SheetReading:
    sheet: Sheet
    homography: np.ndarray  # target pixel-centre coordinates -> photograph
    markers_found: tuple[int, ...]
    patches: tuple[PatchReading, ...]


def _detector() -> Any:
    import cv2

    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, MARKER_DICTIONARY))
    parameters = cv2.aruco.DetectorParameters()
    parameters.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    return cv2.aruco.ArucoDetector(dictionary, parameters)


def eight_bit_proxy(photo: np.ndarray) -> np.ndarray:
    """An 8-bit grey picture for detection from a photograph of any depth:
    scaled so that its 99.5th percentile is white, gamma-encoded."""
    grey = np.asarray(photo, dtype=float).mean(axis=2)
    top = np.percentile(grey, 99.5)
    if top <= 0:
        return np.zeros(grey.shape, dtype=np.uint8)
    proxy = np.clip(grey / top, 0.0, 1.0) ** (1 / 2.2)
    result: np.ndarray = np.round(proxy * 255).astype(np.uint8)
    return result


def marker_ids(photo: np.ndarray) -> list[int]:
    """The ids of every marker found in a photograph."""
    _, ids, _ = _detector().detectMarkers(eight_bit_proxy(photo))
    return [] if ids is None else sorted(int(i) for i in ids.ravel())


def locate(photo: np.ndarray, sheet: Sheet, name: str) -> tuple[np.ndarray, tuple[int, ...]]:
    """The homography from the sheet's coordinates to the photograph's,
    from every corner of every marker of this sheet that is found."""
    import cv2

    corners, ids, _ = _detector().detectMarkers(eight_bit_proxy(photo))
    wanted = {marker.id: marker for marker in sheet.markers}
    found = [] if ids is None else [int(i) for i in ids.ravel()]
    others = sorted(set(found) - set(wanted))
    mine = [(i, c) for i, c in zip(found, corners, strict=True) if i in wanted]
    if not mine:
        if others:
            shown = ", ".join(str(n + 1) for n in sorted({i // 4 for i in others}))
            raise MeasurementError(
                f"{name}: it shows sheet {shown}, not sheet {sheet.index + 1}: the markers found "
                f"({', '.join(map(str, others))}) belong to another sheet (photos in the wrong "
                "order?)"
            )
        raise MeasurementError(f"{name}: no target markers found: {why_nothing_found(photo)}")
    if len(mine) < 2:
        reason = why_nothing_found(photo)
        if "out of focus" in reason:
            raise MeasurementError(f"{name}: only marker {mine[0][0]} was found: {reason}")
        # One marker's corners fix a homography: were the others in the picture?
        single = cv2.getPerspectiveTransform(
            np.array(wanted[mine[0][0]].corners, dtype=np.float32),
            mine[0][1].reshape(4, 2).astype(np.float32),
        )
        height, width = photo.shape[:2]
        outside = [
            marker.id
            for marker in sheet.markers
            if not _inside(
                cv2.perspectiveTransform(np.array([[np.mean(marker.corners, axis=0)]]), single),
                width,
                height,
            )
        ]
        if outside:
            raise MeasurementError(
                f"{name}: only marker {mine[0][0]} of sheet {sheet.index + 1} was found and "
                f"marker(s) {', '.join(map(str, outside))} lie outside the photograph: the target "
                "is cropped; photograph all four corners"
            )
        raise MeasurementError(
            f"{name}: only marker {mine[0][0]} of sheet {sheet.index + 1} was found, though the "
            "others lie inside the photograph: they are hidden, in glare, or out of focus"
        )
    source = np.concatenate([np.array(wanted[i].corners) for i, _ in mine])
    target = np.concatenate([c.reshape(4, 2) for _, c in mine])
    homography, _ = cv2.findHomography(source, target, cv2.RANSAC, 3.0)
    if homography is None:
        raise MeasurementError(f"{name}: the markers found do not fit one plane")
    return homography, tuple(sorted(i for i, _ in mine))


def _inside(points: np.ndarray, width: int, height: int) -> bool:
    xs, ys = points[..., 0], points[..., 1]
    return bool(
        (xs >= 0).all() and (xs <= width - 1).all() and (ys >= 0).all() and (ys <= height - 1).all()
    )


# Edges spread wider than this (in photograph pixels) are out of focus.
BLUR_LIMIT = 4.0


def edge_width(photo: np.ndarray) -> float:
    """How many pixels the photograph's sharpest edges spread over: the
    picture's contrast over its steepest gradients (a focused step edge
    spans one or two pixels; a Gaussian blur of sigma s about 2.5 s)."""
    import cv2

    grey = np.asarray(photo, dtype=np.float32).mean(axis=2)
    low, high = np.percentile(grey, [0.5, 99.5])
    if high - low <= 0:
        return float("inf")
    dx = cv2.Sobel(grey, cv2.CV_32F, 1, 0, ksize=3) / 8
    dy = cv2.Sobel(grey, cv2.CV_32F, 0, 1, ksize=3) / 8
    steepest = float(np.percentile(np.hypot(dx, dy), 99.9))
    return float((high - low) / max(steepest, 1e-12))


def why_nothing_found(photo: np.ndarray) -> str:
    """The likeliest reason a photograph shows no markers."""
    grey = np.asarray(photo, dtype=float).mean(axis=2)
    low, top = (float(v) for v in np.percentile(grey, [0.5, 99.5]))
    if top < 0.01:
        return "the photograph is black or far too dark"
    if top - low < 0.05 * top:
        return "no target sheet in the picture (it is nearly uniform)"
    width = edge_width(photo)
    if width > BLUR_LIMIT:
        return (
            f"the photograph is out of focus or shaken (its sharpest edges spread over "
            f"{width:.0f} pixels); photograph it again, sharp"
        )
    return "no target sheet in the picture, or the markers are hidden"


def measure_sheet(
    photo: np.ndarray,
    sheet: Sheet,
    name: str,
    flat: np.ndarray | None = None,
    precision: Callable[[np.ndarray], np.ndarray] | None = None,
) -> SheetReading:
    """Reads every patch of ``sheet`` in ``photo`` (``(h, w, 3)`` float,
    linear). ``flat`` is a photograph of a blank frame taken the same way;
    dividing by it removes vignetting and uneven light. ``precision`` gives
    the smallest difference the photograph can hold at a level (in the
    measured units): an 8-bit photograph's code steps are not a patch's
    unevenness."""
    import cv2

    photo = np.asarray(photo, dtype=np.float32)
    # Found in the photograph as taken: flat-fielding leaves a hard edge
    # where the blank frame's light ends, which would hide a blur.
    homography, found = locate(photo, sheet, name)
    if flat is not None:
        if flat.shape != photo.shape:
            raise MeasurementError(f"{name}: the flat-field photograph has another size")
        flat = np.asarray(flat, dtype=np.float32)
        # Only where the blank frame was lit: outside it there is nothing
        # to correct, and dividing by its noise would swamp the picture.
        lit = flat > 0.05 * float(np.percentile(flat, 99.5))
        photo = np.where(lit, photo / np.maximum(flat, 1e-6), 0.0).astype(np.float32)
    height, width = photo.shape[:2]
    # The photograph resampled into target coordinates, four samples per
    # target pixel, so that every patch is an axis-aligned square.
    scale = 4
    to_target = np.diag([scale, scale, 1.0]) @ np.linalg.inv(homography)
    side = 512 * scale
    warped = cv2.warpPerspective(
        photo, to_target, (side, side), flags=cv2.INTER_LINEAR, borderValue=(-1, -1, -1)
    )
    means: list[np.ndarray] = []
    deviations: list[np.ndarray] = []
    outliers: list[float] = []
    for patch in sheet.patches:
        centre = (patch.x + patch.size / 2 - 0.5) * scale, (patch.y + patch.size / 2 - 0.5) * scale
        half = patch.size * SAMPLED_SHARE * scale / 2
        x0, x1 = int(centre[0] - half), int(centre[0] + half)
        y0, y1 = int(centre[1] - half), int(centre[1] + half)
        block = warped[y0:y1, x0:x1].reshape(-1, 3)
        if block.size == 0 or (block < 0).any():
            raise MeasurementError(
                f"{name}: patch at ({patch.x}, {patch.y}) of sheet {sheet.index + 1} falls outside "
                f"the photograph ({width}x{height}): the target is cropped"
            )
        median = np.median(block, axis=0)
        deviation = 1.4826 * np.median(np.abs(block - median), axis=0)
        if precision is not None:
            deviation = np.maximum(deviation, precision(median))
        # The robust mean: the mean of what lies within 3 deviations.
        keep = np.all(np.abs(block - median) <= 3 * np.maximum(deviation, 1e-6), axis=1)
        means.append(block[keep].mean(axis=0) if keep.any() else median)
        deviations.append(deviation)
        # Samples far from the rest (six deviations and 5% of the level):
        # dust, a scratch, a reflection; not the noise's own tail.
        far = np.abs(block - median) > 6 * deviation + 0.05 * np.abs(median)
        outliers.append(float(far.any(axis=1).mean()))
    # A patch is suspicious when its spread is well above the photograph's
    # own noise (the typical spread of all patches) and a share of its level.
    noise = np.median(np.array(deviations), axis=0)
    readings = []
    for mean, deviation, outlying in zip(means, deviations, outliers, strict=True):
        allowed = np.maximum(3 * noise, SPREAD_LIMIT * np.maximum(mean, 1e-3))
        readings.append(
            PatchReading(
                tuple(float(v) for v in mean),  # type: ignore[arg-type]
                tuple(float(v) for v in deviation),  # type: ignore[arg-type]
                bool((deviation > allowed).any() or outlying > OUTLIER_SHARE),
            )
        )
    return SheetReading(sheet, homography, found, tuple(readings))


def check_exposure(
    photo: np.ndarray, name: str, white_level: float = 1.0, whole_frame: bool = True
) -> None:
    """Refuses photographs so dark that the camera's quantisation and
    noise would swamp the patches, or, when the subject fills the frame
    (``whole_frame``: the blank light box), mostly clipped. A target's
    clipping is judged on its patches instead (:func:`clipped_patches`):
    the bare light box around a slide may well be at white."""
    grey = np.asarray(photo, dtype=float).mean(axis=2)
    top = float(np.percentile(grey, 99.5))
    if top < 0.1 * white_level:
        raise MeasurementError(
            f"{name}: its brightest parts reach only {top / white_level:.1%} of full scale: "
            "underexposed; photograph it with more exposure (the bare light box near 80%)"
        )
    clipped = float((grey >= 0.995 * white_level).mean())
    if whole_frame and clipped > 0.2:
        raise MeasurementError(
            f"{name}: {clipped:.0%} of the photograph is at its white level: overexposed; "
            "photograph it with less exposure"
        )


# A patch with more than this share of its sampled box at the white
# level (in any channel) is clipped.
CLIPPED_SHARE = 0.02


def clipped_patches(photo: np.ndarray, reading: SheetReading, white_level: float = 1.0) -> int:
    """How many of the sheet's patches are clipped in the photograph as
    taken (before flat-fielding)."""
    import cv2

    clipped = (np.asarray(photo).max(axis=2) >= 0.995 * white_level).astype(np.float32)
    scale = 4
    to_target = np.diag([scale, scale, 1.0]) @ np.linalg.inv(reading.homography)
    side = 512 * scale
    warped = cv2.warpPerspective(clipped, to_target, (side, side), flags=cv2.INTER_NEAREST)
    count = 0
    for patch in reading.sheet.patches:
        centre = (patch.x + patch.size / 2 - 0.5) * scale, (patch.y + patch.size / 2 - 0.5) * scale
        half = patch.size * SAMPLED_SHARE * scale / 2
        block = warped[
            int(centre[1] - half) : int(centre[1] + half),
            int(centre[0] - half) : int(centre[0] + half),
        ]
        count += bool(block.size and block.mean() > CLIPPED_SHARE)
    return count


def draw_diagnostics(photo: np.ndarray, reading: SheetReading, path: Path) -> None:
    """The photograph with the found markers and every patch's sampled box
    drawn on it (flagged patches in red)."""
    import cv2

    from portray.imageio import write_image

    proxy = cv2.cvtColor(eight_bit_proxy(photo), cv2.COLOR_GRAY2BGR)
    for marker in reading.sheet.markers:
        if marker.id in reading.markers_found:
            points = cv2.perspectiveTransform(
                np.array([marker.corners], dtype=np.float64), reading.homography
            )
            cv2.polylines(proxy, [np.round(points).astype(np.int32)], True, (0, 255, 0), 2)
    for patch, patch_reading in zip(reading.sheet.patches, reading.patches, strict=True):
        half = patch.size * SAMPLED_SHARE / 2
        cx, cy = patch.x + patch.size / 2 - 0.5, patch.y + patch.size / 2 - 0.5
        box = np.array(
            [
                [
                    [cx - half, cy - half],
                    [cx + half, cy - half],
                    [cx + half, cy + half],
                    [cx - half, cy + half],
                ]
            ]
        )
        points = cv2.perspectiveTransform(box, reading.homography)
        colour = (0, 0, 255) if patch_reading.flagged else (255, 200, 0)
        cv2.polylines(proxy, [np.round(points).astype(np.int32)], True, colour, 1)
    write_image(path, np.ascontiguousarray(proxy[..., ::-1]))

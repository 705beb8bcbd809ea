"""Proposals for where a ColorChecker is when ``cv2.mcc`` has none: the
photograph's patch-like squares (brighter than their surroundings, four
sided, about square) put on lattices of neighbours at one pitch, and
every 4 x 6 window of a lattice proposed as a chart.

mcc refuses a grid larger than the chart it models (a chart beside
another, or cards continuing its grid), and misses some small charts; a
lattice has no such limit, and the verification in
:mod:`calibration.chart` judges whatever is proposed.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

ROWS, COLUMNS = 4, 6
# Squares smaller than this (pixels of side) are noise or texture.
SMALLEST_SIDE = 7.0
# At most this many proposals from one photograph.
MOST_PROPOSALS = 40


@dataclass(frozen=True)
class Square:
    centre: np.ndarray  # (2,)
    side: float


def find_squares(proxy: np.ndarray) -> list[Square]:
    """Patch-like squares in an 8-bit BGR picture: regions brighter than
    their neighbourhood at several scales, outlined by four-sided convex
    contours of about equal sides."""
    import cv2

    grey = cv2.cvtColor(proxy, cv2.COLOR_BGR2GRAY)
    squares: list[Square] = []
    shortest = min(grey.shape)
    for window in (shortest // 40, shortest // 20, shortest // 10):
        window = max(3, window | 1)
        for constant in (-3, -8):
            binary = cv2.adaptiveThreshold(
                grey, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY, window, constant
            )
            contours, _ = cv2.findContours(binary, cv2.RETR_LIST, cv2.CHAIN_APPROX_SIMPLE)
            squares += [s for s in (_square(c) for c in contours) if s is not None]
    return _distinct(squares)


def _square(contour: np.ndarray) -> Square | None:
    import cv2

    area = cv2.contourArea(contour)
    if area < SMALLEST_SIDE**2:
        return None
    outline = cv2.approxPolyDP(contour, 0.08 * cv2.arcLength(contour, True), True)
    if len(outline) != 4 or not cv2.isContourConvex(outline):
        return None
    corners = outline.reshape(4, 2).astype(float)
    sides = np.linalg.norm(corners - np.roll(corners, 1, axis=0), axis=1)
    if sides.max() > 2.0 * sides.min():
        return None
    hull = cv2.contourArea(cv2.convexHull(contour))
    if hull <= 0 or area / hull < 0.85:
        return None
    return Square(corners.mean(axis=0), float(np.sqrt(area)))


def _distinct(squares: list[Square]) -> list[Square]:
    """One square where several thresholds found the same one."""
    kept: list[Square] = []
    for square in sorted(squares, key=lambda s: -s.side):
        if all(
            np.linalg.norm(square.centre - other.centre) > 0.3 * other.side
            or not 0.7 < square.side / other.side < 1.4
            for other in kept
        ):
            kept.append(square)
    return kept


def lattices(squares: list[Square]) -> list[dict[tuple[int, int], np.ndarray]]:
    """Groups of squares on one lattice: each square's integer
    coordinates and centre. A lattice grows from a square to neighbours
    of like size one step along its two axes away, the axes following the
    perspective as it grows."""
    if len(squares) < 12:
        return []
    centres = np.array([s.centre for s in squares])
    sides = np.array([s.side for s in squares])
    used = np.zeros(len(squares), bool)
    found = []
    for seed in np.argsort(-sides):
        if used[seed]:
            continue
        axes = _axes(seed, centres, sides)
        if axes is None:
            continue
        members = _grow(seed, axes, centres, sides)
        if len(members) >= 12:
            used[list(members.values())] = True
            found.append({key: centres[index] for key, index in members.items()})
    return found


def _neighbours(index: int, centres: np.ndarray, sides: np.ndarray) -> np.ndarray:
    offsets = centres - centres[index]
    distance = np.linalg.norm(offsets, axis=1)
    like = (sides > 0.7 * sides[index]) & (sides < 1.4 * sides[index])
    near = (distance > 0.9 * sides[index]) & (distance < 2.0 * sides[index])
    result: np.ndarray = np.flatnonzero(like & near)
    return result


def _axes(
    index: int, centres: np.ndarray, sides: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """Two lattice steps from a square: the nearest neighbour, and the
    nearest one at a good angle to it."""
    near = _neighbours(index, centres, sides)
    if len(near) < 2:
        return None
    offsets = centres[near] - centres[index]
    order = np.argsort(np.linalg.norm(offsets, axis=1))
    first = offsets[order[0]]
    for candidate in order[1:]:
        second = offsets[candidate]
        cosine = abs(first @ second) / (np.linalg.norm(first) * np.linalg.norm(second))
        if cosine < 0.5:
            return first, second
    return None


def _grow(
    seed: int, axes: tuple[np.ndarray, np.ndarray], centres: np.ndarray, sides: np.ndarray
) -> dict[tuple[int, int], int]:
    members = {(0, 0): seed}
    steps = {(0, 0): axes}
    queue = deque([(0, 0)])
    taken = {seed}
    while queue:
        key = queue.popleft()
        u, v = steps[key]
        here = centres[members[key]]
        for (di, dj), step in (((1, 0), u), ((-1, 0), -u), ((0, 1), v), ((0, -1), -v)):
            target = (key[0] + di, key[1] + dj)
            if target in members:
                continue
            predicted = here + step
            distance = np.linalg.norm(centres - predicted, axis=1)
            best = int(np.argmin(distance))
            if best in taken or distance[best] > 0.25 * np.linalg.norm(step):
                continue
            if not 0.7 < sides[best] / sides[members[key]] < 1.4:
                continue
            members[target] = best
            taken.add(best)
            # The step as found: perspective changes it across the chart.
            found = (centres[best] - here) * (1 if di + dj > 0 else -1)
            steps[target] = (found, v) if di else (u, found)
            queue.append(target)
    return members


def window_proposals(lattice: dict[tuple[int, int], np.ndarray]) -> list[np.ndarray]:
    """A homography (chart grid (column, row) -> photograph) for every
    4 x 6 window of the lattice, either way round, that holds enough of
    its squares."""
    import cv2

    keys = np.array(list(lattice))
    points = np.array([lattice[tuple(k)] for k in keys])
    whole, _ = cv2.findHomography(keys.astype(np.float64), points, cv2.RANSAC, 0.2 * _step(points))
    if whole is None:
        return []
    low, high = keys.min(axis=0), keys.max(axis=0)
    proposals = []
    for rows_along in (0, 1):  # which lattice axis runs along the chart's rows
        shape = (COLUMNS, ROWS) if rows_along == 0 else (ROWS, COLUMNS)
        for i in range(low[0] - 1, high[0] - shape[0] + 3):
            for j in range(low[1] - 1, high[1] - shape[1] + 3):
                inside = (
                    (keys[:, 0] >= i)
                    & (keys[:, 0] < i + shape[0])
                    & (keys[:, 1] >= j)
                    & (keys[:, 1] < j + shape[1])
                )
                if inside.sum() < 12:
                    continue
                proposals.append(_window(whole, (i, j), rows_along))
    return proposals[:MOST_PROPOSALS]


def _window(whole: np.ndarray, origin: tuple[int, int], rows_along: int) -> np.ndarray:
    """Chart grid (column c, row r) -> lattice -> photograph."""
    i, j = origin
    if rows_along == 0:
        relabel = np.array([[1.0, 0, i], [0, 1, j], [0, 0, 1]])
    else:
        relabel = np.array([[0, 1.0, i], [1, 0, j], [0, 0, 1]])
    result: np.ndarray = whole @ relabel
    return result


def _step(points: np.ndarray) -> float:
    distance = np.linalg.norm(points[:, None] - points[None], axis=2)
    distance[distance == 0] = np.inf
    return float(np.median(distance.min(axis=1)))


def proposals(proxy: np.ndarray) -> list[np.ndarray]:
    """Chart proposals (homographies from the chart's grid) from the
    lattices of squares in an 8-bit BGR picture."""
    found: list[np.ndarray] = []
    for lattice in lattices(find_squares(proxy)):
        found += window_proposals(lattice)
    return found[:MOST_PROPOSALS]

"""The geometry and optics of a simulated photograph: the scene (a slide on
a light box, flat and linear) seen at an angle, turned, through a lens
with a little barrel distortion and vignetting, with sensor noise.

A point on the slide goes to the photograph by a homography (the camera's
view of the plane), then radial distortion ``r' = r (1 + k1 r^2)`` about the
photograph's centre (r relative to the half diagonal); each photograph
pixel looks up the slide through the inverse of both."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class View:
    """How the camera sees the slide. ``tilt`` tips the plane (perspective,
    in degrees about the vertical axis), ``rotation`` turns it in the frame,
    ``fill`` is the share of the frame's width the slide covers."""

    width: int = 1200
    height: int = 900
    rotation: float = 0.0
    tilt: float = 0.0
    fill: float = 0.7
    shift: tuple[float, float] = (0.0, 0.0)  # of the slide's centre, in frame widths
    distortion: float = 0.0  # k1; negative is barrel
    vignetting: float = 0.0  # light lost at the corners, 0-1
    noise: float = 0.0  # sensor noise, sigma relative to white
    blur: float = 0.0  # defocus: a Gaussian's sigma, in photograph pixels
    seed: int = 0

    def homography(self, side: int) -> np.ndarray:
        """Slide pixel-centre coordinates (``side`` square) to photograph."""
        scale = self.fill * self.width / side
        angle = np.radians(self.rotation)
        tilt = np.radians(self.tilt)
        centre = np.array([[1, 0, -(side - 1) / 2], [0, 1, -(side - 1) / 2], [0, 0, 1.0]])
        turn = np.array(
            [[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1.0]]
        )
        # Perspective: the plane turned about its vertical axis, seen from
        # a distance of two slide widths.
        distance = 2.0 * side
        perspective = np.array([[np.cos(tilt), 0, 0], [0, 1, 0], [np.sin(tilt) / distance, 0, 1.0]])
        x = (self.width - 1) / 2 + self.shift[0] * self.width
        y = (self.height - 1) / 2 + self.shift[1] * self.width
        place = np.array([[scale, 0, x], [0, scale, y], [0, 0, 1.0]])
        result: np.ndarray = place @ perspective @ turn @ centre
        return result


def photograph(slide: np.ndarray, view: View) -> np.ndarray:
    """The photograph ``(view.height, view.width, 3)`` (linear, float32) of
    ``slide`` (``(side, side, 3)`` linear) on a black surround."""
    import cv2

    side = slide.shape[0]
    homography = view.homography(side)
    # Where each photograph pixel comes from: undo the distortion, then
    # the homography.
    ys, xs = np.mgrid[0 : view.height, 0 : view.width].astype(np.float64)
    cx, cy = (view.width - 1) / 2, (view.height - 1) / 2
    half_diagonal = np.hypot(cx, cy)
    dx, dy = (xs - cx) / half_diagonal, (ys - cy) / half_diagonal
    radius2 = dx * dx + dy * dy
    # r_distorted = r (1 + k1 r^2): solve for r by two Newton steps.
    factor = np.ones_like(radius2)
    for _ in range(3):
        r2 = radius2 / factor**2
        factor = 1 + view.distortion * r2
    ux, uy = cx + dx / factor * half_diagonal, cy + dy / factor * half_diagonal
    inverse = np.linalg.inv(homography)
    w = inverse[2, 0] * ux + inverse[2, 1] * uy + inverse[2, 2]
    map_x = ((inverse[0, 0] * ux + inverse[0, 1] * uy + inverse[0, 2]) / w).astype(np.float32)
    map_y = ((inverse[1, 0] * ux + inverse[1, 1] * uy + inverse[1, 2]) / w).astype(np.float32)
    image = cv2.remap(
        np.asarray(slide, dtype=np.float32),
        map_x,
        map_y,
        cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=(0, 0, 0),
    )
    if view.blur:
        image = cv2.GaussianBlur(image, (0, 0), view.blur)
    # Vignetting: cos^4-like fall-off, scaled to lose `vignetting` at the corners.
    falloff = np.asarray(1.0 - view.vignetting * radius2, dtype=np.float32)
    image = np.asarray(image, dtype=np.float32) * falloff[..., None]
    if view.noise:
        rng = np.random.default_rng(view.seed)
        image = image + rng.normal(0.0, view.noise, image.shape).astype(np.float32)
    result: np.ndarray = np.clip(image, 0.0, None)
    return result

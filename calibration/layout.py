"""What a calibration session shoots and photographs, saved as
``session.json`` beside the photographs so that measuring them never
guesses (docs/calibration.md).

The target sheets hold, in order: an 11 x 11 x 11 grid of code values (the
profile's 3-D table), the red, green and blue ramps and the neutral wedge
(17 steps), the primaries and secondaries, 300 colours spread through the
cube, and the verification colours the fit never sees. A last sheet of 459
random colours is the transparency reference that characterises the
camera on the film's own dyes, when its colours are known (measured once
with a spectrophotometer; the simulator knows them).

The photographs, in order: a ColorChecker under the light box's light, the
blank light box (the flat field), then every sheet's slide.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from calibration.targets import Sheet, layout_document, patch_sets, sheets_from_document
from portray.errors import PortrayError

SESSION_FORMAT = "portray-calibration-session"
SESSION_VERSION = 1
GRID_SIDE = 11
REFERENCE_PATCHES = 459
REFERENCE = "reference"
# The groups a profile is fitted to (the grid becomes its table).
FITTING_GROUPS = ("grid", "ramp-red", "ramp-green", "ramp-blue", "neutral", "primaries", "spread")


def grid_codes(side: int = GRID_SIDE) -> np.ndarray:
    """``(side**3, 3)`` code values, red slowest, blue fastest."""
    steps = np.round(np.linspace(0, 255, side)).astype(int)
    return np.stack(np.meshgrid(steps, steps, steps, indexing="ij"), -1).reshape(-1, 3)


@dataclass(frozen=True)
class SessionLayout:
    """The sheets in shooting order (the reference, if any, last), and how
    they are shot."""

    sheets: tuple[Sheet, ...]
    framebuffer: str = "comtal"
    film: str = "K25"
    grid_side: int = GRID_SIDE

    @property
    def reference(self) -> Sheet | None:
        last = self.sheets[-1]
        return last if last.patches and last.patches[0].group == REFERENCE else None

    def photo_names(self) -> list[str]:
        """What each photograph, in order, must show."""
        names = ["the ColorChecker chart", "the blank light box (flat field)"]
        for sheet in self.sheets:
            what = "the transparency reference" if sheet is self.reference else "target sheet"
            names.append(f"{what} {sheet.index + 1} (slide {sheet.index + 1})")
        return names

    def codes(self, *groups: str) -> np.ndarray:
        """``(n, 3)`` code values of the patches of ``groups``, in sheet order."""
        found = [p.rgb for sheet in self.sheets for p in sheet.patches if p.group in groups]
        return np.array(found, dtype=int).reshape(-1, 3)

    def pictures(self) -> np.ndarray:
        """``(sheets, 512, 512, 3)`` uint8: what the frame buffer shows."""
        return np.stack([sheet.picture() for sheet in self.sheets])


def plan_session(
    verification_codes: np.ndarray,
    framebuffer: str = "comtal",
    film: str = "K25",
    reference: bool = True,
) -> SessionLayout:
    """The session's sheets for ``verification_codes`` (``(n, 3)`` codes)."""
    from calibration.targets import sheets_of

    wanted = [("grid", (int(r), int(g), int(b))) for r, g, b in grid_codes()]
    wanted += patch_sets()
    wanted += [("verification", (int(r), int(g), int(b))) for r, g, b in verification_codes]
    sheets = sheets_of(wanted)
    if reference:
        random = np.random.default_rng(1984)
        colours = random.integers(0, 256, (REFERENCE_PATCHES, 3))
        reference_wanted = [(REFERENCE, (int(r), int(g), int(b))) for r, g, b in colours]
        sheets += sheets_of(reference_wanted, len(sheets))
    return SessionLayout(tuple(sheets), framebuffer, film)


def save_session(path: Path, layout: SessionLayout) -> None:
    from portray.atomic import write_text_atomically

    document = {
        "format": SESSION_FORMAT,
        "version": SESSION_VERSION,
        "framebuffer": layout.framebuffer,
        "film": layout.film,
        "grid_side": layout.grid_side,
        "photos": layout.photo_names(),
        "layout": layout_document(list(layout.sheets)),
    }
    write_text_atomically(path, json.dumps(document) + "\n")


def load_session(path: Path) -> SessionLayout:
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise PortrayError(
            f"{path}: no session file: copy the session.json written when the targets were shot "
            "into the photo folder, or give it with --session"
        ) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise PortrayError(f"{path}: cannot read the calibration session: {error}") from None
    if (
        not isinstance(document, dict)
        or document.get("format") != SESSION_FORMAT
        or document.get("version") != SESSION_VERSION
    ):
        raise PortrayError(f"{path}: not a version-{SESSION_VERSION} portray calibration session")
    sheets = sheets_from_document(document.get("layout"), str(path))
    grid_side = document.get("grid_side")
    if not isinstance(grid_side, int) or grid_side < 2:
        raise PortrayError(f"{path}: grid_side must be an integer of at least 2")
    layout = SessionLayout(
        tuple(sheets), str(document.get("framebuffer")), str(document.get("film")), grid_side
    )
    if len(layout.codes("grid")) != grid_side**3:
        raise PortrayError(f"{path}: the layout does not hold a {grid_side}^3 grid")
    return layout


def save_reference_xyz(path: Path, xyz: np.ndarray) -> None:
    """The transparency reference's colours (``(n, 3)`` XYZ on the light
    box, Y = 1 for the bare light box), as a spectrophotometer gives them."""
    from portray.atomic import write_text_atomically

    document = {
        "format": "portray-reference-xyz",
        "version": 1,
        "relative_to": "the bare light box, Y = 1",
        "xyz": [[round(float(v), 7) for v in row] for row in xyz],
    }
    write_text_atomically(path, json.dumps(document) + "\n")


def load_reference_xyz(path: Path, patches: int) -> np.ndarray:
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
        xyz = np.array(document["xyz"], dtype=float)
    except (
        OSError,
        UnicodeDecodeError,
        json.JSONDecodeError,
        KeyError,
        TypeError,
        ValueError,
    ) as e:
        raise PortrayError(f"{path}: cannot read the reference colours: {e}") from None
    if xyz.shape != (patches, 3) or not np.isfinite(xyz).all() or (xyz < 0).any():
        raise PortrayError(
            f"{path}: expected {patches} non-negative XYZ triples (one per reference patch), "
            f"found an array of shape {xyz.shape}"
        )
    return xyz

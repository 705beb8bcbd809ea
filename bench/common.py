"""What the bench scripts share: a command line of plain options with the
machine line every result starts with, and writing their figures and
contact sheets."""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np
from machine import describe_machine  # bench/ is on sys.path when run as a script


def bench_arguments(
    doc: str, needs_povray: bool = False, **defaults: int | str
) -> argparse.Namespace:
    """The script's options, described by the first line of ``doc``: one
    ``--name`` per keyword (underscores written as dashes), of its
    default's type; parsed, then (POV-Ray found, where it ``needs_povray``)
    the machine line printed."""
    options = argparse.ArgumentParser(description=doc.splitlines()[0])
    for name, default in defaults.items():
        options.add_argument("--" + name.replace("_", "-"), type=type(default), default=default)
    arguments = options.parse_args()
    if needs_povray and shutil.which("povray") is None:
        sys.exit("povray is not installed (Debian: apt-get install povray)")
    print(f"machine: {describe_machine()}")
    return arguments


def finish_axes(axes: Any, title: str, x_label: str, y_label: str | None = None) -> None:
    """A plot's title, axis labels, legend and light grid."""
    axes.set_xlabel(x_label)
    if y_label is not None:
        axes.set_ylabel(y_label)
    axes.set_title(title)
    axes.legend()
    axes.grid(True, which="both", alpha=0.3)


def save_figure(figure: Any, path: Path, dpi: int = 110) -> None:
    """Lays the figure out and writes it, making its folder."""
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=dpi)


def write_sheet(path: str | Path, pictures: list[np.ndarray], axis: int, caption: str) -> None:
    """Writes a contact sheet of pictures (linear [0, 1] values, side by side
    along ``axis``) as 8-bit codes, and says what it shows."""
    from portray.imageio import write_image

    sheet = Path(path)
    sheet.parent.mkdir(parents=True, exist_ok=True)
    write_image(sheet, np.round(np.concatenate(pictures, axis=axis) * 255).astype(np.uint8))
    print(f"pictures ({caption}): {sheet}")

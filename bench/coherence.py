"""Frame-to-frame coherence against each frame alone and POV-Ray 3.7's animation of the same scene.

bench/scenes/coherence.scn: 240 frames at 24 a second, a glass ball
bouncing through a still room; the camera stands still for frames 1-160
and moves for 161-240 (every pixel changes there). Renders frames
``--first`` to ``--last`` at ``--size`` squared three ways:

- portray's coherent renderer (portray.coherence.SequenceRenderer: every
  frame compiled first, then each traced again only where it may differ);
- portray, each frame alone (compiled and rendered from nothing:
  portray.coherence.render_frame), interleaved frame by frame with the
  coherent one so that both see the same load, and every frame compared
  with the coherent one bit for bit (float bits of the XYZ);
- POV-Ray 3.7 as an animation (+KFI first +KFF last; the scene written by
  bench/pov_scene.py from each frame's compiled scene, one include file a
  frame, taken by ``frame_number``), with comparable adaptive anti-aliasing
  (+AM1 +A0.1 +R3) and depth, as bench/povray_scenes.py does.

Prints whole-sequence wall times (and the still and moving parts) and
writes a contact sheet of a few frames, portray above, POV-Ray below.

Usage: python bench/coherence.py [--size 512] [--first 1] [--last 240]
       [--sheet bench/figures/coherence.png]
"""

from __future__ import annotations

import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
from common import bench_arguments, write_sheet  # bench/ is on sys.path when run as a script
from pov_scene import pov_text
from povray_scenes import COMPARABLE_AA

HERE = Path(__file__).resolve().parent
SCENE = HERE / "scenes" / "coherence.scn"
STILL_UNTIL = 160
"""The camera stands still up to this frame."""

# CIE XYZ to linear sRGB (the D65 primaries).
XYZ_TO_SRGB = np.array(
    [
        [3.2404542, -1.5371385, -0.4985314],
        [-0.9692660, 1.8760108, 0.0415560],
        [0.0556434, -0.2040259, 1.0572252],
    ]
)


def display(xyz: np.ndarray) -> np.ndarray:
    """sRGB codes in [0, 1] of an XYZ picture."""
    # The frames' white is illuminant E (XYZ 1, 1, 1): scaled to sRGB white.
    white = XYZ_TO_SRGB @ np.ones(3)
    linear = np.clip(xyz.astype(np.float64) @ XYZ_TO_SRGB.T / white, 0.0, 1.0)
    codes = np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)
    return np.asarray(codes)


def pov_animation(folder: Path, frames: list[int], size: int) -> Path:
    """A POV-Ray animation of the frames: each frame's scene, written by
    bench/pov_scene.py from its compiled scene, in its own include file
    that the main file takes by ``frame_number`` (so that a frame parses
    its own scene only). Gives the main file."""
    from portray.scene.loader import compile_frame

    for frame in frames:
        scene = compile_frame(SCENE, frame).scene.to_dict()
        (folder / f"frame{frame:04d}.inc").write_text(pov_text(scene, size, size))
    main = folder / "coherence.pov"
    main.write_text('#version 3.7;\n#include concat("frame", str(frame_number, -4, 0), ".inc")\n')
    return main


def run_povray_animation(
    pov: Path, size: int, output: Path, first: int, last: int
) -> tuple[float, str]:
    """The whole animation's wall time, and POV-Ray's messages."""
    started = time.perf_counter()
    result = subprocess.run(
        [
            "povray",
            f"+I{pov}",
            f"+L{pov.parent}",
            f"+O{output}",
            "+FN",
            f"+W{size}",
            f"+H{size}",
            "-D",
            "-V",
            *COMPARABLE_AA,
            f"+KFI{first}",
            f"+KFF{last}",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    return time.perf_counter() - started, result.stderr


def main() -> None:
    import portray
    from portray.coherence import SequenceRenderer, render_frame

    arguments = bench_arguments(
        __doc__,
        needs_povray=True,
        size=512,
        first=1,
        last=240,
        sheet=str(HERE / "figures/coherence.png"),
    )
    size, first, last = arguments.size, arguments.first, arguments.last
    frames = list(range(first, last + 1))
    settings = portray.RenderSettings(width=size, height=size)
    print(f"{SCENE.name}: frames {first}-{last} at {size}x{size}, portray's default settings")

    started = time.perf_counter()
    sequence = SequenceRenderer(SCENE, frames, settings)
    prepared = time.perf_counter() - started
    coherent = {"still": 0.0, "moving": 0.0}
    alone = {"still": 0.0, "moving": 0.0}
    traced = {"still": 0, "moving": 0}
    counts = {"still": 0, "moving": 0}
    differing = 0
    shown = sorted({first, first + (last - first) // 3, min(max(STILL_UNTIL, first), last), last})
    pictures: dict[int, np.ndarray] = {}
    for frame in frames:
        part = "still" if frame <= STILL_UNTIL else "moving"
        result = sequence.render_next()
        coherent[part] += result.seconds
        traced[part] += result.traced_pixels
        counts[part] += 1
        began = time.perf_counter()
        single = render_frame(SCENE, frame, settings)
        alone[part] += time.perf_counter() - began
        if not np.array_equal(result.xyz.view(np.uint32), single.xyz.view(np.uint32)):
            differing += 1
        if frame in shown:
            pictures[frame] = display(result.xyz)
    total_coherent = prepared + sum(coherent.values())
    total_alone = sum(alone.values())
    print(f"frames differing from the frame alone (float bits): {differing} of {len(frames)}")
    print(
        f"portray coherent: {total_coherent:.2f} s (compiling every frame first {prepared:.2f} s)"
    )
    print(f"portray each frame alone: {total_alone:.2f} s")
    for part in ("still", "moving"):
        if counts[part]:
            share = traced[part] / (counts[part] * size * size)
            print(
                f"  camera {part} ({counts[part]} frames): coherent {coherent[part]:.2f} s, "
                f"alone {alone[part]:.2f} s, speed-up {alone[part] / coherent[part]:.2f}; "
                f"pixels traced {100 * share:.1f}%"
            )
    print(f"speed-up of coherence over each frame alone: {total_alone / total_coherent:.2f}")

    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        pov = pov_animation(folder, frames, size)
        seconds, _ = run_povray_animation(pov, size, folder / "pov.png", first, last)
        print(f"POV-Ray 3.7 animation (+KFI{first} +KFF{last}): {seconds:.2f} s")
        print(
            f"portray coherent / POV-Ray: {total_coherent / seconds:.3f}; "
            f"portray alone / POV-Ray: {total_alone / seconds:.3f}"
        )
        from portray.imageio import read_image

        digits = len(str(last))
        theirs = []
        for frame in shown:
            path = folder / f"pov{frame:0{digits}d}.png"
            theirs.append(read_image(path)[0][..., :3].astype(np.float64))
    step = 2 if size >= 512 else 1
    top = np.concatenate([pictures[frame][::step, ::step] for frame in shown], axis=1)
    bottom = np.concatenate([picture[::step, ::step] for picture in theirs], axis=1)
    write_sheet(
        arguments.sheet,
        [top, bottom],
        0,
        f"frames {', '.join(map(str, shown))}: portray coherent above, POV-Ray below",
    )


if __name__ == "__main__":
    main()

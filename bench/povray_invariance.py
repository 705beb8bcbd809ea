"""Where each renderer breaks when a scene is moved far away or scaled:
glass8 translated by 1e6 and 1e7, scaled by 1e-4 and 1e5 (camera and
lights with it), rendered by portray and, through bench/pov_scene.py, by
POV-Ray 3.7; each compared with its own render of the unmoved scene (mean
and max CIEDE2000 over pixels, on the sRGB pictures). Writes the pictures
as a sheet: unmoved, then each case, portray above POV-Ray.

Usage: python bench/povray_invariance.py [--size 256]
       [--sheet bench/figures/invariance.png]
"""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import numpy as np
from common import bench_arguments, write_sheet  # bench/ is on sys.path when run as a script
from pov_scene import pov_text
from povray_scenes import run_povray

HERE = Path(__file__).resolve().parent
CASES = {
    "unmoved": (1.0, (0.0, 0.0, 0.0)),
    "translated 1e6": (1.0, (1e6, -1e6, 1e6)),
    "translated 1e7": (1.0, (1e7, -1e7, 1e7)),
    "scaled 1e-4": (1e-4, (0.0, 0.0, 0.0)),
    "scaled 1e5": (1e5, (0.0, 0.0, 0.0)),
}


def main() -> None:
    import colour

    from portray.compiler import compiled_scene
    from portray.display import DisplayOptions, load_profile
    from portray.imageio import read_image
    from portray.pictures import Picture, device_codes
    from portray.rendering import RenderSettings, render_compiled

    warnings.filterwarnings("ignore", module="colour")
    arguments = bench_arguments(
        __doc__, needs_povray=True, size=256, sheet=str(HERE / "figures/invariance.png")
    )
    size = arguments.size
    compiled = compiled_scene(HERE.parent / "scenes/glass8.scn")
    srgb = load_profile("srgb")

    def lab(picture: np.ndarray) -> np.ndarray:
        linear = colour.cctf_decoding(picture, function="sRGB")
        xyz = colour.RGB_to_XYZ(linear, "sRGB", apply_cctf_decoding=False)
        result: np.ndarray = colour.XYZ_to_Lab(
            xyz, colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]
        )
        return result

    pictures: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        for label, (scale, translate) in CASES.items():
            moved = compiled.transformed(scale, (0.0, 0.0, 0.0), translate)
            result = render_compiled(moved, RenderSettings(width=size, height=size))
            mine = device_codes(Picture(xyz=result.xyz, white=result.white), srgb, DisplayOptions())
            pov = folder / "scene.pov"
            pov.write_text(pov_text(moved.to_dict(), size, size))
            run_povray(pov, size, folder / "pov.png")
            theirs = read_image(folder / "pov.png")[0][..., :3]
            pictures[label] = (mine.astype(np.float64) / 255, theirs.astype(np.float64))
    base = {who: lab(pictures["unmoved"][who]) for who in (0, 1)}
    print(f"glass8 {size}x{size}: CIEDE2000 against each renderer's own unmoved picture")
    for label in CASES:
        if label == "unmoved":
            continue
        parts = []
        for who, renderer in ((0, "portray"), (1, "POV-Ray")):
            delta = colour.delta_E(base[who], lab(pictures[label][who]), method="CIE 2000")
            parts.append(
                f"{renderer} mean {delta.mean():.3f} max {delta.max():.2f} "
                f"({(delta > 5).mean():.1%} of pixels above 5)"
            )
        print(f"  {label:>15}: " + "; ".join(parts))
    rows = [np.concatenate([pictures[label][0], pictures[label][1]], axis=0) for label in CASES]
    write_sheet(arguments.sheet, rows, 1, f"columns: {', '.join(CASES)}; portray above POV-Ray")


if __name__ == "__main__":
    main()

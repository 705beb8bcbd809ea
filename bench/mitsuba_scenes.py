"""A compiled portray scene as a Mitsuba 3 scene dictionary, for the
agreement benchmark (bench/mitsuba_agreement.py): only what both renderers
compute the same way, and an error for anything else.

Units. portray's image value of a white Lambertian surface facing a light
of intensity i at distance d is i / d^2, where physically its radiance is
(1/pi) i / d^2; so every Mitsuba emitter here is pi times portray's light,
and Mitsuba's radiance is then portray's image value. A point light of
intensity i becomes Mitsuba radiant intensity pi i, a beam irradiance pi i,
a spot pi i times cos^c of the angle from its axis (a projected texture), a
sphere of radius r (lighting like a point light of intensity i at its
centre: pi L r^2 = pi i) radiance i / r^2, a rectangle w x h (far along its
normal a point light of intensity i: L w h = pi i) radiance pi i / (w h).

Spectra. Colours become portray's own spectra (Mallett and Yuksel's basis,
portray/data/spectral-1nm.csv, 380-780 nm, held at the end values from
360 to 830 nm, Mitsuba's range), not Mitsuba's RGB upsampling.

Shapes. Spheres and blocks only (Mitsuba has no CSG and no cone; each
object must be one primitive): a unit sphere and Mitsuba's cube (-1..1)
under the primitive's own matrix.

Materials. Only the ones with a Mitsuba BSDF that computes the same thing:
dullest (K_S = 0: Lambertian, reflectance C), smoothest opaque with a black
colour (a Fresnel mirror of Cook and Torrance's effective index n: a
conductor of eta n, k 0, whose Fresnel term is the dielectric one; or
reflectance 1 for shiniest), smoothest shiniest transparent (a dielectric
of the body's index; absorption is the integrator's), and glossy shiniest
opaque (a Beckmann rough conductor of alpha m with F = 1). portray's
highlight of a light on a smooth surface (the inside of a glass body's
faces too) has no Mitsuba counterpart: the cases keep lights where it falls
on edge pixels, or use spots that do not light the glass.
"""

from __future__ import annotations

import csv
import math
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

DATA = Path(__file__).resolve().parents[1] / "portray" / "data" / "spectral-1nm.csv"
# The smoothest of portray's roughness words (the mirror path).
SMOOTHEST = 0.05


@cache
def _basis() -> tuple[np.ndarray, np.ndarray]:
    """Wavelengths (nm) and the three basis spectra, one column each."""
    with DATA.open() as table:
        rows = [[float(v) for v in row] for row in list(csv.reader(table))[1:]]
    values = np.array(rows)
    return values[:, 0], values[:, 4:7]


def spectrum(rgb: Any, scale: float = 1.0) -> dict[str, Any]:
    """Mitsuba's spectrum of a linear Rec.709 colour, as portray makes it.

    Examples
    --------
    >>> spectrum((1.0, 1.0, 1.0), 2.0)
    {'type': 'uniform', 'value': 2.0}
    >>> spectrum((1.0, 0.0, 0.0))['type']
    'irregular'
    """
    r, g, b = (float(c) for c in rgb)
    if r == g == b:
        # Each basis spectrum sums to 1 at every wavelength: grey is flat.
        return {"type": "uniform", "value": r * scale}
    wavelengths, basis = _basis()
    values = basis @ np.array([r, g, b]) * scale
    wavelengths = np.concatenate(([360.0], wavelengths, [830.0]))
    values = np.concatenate(([values[0]], values, [values[-1]]))
    return {
        "type": "irregular",
        "wavelengths": ", ".join(f"{w:g}" for w in wavelengths),
        "values": ", ".join(f"{v:.9g}" for v in values),
    }


def _transform(world_from_object: list[float]) -> Any:
    import mitsuba

    mi: Any = mitsuba  # its stubs describe the JIT variants, not scalar_spectral

    rows = [
        world_from_object[0:4],
        world_from_object[4:8],
        world_from_object[8:12],
        [0.0, 0.0, 0.0, 1.0],
    ]
    return mi.ScalarTransform4f([[float(v) for v in row] for row in rows])


def effective_index(normal_reflectance: float) -> float:
    """Cook and Torrance's effective index of a surface reflecting
    ``normal_reflectance`` at normal incidence (docs/optics.md).

    Examples
    --------
    >>> round(effective_index(0.04), 6)
    1.5
    """
    root = math.sqrt(normal_reflectance)
    return (1 + root) / (1 - root)


def bsdf(material: dict[str, Any]) -> dict[str, Any]:
    """The Mitsuba BSDF that computes what portray does for ``material``,
    or a ValueError naming why there is none."""
    specular, colour = material["specular"], material["color"]
    transparency = material["transparency"]
    smoothest = material["roughness"] <= SMOOTHEST
    if transparency is not None:
        if specular == 1.0 and smoothest and tuple(colour) == (1.0, 1.0, 1.0):
            return {"type": "dielectric", "int_ior": float(transparency[1]), "ext_ior": 1.0}
        raise ValueError("transparent bodies: only smoothest shiniest white ones")
    if specular == 0.0:
        return {"type": "diffuse", "reflectance": spectrum(colour)}
    if material.get("glossy") and not smoothest:
        if specular != 1.0:
            raise ValueError("glossy surfaces: only shiniest ones (F = 1)")
        return {
            "type": "roughconductor",
            "material": "none",
            "distribution": "beckmann",
            "alpha": float(material["roughness"]),
            "sample_visible": True,
        }
    if smoothest and tuple(colour) == (0.0, 0.0, 0.0):
        if specular == 1.0:
            return {"type": "conductor", "material": "none"}
        if material["pure"]:
            raise ValueError("Fresnel mirrors: composite ones only (a black pure one reflects 0)")
        return {"type": "conductor", "eta": effective_index(specular), "k": 0.0}
    raise ValueError(
        "opaque surfaces: dullest (Lambertian), smoothest black (Fresnel mirror) or glossy shiniest"
    )


def _spot_texture(angle: float, concentration: float, size: int = 512) -> Any:
    """cos^c of the angle from the axis over Mitsuba's spot texture, whose
    (u, v) run over the square of slopes tan(cutoff) either side."""
    import mitsuba

    mi: Any = mitsuba  # its stubs describe the JIT variants, not scalar_spectral

    slope = math.tan(math.radians(angle))
    centres = (np.arange(size) + 0.5) / size * 2 - 1
    x, y = np.meshgrid(centres * slope, centres * slope)
    cosine = 1 / np.sqrt(1 + x * x + y * y)
    values = np.power(cosine, concentration)[..., None].astype(np.float32)
    return {
        "type": "bitmap",
        "bitmap": mi.Bitmap(values, pixel_format=mi.Bitmap.PixelFormat.Y),
        "raw": True,
        "filter_type": "bilinear",
        "wrap_mode": "clamp",
    }


def emitter(light: dict[str, Any]) -> dict[str, Any]:
    """One portray light as a Mitsuba emitter (or shape with an emitter),
    pi times as strong (see the module's note on units)."""
    import mitsuba

    mi: Any = mitsuba  # its stubs describe the JIT variants, not scalar_spectral

    kind, intensity = light["kind"], float(light["intensity"])
    if light["fill"]:
        raise ValueError("fill lights cast no shadows; Mitsuba's all do")
    position = [float(v) for v in light["position"]]
    colour = light["color"]
    if kind == "point":
        return {
            "type": "point",
            "position": position,
            "intensity": spectrum(colour, math.pi * intensity),
        }
    if kind == "beam":
        toward = np.array(light["toward"], dtype=float) - np.array(position)
        return {
            "type": "directional",
            "direction": list(toward / np.linalg.norm(toward)),
            "irradiance": spectrum(colour, math.pi * intensity),
        }
    if kind == "spot":
        # beam_width a hair inside the cutoff: Mitsuba's linear fall-off
        # between them then never acts, leaving portray's hard edge.
        angle = float(light["angle"])
        return {
            "type": "spot",
            "to_world": mi.ScalarTransform4f().look_at(
                origin=position, target=[float(v) for v in light["toward"]], up=[0, 1, 0.01]
            ),
            "cutoff_angle": angle,
            "beam_width": angle - 1e-4,
            "intensity": spectrum(colour, math.pi * intensity),
            "texture": _spot_texture(angle, float(light["concentration"])),
        }
    if kind == "sphere":
        radius = float(light["radius"])
        return {
            "type": "sphere",
            "center": position,
            "radius": radius,
            "emitter": {"type": "area", "radiance": spectrum(colour, intensity / radius**2)},
        }
    if kind == "rectangle":
        width, height = float(light["width"]), float(light["height"])
        return {
            "type": "rectangle",
            "to_world": rectangle_transform(position, light["toward"], width, height),
            "emitter": {
                "type": "area",
                "radiance": spectrum(colour, math.pi * intensity / (width * height)),
            },
        }
    raise ValueError(f"no Mitsuba emitter for a {kind} light")


def rectangle_transform(position: Any, toward: Any, width: float, height: float) -> Any:
    """Mitsuba's rectangle (-1..1 in x and y, normal +z) as portray's: its
    width along the horizontal perpendicular to the normal (GCS +X when the
    normal is vertical), its height along normal x width."""
    import mitsuba

    mi: Any = mitsuba  # its stubs describe the JIT variants, not scalar_spectral

    normal = np.array(toward, dtype=float) - np.array(position, dtype=float)
    normal /= np.linalg.norm(normal)
    across = np.cross([0.0, 1.0, 0.0], normal)
    if np.linalg.norm(across) < 1e-12:
        across = np.array([1.0, 0.0, 0.0])
    across /= np.linalg.norm(across)
    up = np.cross(normal, across)
    matrix = np.eye(4)
    matrix[:3, 0] = across * width / 2
    matrix[:3, 1] = up * height / 2
    matrix[:3, 2] = normal
    matrix[:3, 3] = position
    return mi.ScalarTransform4f(matrix.tolist())


def sensor(camera: dict[str, Any], width: int, height: int, spp: int, seed: int) -> dict[str, Any]:
    """portray's camera: 36 mm across the longer side of the film, box
    pixels; a thin lens of radius f / (2N) scene units focused on the plane
    through the focus point, where the scene has one."""
    import mitsuba

    mi: Any = mitsuba  # its stubs describe the JIT variants, not scalar_spectral

    position = [float(v) for v in camera["position"]]
    target = [float(v) for v in camera["target"]]
    focal = float(camera["focal_length"])
    result: dict[str, Any] = {
        "type": "perspective",
        "fov": math.degrees(2 * math.atan(18 / focal)),
        "fov_axis": "larger",
        "to_world": mi.ScalarTransform4f().look_at(origin=position, target=target, up=[0, 1, 0]),
        "film": {
            "type": "hdrfilm",
            "width": width,
            "height": height,
            "pixel_format": "xyz",
            "component_format": "float32",
            "rfilter": {"type": "box"},
        },
        "sampler": {"type": "independent", "sample_count": spp, "seed": seed},
    }
    lens = camera.get("lens")
    if lens is not None:
        axis = np.array(target) - np.array(position)
        axis /= np.linalg.norm(axis)
        focus = float(np.dot(np.array(lens["focus"], dtype=float) - np.array(position), axis))
        result |= {
            "type": "thinlens",
            "aperture_radius": focal / (2 * float(lens["f_number"])),
            "focus_distance": focus,
        }
    return result


def mitsuba_scene(
    scene: dict[str, Any], width: int, height: int, spp: int, seed: int, integrator: Any
) -> dict[str, Any]:
    """The Mitsuba scene dictionary of ``CompiledScene.to_dict()``'s
    ``scene``: ``shape_N`` for object N (its BSDF from its material),
    ``light_N`` for light N. Ambient must be 0; background, fog and
    absorption are the integrator's (bench/mitsuba_integrator.py)."""
    if scene["ambient"]["intensity"] != 0:
        raise ValueError("ambient light has no Mitsuba counterpart: give it intensity 0")
    result: dict[str, Any] = {
        "type": "scene",
        "integrator": integrator,
        "sensor": sensor(scene["camera"], width, height, spp, seed),
    }
    for index, node in enumerate(scene["objects"]):
        if "shape" not in node or node["shape"] not in ("sphere", "block"):
            raise ValueError("objects: one sphere or block each (Mitsuba has no CSG or cone)")
        result[f"shape_{index}"] = {
            "type": "sphere" if node["shape"] == "sphere" else "cube",
            "to_world": _transform(node["world_from_object"]),
            "bsdf": bsdf(scene["materials"][node["material"]]),
        }
    for index, light in enumerate(scene["lights"]):
        result[f"light_{index}"] = emitter(light)
    return result

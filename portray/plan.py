"""The render plan: before rendering, what a scene needs and what the
renderer can skip, and why (``portray plan``; ``portray render --explain``
prints it and the work measured afterwards).

Most skips are decided by the core ray by ray, with no effect on the image
(no refraction ray without a transparent body, no mirror ray off a surface
that is not ``smoothest`` with K_S > 0, no shadow ray for a fill light, for
a light behind the surface or outside a spot's cone, or for one whose
contribution adaptive depth control finds too small; no fog arithmetic
without fog; supersampling only where corners differ; bounding volumes).
One is decided here for the whole scene, the spectral layout: when every
spectrum is flat (every colour grey), one spectral band gives the same
picture as any layout, to float rounding, and the plan renders with one;
otherwise it takes a rule of fewer samples than the default when its error
for the scene's colours, worked out for light meeting up to three surfaces
(portray.spectral_bound), is within ``FEWER_SAMPLES_BOUND`` of white.

Examples
--------
>>> from portray.settings import RenderSettings
>>> import portray
>>> plan = plan_for(portray._core.compile_text(
...     "object is gray sphere at (0, 0, 0) light point intensity 1 white at (0, 5, 5)",
...     "<string>", "."), RenderSettings(width=64, height=64))
>>> plan.single_band
True
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from portray import _core
from portray.settings import RenderSettings
from portray.spectral import SAMPLE_COUNTS, BandLayout, SampleLayout
from portray.spectral_bound import BOUND_DEPTH, FEWER_SAMPLES_BOUND, fewest_samples

# `smoothest`: the only smoothness that mirrors (conventions); the core's.
MIRROR_ROUGHNESS = _core.MIRROR_ROUGHNESS
SINGLE_BAND_BOUND = 0.01
"""What the single band may change, in ΔE00: nothing but float rounding and
the sample rule's own white (its X and Z sums are fitted, not integrated)."""


@dataclass(frozen=True)
class Item:
    """One line of the plan: what, whether it is needed, and why."""

    what: str
    needed: bool
    why: str


@dataclass(frozen=True)
class MotionBlur:
    """A frame's motion blur, as :func:`portray.motion.frame_slices` cut its
    shutter interval: the plan's line for it (:func:`plan_for`'s
    ``motion``)."""

    slices: int
    """Time slices: the models the frame is rendered from (1: sharp)."""
    opening: float
    """When the frame's shutter opens, in seconds from the sequence's start."""
    exposure: float
    """How long it is open, in seconds."""
    shutter: float
    """The shutter angle, in degrees of each frame's 360."""
    still: str | None = None
    """Why the frame has one slice (``None``: it is blurred): ``"static"``,
    ``"closed shutter"``, ``"one time sample"`` or ``"still"``."""

    @property
    def on(self) -> bool:
        """Whether the frame is blurred (more than one slice)."""
        return self.slices > 1

    def why(self) -> str:
        """The plan's reason for the line.

        Examples
        --------
        >>> print(MotionBlur(1, 0.5, 0.0, 0.0, "closed shutter").why())
        off: a shutter angle of 0, so a sharp frame at t = 0.5 s
        >>> print(MotionBlur(16, 0.0, 1 / 48, 180.0).why())  # doctest: +NORMALIZE_WHITESPACE
        16 time slices of the 180° shutter (20.8333 ms from t = 0 s): each ray of a pixel
        is traced at its own time, in the slice it falls in (--time-samples)
        """
        at = f"t = {self.opening:g} s"
        reasons = {
            "static": f"off: the scene has no function of time (the frame at {at})",
            "closed shutter": f"off: a shutter angle of 0, so a sharp frame at {at}",
            "one time sample": f"off: one time sample (--time-samples 1), the sharp frame at {at}",
            "still": f"off: nothing moves during the shutter (every time slice is the model at "
            f"{at})",
        }
        if self.still is not None:
            return reasons[self.still]
        return (
            f"{self.slices} time slices of the {self.shutter:g}° shutter "
            f"({self.exposure * 1000:g} ms from {at}): each ray of a pixel is traced at its own "
            "time, in the slice it falls in (--time-samples)"
        )


@dataclass(frozen=True)
class RenderPlan:
    """What a render of one scene needs and skips (:func:`plan_for`)."""

    items: tuple[Item, ...]
    single_band: bool
    settings: RenderSettings
    bands: BandLayout | SampleLayout
    """The spectral layout the plan renders with."""
    spectral_bound: float | None
    """Its spectral error bound in ΔE00, when worked out."""
    primary_rays: tuple[int, int]  # without and with every pixel refined
    shadowing_lights: int
    distributed: bool = False
    """Whether the distributed sampler renders it (:func:`distributed_effects`)."""

    def applied(self) -> RenderSettings:
        """The settings the plan renders with (what ``render_compiled``
        does itself when ``settings.plan`` holds)."""
        return _with_bands(self.settings, self.bands)

    def describe(self) -> str:
        lines = [f"render plan ({self.settings.width}x{self.settings.height}):"]
        for item in self.items:
            mark = "needed " if item.needed else "skipped"
            lines.append(f"  {mark}  {item.what}: {item.why}")
        low, high = self.primary_rays
        if self.distributed:
            rays = (
                f"{high:,} ({self.settings.spp} through every pixel)"
                if low == high
                else f"{low:,} (every pixel stopping at the least) to {high:,} (none before "
                f"{self.settings.spp})"
            )
            lines.append(
                f"  estimated primary rays: {rays}; shadow rays at most one per surface hit and "
                f"shadowing light ({self.shadowing_lights})"
                + (
                    f", {self.settings.light_samples} for a sized one (--light-samples)"
                    if self.settings.light_samples > 1
                    else ""
                )
            )
            return "\n".join(lines)
        lines.append(
            f"  estimated primary rays: {low:,} (once through every pixel or pixel corner) to "
            f"{high:,} (every pixel refined to the depth); shadow rays at most one per surface "
            "hit and "
            "shadowing light "
            f"({self.shadowing_lights})"
        )
        return "\n".join(lines)


def plan_for(
    compiled: _core.CompiledScene,
    settings: RenderSettings,
    *,
    motion: MotionBlur | None = None,
) -> RenderPlan:
    """The plan for rendering ``compiled`` with ``settings``; for a frame
    of a sequence, ``motion`` is its motion blur (then ``compiled`` is the
    frame's first time slice), which the plan gives a line of its own."""
    # Not to_dict(): the objects would be Python values for every primitive.
    scene = compiled.summary()
    colours = compiled.colors()
    materials: list[dict[str, Any]] = scene["materials"]
    lights: list[dict[str, Any]] = scene["lights"]
    transparent = sum(m["transparency"] is not None for m in materials)
    mirrors = sum(
        m["roughness"] <= MIRROR_ROUGHNESS and m["specular"] > 0 and m["transparency"] is None
        for m in materials
    )
    fill = sum(light["fill"] for light in lights)
    spots = sum(light["kind"] == "spot" for light in lights)
    grey = all_grey(colours)
    bands, bound = (
        planned_bands(colours, settings, bound_kept=True)
        if settings.plan
        else (settings.bands, None)
    )
    effects = distributed_effects(scene, settings, motion=motion)
    aa = settings.aa_threshold is not None
    reach = f"for light meeting up to {BOUND_DEPTH} surfaces"
    if grey:
        spectral = (
            f"every spectrum is flat: one band instead of {settings.bands.describe()} "
            f"(image within {SINGLE_BAND_BOUND} ΔE00)"
        )
    elif bands != settings.bands:
        spectral = (
            f"{bands.describe()} instead of {settings.bands.describe()}: with this scene's "
            f"colours their X, Y, Z are within {bound:.2e} of white {reach} (accepted up to "
            f"{FEWER_SAMPLES_BOUND:.2e})"
        )
    elif bound is not None:
        spectral = (
            f"{settings.bands.describe()}: the scene has coloured spectra; spectral error at "
            f"most {bound:.2e} of white in X, Y, Z {reach}; fewer samples would exceed "
            f"{FEWER_SAMPLES_BOUND:.2e}"
        )
    else:
        spectral = f"{settings.bands.describe()}: the scene has coloured spectra"
    items = [
        Item(
            "refraction rays",
            transparent > 0,
            f"{transparent} transparent material(s)" if transparent else "no transparent body",
        ),
        Item(
            "mirror rays",
            mirrors > 0 or transparent > 0,
            ", ".join(
                part
                for part in (
                    f"{mirrors} smoothest opaque material(s) with K_S > 0" if mirrors else "",
                    "transparent bodies reflect (Fresnel)" if transparent else "",
                )
                if part
            )
            or "no surface is smoothest with K_S > 0",
        ),
        Item(
            "shadow rays",
            len(lights) > fill,
            f"{len(lights) - fill} shadowing light(s); not for {fill} fill light(s), lights "
            "behind a surface or outside a spot's cone, or too faint to matter"
            if len(lights) > fill
            else "only fill lights"
            if lights
            else "no lights",
        ),
        Item(
            "spot cones",
            spots > 0,
            f"{spots} spot light(s): points outside a cone skip that light"
            if spots
            else "no spot lights",
        ),
        Item(
            "fog",
            scene["fog"] is not None,
            f"fog distance {scene['fog']:g}" if scene["fog"] is not None else "no fog",
        ),
        Item("spectral samples", not grey, spectral),
        Item(
            "anti-aliasing",
            aa and not effects.on,
            (
                "not used: the distributed sampler estimates each pixel (a box over the pixel)"
                if effects.on
                else "adaptive supersampling where a pixel's corners differ by more than "
                f"{settings.aa_threshold:g}"
                if aa
                else "off (--no-aa)"
            ),
        ),
        *effects.items,
        Item(
            "adaptive depth control",
            True,
            f"secondary and shadow rays that could add less than {settings.depth_threshold:g} "
            f"are not traced; depth limit {settings.max_depth}",
        ),
        Item(
            "bounding volumes",
            True,
            f"{compiled.object_count} object(s), {compiled.primitive_count} primitive(s) "
            + (
                "in a four-wide bounding volume hierarchy (built only if some ray may walk it)"
                if compiled.object_count > _core.SCAN_MOST_OBJECTS
                else "tested one by one, each by its box first (a hierarchy over at most "
                f"{_core.SCAN_MOST_OBJECTS} objects is one four-wide node, and only adds work)"
            )
            + _buffers(compiled, scene, settings.without),
        ),
    ]
    return RenderPlan(
        tuple(items),
        grey,
        settings,
        bands,
        bound,
        _primary_rays(settings, distributed=effects.on),
        len(lights) - fill,
        effects.on,
    )


@dataclass(frozen=True)
class Effects:
    """The distributed effects a scene turns on (:func:`distributed_effects`)."""

    on: bool
    """Whether any is: then the distributed sampler renders every pixel."""
    items: tuple[Item, ...]


def distributed_effects(
    scene: dict[str, Any], settings: RenderSettings, *, motion: MotionBlur | None = None
) -> Effects:
    """Which distributed effects a scene (``compiled.summary()``) turns on,
    what turns each on, and how its pixels are sampled; with ``motion`` (a
    frame of a sequence), motion blur too.

    Examples
    --------
    >>> pinhole = _core.compile_text("object is gray sphere at (0, 0, 0)", "<string>", ".")
    >>> effects = distributed_effects(pinhole.summary(), RenderSettings())
    >>> effects.on, [item.needed for item in effects.items]
    (False, [False, False, False, False])
    >>> print(effects.items[-1].why)  # doctest: +NORMALIZE_WHITESPACE
    off: no aperture, sized light or glossy surface, so the report's adaptive supersampler
    and the Whitted tracer render it as before (--spp 64 has no effect)
    """
    lens = scene["camera"].get("lens")
    sized = [light for light in scene["lights"] if light["kind"] in ("sphere", "rectangle")]
    glossy = [
        m for m in scene["materials"] if m.get("glossy") and m["roughness"] > MIRROR_ROUGHNESS
    ]
    blurred = motion is not None and motion.on
    on = lens is not None or bool(sized) or bool(glossy) or blurred
    focal = scene["camera"]["focal_length"]
    if lens is not None:
        fx, fy, fz = lens["focus"]
        depth = (
            f"aperture f/{lens['f_number']:g}: a thin lens {focal / lens['f_number']:g} scene "
            f"units across (focal length {focal:g} / N), sharp on the plane through "
            f"({fx:g}, {fy:g}, {fz:g}) parallel to the image"
        )
    else:
        depth = "no aperture statement: a pinhole camera"
    if sized:
        spheres = sum(light["kind"] == "sphere" for light in sized)
        fills = sum(light["fill"] for light in sized)
        shadows = (
            f"{spheres} sphere and {len(sized) - spheres} rectangle light(s) ("
            + "; ".join(_sized_light(light) for light in sized[:4])
            + ("; ..." if len(sized) > 4 else "")
            + "): each ray of a pixel takes a point on each, so shadows have penumbrae"
            + (f" ({fills} of them fill lights, which cast none)" if fills else "")
            + (
                f"; light-sample splitting (--light-samples {settings.light_samples}): "
                f"{settings.light_samples} points and shadow rays on each at every hit, each "
                f"worth 1/{settings.light_samples}"
                if settings.light_samples > 1
                else ""
            )
        )
    else:
        shadows = "no sphere or rectangle lights"
    if glossy:
        transparent = sum(m["transparency"] is not None for m in glossy)
        roughness = ", ".join(sorted({f"{m['roughness']:g}" for m in glossy}))
        gloss = (
            f"{len(glossy)} glossy material(s) (m = {roughness}) reflect into their Beckmann "
            "lobe, importance-sampled"
            + (f"; {transparent} transparent one(s) refract into it too" if transparent else "")
        )
    else:
        gloss = "no glossy material that is not smoothest"
    if not on:
        sampler = (
            "off: no aperture, sized light or glossy surface, so the report's adaptive "
            f"supersampler and the Whitted tracer render it as before (--spp {settings.spp} "
            "has no effect)"
        )
    elif settings.spp_lab_error is not None:
        luminance = (
            f" and its luminance's below {settings.spp_error:g} of its mean"
            if settings.spp_error is not None
            else ""
        )
        sampler = (
            "adaptive by colour: a pixel stops once the standard error of its CIELAB colour "
            f"is below {settings.spp_lab_error:g} ΔE*ab{luminance} (at least "
            f"{min(16, settings.spp)} rays, checked every 16, at most {settings.spp}), from an "
            "Owen-scrambled Sobol sequence per pixel and effect: the same image for any "
            "threads, tiles or cluster split"
        )
    elif settings.spp_error is None:
        sampler = (
            f"{settings.spp} rays per pixel (--spp), from an Owen-scrambled Sobol sequence "
            "per pixel and effect: the same image for any threads, tiles or cluster split"
        )
    else:
        sampler = (
            f"adaptive: a pixel stops once its luminance's standard error is below "
            f"{settings.spp_error:g} of its mean (at least {min(16, settings.spp)} rays, checked "
            f"every 16, at most {settings.spp}), from an Owen-scrambled Sobol sequence per "
            "pixel and effect: the same image for any threads, tiles or cluster split"
        )
    blur = () if motion is None else (Item("motion blur", blurred, motion.why()),)
    return Effects(
        on,
        (
            Item("depth of field", lens is not None, depth),
            Item("soft shadows", bool(sized), shadows),
            Item("glossy rays", bool(glossy), gloss),
            *blur,
            Item("distributed sampling", on, sampler),
        ),
    )


def planned_settings(compiled: _core.CompiledScene, settings: RenderSettings) -> RenderSettings:
    """The settings a render uses: with ``settings.plan``, the spectral
    layout the plan chooses (:func:`planned_bands`); otherwise ``settings``.

    Examples
    --------
    >>> grey = _core.compile_text("object is gray sphere at (0, 0, 0)", "<string>", ".")
    >>> planned_settings(grey, RenderSettings()).bands.count
    1
    >>> planned_settings(grey, RenderSettings(plan=False)).bands.count
    6
    """
    if not settings.plan:
        return settings
    bands, _ = planned_bands(compiled.colors(), settings)
    return _with_bands(settings, bands)


def _with_bands(settings: RenderSettings, bands: BandLayout | SampleLayout) -> RenderSettings:
    """``settings`` with the plan's ``bands`` applied (and the plan then
    off, as it has been made), or as they are when the plan keeps theirs."""
    return settings if bands == settings.bands else replace(settings, bands=bands, plan=False)


def all_grey(colors: dict[str, Any]) -> bool:
    """Whether every colour of a scene (``compiled.colors()``: materials,
    lights, ambient, background) is grey, so that every spectrum is flat."""
    everything = [*colors["materials"], *colors["lights"], colors["ambient"], colors["background"]]
    return all(r == g == b for r, g, b in everything)


def planned_bands(
    colors: dict[str, Any], settings: RenderSettings, *, bound_kept: bool = False
) -> tuple[BandLayout | SampleLayout, float | None]:
    """The plan's spectral layout for a scene of these colours, and the
    bound of its spectral error relative to white (0 for one band of a grey
    scene; ``None`` when not worked out: equal bands, too many colours, or a
    rule kept without ``bound_kept``).

    One band when every colour is grey (flat spectra: any layout gives the
    same picture, to rounding); a shipped rule of fewer samples than the one
    asked for when its error for these colours is proven within
    ``portray.spectral_bound.FEWER_SAMPLES_BOUND`` of white."""
    if settings.bands.count == 1:
        return settings.bands, None
    if all_grey(colors):
        return BandLayout.equal(1), 0.0
    shipped = [SampleLayout.optimised(count) for count in SAMPLE_COUNTS]
    if not isinstance(settings.bands, SampleLayout) or settings.bands not in shipped:
        return settings.bands, None
    return fewest_samples(colors, settings.bands, bound_kept=bound_kept)


def _sized_light(light: dict[str, Any]) -> str:
    """A sized light as the plan names it: its shape, size and place."""
    x, y, z = light["position"]
    if light["kind"] == "sphere":
        return f"radius {light['radius']:g} at ({x:g}, {y:g}, {z:g})"
    return f"{light['width']:g} x {light['height']:g} at ({x:g}, {y:g}, {z:g})"


def _primary_rays(settings: RenderSettings, *, distributed: bool = False) -> tuple[int, int]:
    """The fewest and the most primary rays: one per pixel without
    supersampling; with it, one through every pixel corner, and at most
    every point of each tile's refinement lattice besides (2^depth points
    per pixel side; the tiles' borders are traced once for the corners, by
    each tile for the finer points). With the distributed effects, ``spp``
    a pixel, or from 16 (at most ``spp``) to ``spp`` when adaptive."""
    x, y, width, height = settings.region or (0, 0, settings.width, settings.height)
    if distributed:
        pixels = width * height
        adaptive = settings.spp_error is not None or settings.spp_lab_error is not None
        least = min(16, settings.spp) if adaptive else settings.spp
        return pixels * least, pixels * settings.spp
    if settings.aa_threshold is None:
        return width * height, width * height
    step = 1 << settings.aa_depth
    low = (width + 1) * (height + 1)
    high = low
    for top in range(y, y + height, settings.tile_size):
        rows = min(settings.tile_size, y + height - top)
        for left in range(x, x + width, settings.tile_size):
            columns = min(settings.tile_size, x + width - left)
            high += (step * columns + 1) * (step * rows + 1) - (columns + 1) * (rows + 1)
    return low, high


def _buffers(compiled: _core.CompiledScene, scene: dict[str, Any], without: tuple[str, ...]) -> str:
    """What the plan says of the buffers the tracer builds: a camera buffer
    for the primary rays of any scene with objects and no lens (a lens's
    rays do not start at the pinhole); for shadow rays, one light buffer for
    each point or spot light that casts shadows (in scenes of at most
    ``LIGHT_BUFFER_MOST_OBJECTS`` objects) and one beam buffer for each
    beam, the first ``LIGHT_BUFFER_MOST_LIGHTS`` of them (sized lights take
    none: their shadow rays go to points all over them)."""
    parts = []
    lens = scene["camera"].get("lens") is not None
    if compiled.object_count and "camera-buffer" not in without and not lens:
        parts.append(
            "; primary rays test only the objects of their cell of a camera buffer "
            "(each cell of the image lists the objects whose boxes show there)"
        )
    if "light-buffer" in without or not compiled.object_count:
        return "".join(parts)
    many = compiled.object_count > _core.LIGHT_BUFFER_MOST_OBJECTS
    shadowing = [
        light
        for light in scene["lights"]
        if not light["fill"] and light["kind"] not in ("sphere", "rectangle")
    ]
    if many and any(light["kind"] != "beam" for light in shadowing):
        parts.append(
            f"; no light buffers for point or spot lights (more than "
            f"{_core.LIGHT_BUFFER_MOST_OBJECTS:,} objects: their shadow rays walk the hierarchy)"
        )
    # As the tracer takes them: the first LIGHT_BUFFER_MOST_LIGHTS in order,
    # of them the first BEAM_BUFFER_MOST_BEAMS beams.
    most, most_beams = _core.LIGHT_BUFFER_MOST_LIGHTS, _core.BEAM_BUFFER_MOST_BEAMS
    candidates = [light for light in shadowing if light["kind"] == "beam" or not many]
    buffered: list[dict[str, Any]] = []
    beams = 0
    for light in candidates:
        beam = light["kind"] == "beam"
        if len(buffered) < most and not (beam and beams >= most_beams):
            buffered.append(light)
            beams += beam
    points = len(buffered) - beams
    if len(buffered) < len(candidates):
        parts.append(
            f"; buffers for {len(buffered):,} of the {len(candidates):,} lights that could take "
            f"one (at most {most:,}, of them {most_beams} beams; the others walk the hierarchy)"
        )
    if points:
        side = _core.LIGHT_BUFFER_RESOLUTION
        parts.append(
            f"; a light buffer of 6 x {side} x {side} direction cells for each of "
            f"{points} point or spot light(s)"
        )
    if beams:
        parts.append(
            f"; a beam buffer across each of {beams} beam(s), its cells listing "
            "the objects in their column along the beam"
        )
    if points or beams:
        parts.append(": shadow rays test only their cell's objects")
    return "".join(parts)


def explain_counters(counters: dict[str, int], seconds: float) -> str:
    """The work a render measured, for ``--explain``."""
    rays = {k: v for k, v in counters.items() if k.endswith("_rays")}
    lines = [f"measured ({seconds:.3f} s):"]
    for name, value in rays.items():
        lines.append(f"  {name.replace('_', ' ')}: {value:,}")
    skipped = [
        ("boxes_tested", "bounding boxes tested"),
        ("boxes_missed", "bounding boxes missed (their contents never looked at)"),
        ("objects_tested", "objects intersected"),
        ("light_buffered", "shadow rays answered from a light buffer (no hierarchy walk)"),
        ("camera_buffered", "primary rays answered from the camera buffer (no hierarchy walk)"),
        ("convex_skipped", "shadow rays not testing the convex primitive they leave"),
        ("refined_pixels", "pixels refined by supersampling"),
        ("depth_culled", "secondary rays not traced (adaptive depth control, depth limit)"),
        ("shadows_culled", "shadow rays not traced (too faint to matter)"),
        ("lights_behind", "shadow rays not needed: light behind the surface"),
        ("lights_outside_cone", "shadow rays not needed: outside a spot's cone"),
        ("fill_unshadowed", "shadow rays not needed: fill light"),
        ("non_finite_samples", "samples not finite, set to zero"),
        ("saturated_samples", "samples beyond float32, saturated"),
    ]
    # The distributed sampler's, for the renders it made.
    if counters.get("distributed_pixels"):
        skipped += [
            ("distributed_pixels", "pixels estimated by the distributed sampler"),
            ("stopped_early", "of them, pixels that met --spp-error before --spp rays"),
            ("light_samples", "points drawn on sized lights"),
            ("lobe_samples", "rays drawn from glossy lobes (among the reflection and refraction)"),
        ]
    for name, label in skipped:
        if name in counters:
            lines.append(f"  {label}: {counters[name]:,}")
    return "\n".join(lines)

"""A Mitsuba 3 integrator restricted to the light paths portray traces, so
that the two renderers estimate the same quantity: at every surface the
direct light of every emitter (Mitsuba's emitter sampling and BSDF
evaluation), continued only through delta (mirror, dielectric) and glossy
BSDFs, never from a diffuse one (portray is a Whitted tracer with
distributed effects, not a path tracer: no diffuse interreflection, no
caustics).

What portray defines and Mitsuba has no plugin for is written here from
docs/optics.md, on Mitsuba's rays, distances and Fresnel function:
- a transparent body absorbs 2^(-t/h) along a chord t inside it;
- shadow rays pass straight through transparent bodies, times 1 - F at each
  surface (F: Mitsuba's unpolarised dielectric Fresnel) and the absorption;
- fog of distance D takes each viewing segment in air of length t toward
  the background B: I 2^(-t/D) + B (1 - 2^(-t/D)); shadow rays see none;
- rays that leave the scene see B, which lights nothing;
- lights with a shape (a sphere, a rectangle) are not seen by any ray:
  portray's lights are not objects.
"""

from __future__ import annotations

import math
from typing import Any

import drjit as _drjit
import mitsuba as _mitsuba

# Mitsuba's stubs describe its JIT variants (drjit.auto.ad types); under
# scalar_spectral its values are plain floats, so it is used untyped here.
dr: Any = _drjit
mi: Any = _mitsuba

MAX_DEPTH = 10


def _has(flags: Any, flag: Any) -> bool:
    return bool(mi.has_flag(flags, flag))


class PortrayPaths(mi.SamplingIntegrator):  # type: ignore[misc]
    """The integrator; ``media`` maps a shape's id to its body's
    (refractive index, absorption coefficient ln 2 / h), ``fog`` is D or
    None, ``background`` a Mitsuba spectrum dictionary."""

    def __init__(
        self, media: dict[str, tuple[float, float]], fog: float | None, background: dict[str, Any]
    ) -> None:
        super().__init__(mi.Properties())
        self.media = media
        self.fog = fog
        self.background = mi.load_dict(background)

    def _background(self, wavelengths: Any) -> Any:
        where = mi.SurfaceInteraction3f()
        where.wavelengths = wavelengths
        return self.background.eval(where)

    def _next_surface(self, scene: Any, ray: Any) -> tuple[Any, float]:
        """The first hit that is not a light's shape, and its distance."""
        travelled = 0.0
        while True:
            hit = scene.ray_intersect(ray)
            if not hit.is_valid():
                return hit, math.inf
            travelled += float(hit.t)
            if not hit.shape.is_emitter():
                return hit, travelled
            ray = hit.spawn_ray(ray.d)

    def _transmission(self, scene: Any, start: Any, target: Any) -> float:
        """What reaches ``start`` from ``target`` along a shadow ray."""
        weight = 1.0
        ray = start.spawn_ray_to(target)
        entered_at: dict[str, float] = {}
        travelled = 0.0
        while True:
            hit = scene.ray_intersect(ray)
            if not hit.is_valid():
                return weight
            travelled += float(hit.t)
            ray_next = hit.spawn_ray_to(target)
            if hit.shape.is_emitter():
                ray = ray_next
                continue
            name = hit.shape.id()
            if name not in self.media:
                return 0.0
            index, absorption = self.media[name]
            cosine = -float(dr.dot(ray.d, hit.n))
            reflectance = float(mi.fresnel(mi.Float(cosine), mi.Float(index))[0])
            weight *= 1.0 - reflectance
            if cosine > 0:
                entered_at[name] = travelled
            else:
                weight *= math.exp(-absorption * (travelled - entered_at.pop(name, 0.0)))
            if weight == 0.0:
                return 0.0
            ray = ray_next

    def _direct(self, scene: Any, sampler: Any, hit: Any, bsdf: Any, wavelengths: Any) -> Any:
        light = mi.Spectrum(0.0)
        context = mi.BSDFContext()
        for emitter in scene.emitters():
            sample, weight = emitter.sample_direction(hit, sampler.next_2d())
            if float(sample.pdf) <= 0.0:
                continue
            value = bsdf.eval(context, hit, hit.to_local(sample.d))
            if float(dr.max(value * weight)) <= 0.0:
                continue
            target = sample.p if math.isfinite(float(sample.dist)) else hit.p + sample.d * 1e7
            light += value * weight * self._transmission(scene, hit, target)
        return light

    def sample(
        self,
        scene: Any,
        sampler: Any,
        ray: Any,
        medium: Any = None,
        active: Any = True,
    ) -> tuple[Any, Any, list[Any]]:
        radiance = mi.Spectrum(0.0)
        weight = mi.Spectrum(1.0)
        inside: list[str] = []
        ray = mi.Ray3f(ray)
        for _ in range(MAX_DEPTH):
            hit, distance = self._next_surface(scene, ray)
            if inside:
                weight *= math.exp(-self.media[inside[-1]][1] * distance)
            elif self.fog is not None:
                kept = 0.0 if math.isinf(distance) else 2.0 ** (-distance / self.fog)
                radiance += weight * self._background(ray.wavelengths) * (1.0 - kept)
                weight *= kept
            if not hit.is_valid():
                if self.fog is None and not inside:
                    radiance += weight * self._background(ray.wavelengths)
                break
            bsdf = hit.bsdf(ray)
            flags = bsdf.flags()
            if _has(flags, mi.BSDFFlags.Smooth):
                radiance += weight * self._direct(scene, sampler, hit, bsdf, ray.wavelengths)
            if not (_has(flags, mi.BSDFFlags.Delta) or _has(flags, mi.BSDFFlags.Glossy)):
                break
            sampled, factor = bsdf.sample(
                mi.BSDFContext(), hit, sampler.next_1d(), sampler.next_2d()
            )
            if float(sampled.pdf) <= 0.0 or float(dr.max(factor)) <= 0.0:
                break
            weight *= factor
            if _has(sampled.sampled_type, mi.BSDFFlags.Transmission):
                name = hit.shape.id()
                if inside and inside[-1] == name:
                    inside.pop()
                else:
                    inside.append(name)
            ray = hit.spawn_ray(hit.to_world(sampled.wo))
        return radiance, mi.Bool(True), []

    def aov_names(self) -> list[str]:
        return []

    def to_string(self) -> str:
        return "PortrayPaths[]"

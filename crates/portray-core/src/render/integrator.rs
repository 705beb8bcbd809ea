//! Whitted's recursive ray tracing with the optical model of report 4.3:
//! `I = K_D (I_A + I_D) + I_S + I_R + I_T` per band (see docs/optics.md).

use smallvec::SmallVec;

use super::beam_buffer::BeamBuffer;
use super::camera::PinholeCamera;
use super::camera_buffer::CameraBuffer;
use super::coherence::Recorder;
use super::csg::{Crossing, Span};
use super::direct::{light_at, LightGeometry, SurfacePoint};
use super::light_buffer::{Candidate, LightBuffer};
use super::materials::{LightShape, Lighting, RenderLight, RenderMaterial};
use super::microfacet::{glossy_highlight, sample_dielectric, sample_reflection};
use super::optics::{fresnel_dielectric, fresnel_of_index};
use super::ray::Ray;
use super::sampler::{sample_1d, sample_2d, Dimensions, SEED};
use super::shortcuts::Shortcuts;
use super::sized_lights::sample_sphere;
use super::spectrum::Spectrum;
use super::statistics::Counters;
use super::world::{ObjectCrossing, Objects, World, SCAN_MOST_OBJECTS};
use super::Region;
use crate::geometry::Vector3;

/// Transparent bodies the ray is inside: (object, material), innermost last.
pub type Media = SmallVec<[(u32, u32); 4]>;

/// What one worker carries from ray to ray: its counters, and for each
/// light the object that last blocked a shadow ray to it (the shadow cache
/// of Haines and Greenberg, 1986). Neighbouring shadow rays are mostly
/// blocked by the same object, and testing it first skips the traversal.
/// Any opaque blocker gives the same answer, so the image does not depend
/// on the order in which rays are traced.
pub struct TraceState {
    pub counters: Counters,
    last_blockers: Vec<u32>,
    /// The lights' geometry at the point being shaded (kept to reuse its memory).
    lights_at_point: LightGeometry,
    /// The pixel sample being traced, whose numbers the distributed
    /// effects draw (by ray depth, `sampler::Dimensions`).
    pub sample: SamplePoint,
    /// With a [`Recorder`]: the first later frame in which the sample
    /// being traced may differ (`u32::MAX`: none), narrowed by each of its
    /// rays (coherence.rs).
    pub valid_until: u32,
}

/// Which pixel, and which of its samples, a ray tree belongs to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SamplePoint {
    pub pixel: (u32, u32),
    pub index: u32,
}

impl SamplePoint {
    /// Its two numbers of the pattern that starts at `dimension`.
    #[inline]
    pub fn pair(self, dimension: u32) -> [f64; 2] {
        sample_2d(self.pixel, self.index, dimension, SEED)
    }

    /// Its number of the pattern `dimension`.
    #[inline]
    pub fn single(self, dimension: u32) -> f64 {
        sample_1d(self.pixel, self.index, dimension, SEED)
    }
}

impl TraceState {
    pub fn new(light_count: usize) -> Self {
        TraceState {
            counters: Counters::default(),
            valid_until: u32::MAX,
            last_blockers: vec![u32::MAX; light_count],
            lights_at_point: LightGeometry::default(),
            sample: SamplePoint::default(),
        }
    }
}

pub struct Integrator<'a, const N: usize> {
    pub world: &'a World,
    pub lighting: &'a Lighting<N>,
    pub max_depth: u32,
    /// Adaptive depth control: rays whose largest possible contribution to
    /// the pixel is below this are not traced.
    pub depth_threshold: f64,
    pub shortcuts: Shortcuts,
    /// Each light's buffer of shadow-ray candidates (point, spot and beam
    /// lights that cast shadows), built by [`light_buffers`].
    pub light_buffers: Vec<Option<ShadowBuffer>>,
    /// The primary rays' buffer of candidate objects, built by
    /// [`camera_buffer`].
    pub camera_buffer: Option<CameraBuffer>,
    /// Where the distributed effects' numbers come from.
    pub dimensions: Dimensions,
    /// Points drawn on each sized light at every hit (light-sample
    /// splitting, `RenderSettings::light_samples`); 1 for one a path.
    pub light_samples: u32,
    /// A sequence's recording of what each ray met (coherence.rs); `None`
    /// for a plain render.
    pub recorder: Option<&'a Recorder<'a>>,
}

/// The camera buffer of a render's primary rays. Scenes of few objects take
/// one too: a ray then tests only the objects whose boxes show at its cell
/// (spotlit's four: 10% of its render). Rays from a lens do not start at
/// the pinhole the buffer's cells are seen from: none then.
pub fn camera_buffer(
    world: &World,
    camera: &PinholeCamera,
    region: Region,
    shortcuts: Shortcuts,
) -> Option<CameraBuffer> {
    (shortcuts.camera_buffer && world.object_count() > 0 && !camera.has_lens())
        .then(|| CameraBuffer::new(camera, region, &world.object_bounds, world.magnitude))
}

/// A light's buffer of shadow-ray candidates.
pub enum ShadowBuffer {
    /// Around a point or spot light: cells of directions from it.
    Point(LightBuffer),
    /// Across a beam: cells of the columns along it.
    Beam(BeamBuffer),
}

impl ShadowBuffer {
    /// Whether some cell sends its rays to the hierarchy.
    pub fn defers(&self) -> bool {
        match self {
            ShadowBuffer::Point(buffer) => buffer.defers(),
            ShadowBuffer::Beam(buffer) => buffer.defers(),
        }
    }
}

/// The light buffer of each light that casts shadows (point and spot lights
/// in scenes of at most `light_buffer::MOST_OBJECTS` objects, beams in any;
/// fill lights cast none; a sized light's shadow rays go to points all over
/// it, not from one point), built on the render's threads.
pub fn light_buffers<const N: usize>(
    world: &World,
    lighting: &Lighting<N>,
    shortcuts: Shortcuts,
) -> Vec<Option<ShadowBuffer>> {
    use rayon::prelude::*;
    let buffered = |light: &super::materials::RenderLight<N>| {
        shortcuts.light_buffer
            && !light.fill
            && light.sized.is_none()
            && world.object_count() > 0
            && (matches!(light.shape, LightShape::Beam)
                || world.object_count() <= super::light_buffer::MOST_OBJECTS)
    };
    // The first `MOST_LIGHTS` lights that cast shadows, of them the first
    // `MOST_BEAMS` beams.
    let (mut taken, mut beams) = (0, 0);
    let chosen: Vec<bool> = lighting
        .lights
        .iter()
        .map(|light| {
            let beam = matches!(light.shape, LightShape::Beam);
            let chosen = buffered(light)
                && taken < super::light_buffer::MOST_LIGHTS
                && !(beam && beams >= super::beam_buffer::MOST_BEAMS);
            taken += usize::from(chosen);
            beams += usize::from(chosen && beam);
            chosen
        })
        .collect();
    if taken == 0 {
        return lighting.lights.iter().map(|_| None).collect();
    }
    let opaque_primitive = |primitive: u32| {
        let material = world.primitives[primitive as usize].material;
        lighting.materials[material as usize].transparency.is_none()
    };
    let opaque: Vec<bool> = (0..world.object_count() as u32)
        .map(|object| match world.single_primitive(object) {
            Some(primitive) => opaque_primitive(primitive),
            None => world.every_primitive(object, opaque_primitive),
        })
        .collect();
    let listable = |object: u32| opaque[object as usize];
    lighting
        .lights
        .par_iter()
        .zip(chosen)
        .map(|(light, chosen)| {
            chosen.then(|| match light.shape {
                LightShape::Beam => ShadowBuffer::Beam(BeamBuffer::new(
                    -light.axis,
                    &world.object_bounds,
                    listable,
                    world.magnitude,
                )),
                _ => {
                    let size = light.position.to_array().map(f64::abs);
                    let largest = size[0].max(size[1]).max(size[2]).max(world.magnitude);
                    ShadowBuffer::Point(LightBuffer::new(
                        light.position,
                        &world.object_bounds,
                        listable,
                        4.0 * largest,
                    ))
                }
            })
        })
        .collect()
}

impl<const N: usize> Integrator<'_, N> {
    /// The transparent bodies that contain `point`.
    pub fn media_at(&self, point: Vector3) -> Media {
        let mut media = Media::new();
        for object in 0..self.world.object_count() as u32 {
            if !self.world.object_bounds[object as usize]
                .contains(&crate::geometry::Bounds3::from_point(point), 0.0)
            {
                continue;
            }
            if self.world.contains(object, point) {
                if let Some(material) = self.transparent_material_of(object, point) {
                    media.push((object, material));
                }
            }
        }
        media
    }

    fn transparent_material_of(&self, object: u32, point: Vector3) -> Option<u32> {
        // The material of the surface one would cross leaving the body.
        let ray = Ray::new(point, Vector3::new(0.0, 1.0, 0.0));
        let spans = self.world.object_spans(object, &ray, 0.0, f64::INFINITY);
        let exit = spans.first()?.exit;
        let material = self.world.primitives.get(exit.primitive as usize)?.material;
        self.lighting.materials[material as usize]
            .transparency
            .as_ref()
            .map(|_| material)
    }

    fn refractive_index(&self, media: &Media) -> f64 {
        media.last().map_or(1.0, |&(_, material)| {
            self.lighting.materials[material as usize]
                .transparency
                .as_ref()
                .map_or(1.0, |t| t.refractive_index)
        })
    }

    /// The radiance arriving along `-ray.direction` at the ray's origin.
    /// `extent` is the size of the object the ray leaves (0 for the camera):
    /// it sets how near a hit may be before it is an echo of that surface.
    #[inline]
    pub fn radiance(
        &self,
        ray: &Ray,
        media: &Media,
        extent: f64,
        depth: u32,
        weight: f64,
        trace: &mut TraceState,
    ) -> Spectrum<N> {
        self.radiance_among(ray, self.objects(), media, (extent, depth, weight), trace)
    }

    /// [`Integrator::radiance`] for the primary ray through image position
    /// `(x, y)`, which starts at the camera: its camera buffer cell's
    /// objects are all it can meet.
    pub fn camera_radiance(
        &self,
        ray: &Ray,
        (x, y): (f64, f64),
        media: &Media,
        trace: &mut TraceState,
    ) -> Spectrum<N> {
        let listed = self
            .camera_buffer
            .as_ref()
            .and_then(|buffer| Some((buffer.candidates_at(x, y)?, buffer.margin)));
        let objects = match listed {
            Some((candidates, margin)) => {
                trace.counters.camera_buffered += 1;
                Objects::Listed { candidates, margin }
            }
            None => self.objects(),
        };
        self.radiance_among(ray, objects, media, (0.0, 0, 1.0), trace)
    }

    /// Whether some ray of the render may walk the hierarchy (a ray that
    /// no buffer answers, in a scene of more objects than are tested one
    /// by one): if none can, the render need not build it.
    pub fn may_walk_hierarchy(&self) -> bool {
        if !self.shortcuts.hierarchy || self.world.object_count() <= SCAN_MOST_OBJECTS {
            return false;
        }
        let secondary = || {
            self.lighting.materials.iter().any(|material| {
                material.mirror || material.glossy || material.transparency.is_some()
            })
        };
        let primary = || self.camera_buffer.as_ref().is_none_or(CameraBuffer::defers);
        let shadow = || {
            self.lighting
                .lights
                .iter()
                .zip(&self.light_buffers)
                .any(|(light, buffer)| buffer.as_ref().map_or(!light.fill, ShadowBuffer::defers))
        };
        // Without these, shadow rays that no buffer answers are traced anyway.
        let shortcuts = self.shortcuts;
        let traced_anyway =
            !(shortcuts.fill_lights && shortcuts.lights_behind && shortcuts.spot_cones);
        traced_anyway || secondary() || primary() || shadow()
    }

    /// How rays that no buffer answers find their objects.
    fn objects(&self) -> Objects<'static> {
        if self.shortcuts.hierarchy {
            Objects::Hierarchy
        } else {
            Objects::Every
        }
    }

    /// [`Integrator::radiance`] with the ray meeting the objects `objects`
    /// says.
    fn radiance_among(
        &self,
        ray: &Ray,
        objects: Objects,
        media: &Media,
        (extent, depth, weight): (f64, u32, f64),
        trace: &mut TraceState,
    ) -> Spectrum<N> {
        let epsilon = self.world.epsilon(ray.origin, extent);
        let hits = self.world.closest_crossings_counted(
            ray,
            epsilon,
            f64::INFINITY,
            objects,
            &mut trace.counters,
        );
        if let Some(recorder) = self.recorder {
            let end = hits.first().map_or(f64::INFINITY, |hit| hit.crossing.t);
            trace.valid_until =
                trace
                    .valid_until
                    .min(recorder.ray_valid_until(ray, end, hits.len()));
        }
        let lighting = self.lighting;
        let Some(first) = hits.first() else {
            return lighting.background;
        };
        let t = first.crossing.t;
        let t_last = hits.last().map_or(t, |hit| hit.crossing.t);
        let transparent_material = |hit: &ObjectCrossing| {
            let material = self.world.primitives[hit.crossing.primitive as usize].material;
            lighting.materials[material as usize]
                .transparency
                .is_some()
                .then_some(material)
        };

        // The ray may be inside a body it was not known to be in (it started
        // on that body's surface): leaving the body proves it.
        // Copied as the slice it is (SmallVec's `clone` pushes item by item).
        let mut before = Media::from_slice(media);
        for hit in &hits {
            if !hit.entering && !before.iter().any(|(object, _)| *object == hit.object) {
                if let Some(material) = transparent_material(hit) {
                    before.push((hit.object, material));
                }
            }
        }
        // The media beyond the interface: every crossing of the cluster applies.
        let mut after = Media::from_slice(&before);
        for hit in &hits {
            if hit.entering {
                if let Some(material) = transparent_material(hit) {
                    after.push((hit.object, material));
                }
            } else {
                after.retain(|(object, _)| *object != hit.object);
            }
        }
        let surface = hits.iter().find(|hit| hit.entering).unwrap_or(first);
        let material_index = self.world.primitives[surface.crossing.primitive as usize].material;
        let material = &lighting.materials[material_index as usize];
        let point = ray.at(t);
        let outward = self.world.normal(ray, &first.crossing);
        let facing = if outward.dot(ray.direction) > 0.0 {
            -outward
        } else {
            outward
        };

        let enters_body = surface.entering && material.transparency.is_some();
        let surface_extent = self.world.object_extent(first.object);
        // Every primitive is a convex solid: a shadow ray leaving one on the
        // outside of its surface cannot meet it again, so it is not tested.
        let convex = (self.shortcuts.convex_exit
            && hits.len() == 1
            && self.world.single_primitive(first.object).is_some())
        .then_some((first.object, outward));
        let local = self.shade(
            ray,
            point,
            facing,
            convex,
            material,
            &before,
            &after,
            enters_body,
            (t_last - t, surface_extent),
            depth,
            weight,
            trace,
        );

        // The segment from the ray's origin to the surface.
        match before.last() {
            None => match lighting.fog_distance {
                Some(distance) => {
                    let keep = (-t / distance).exp2();
                    local * keep + lighting.background * (1.0 - keep)
                }
                None => local,
            },
            Some(&(_, inside)) => match &lighting.materials[inside as usize].transparency {
                Some(transparent) => local * (-transparent.absorption * t).exp(),
                None => local,
            },
        }
    }

    // Kept apart from the search for hits: inlined, the one big function
    // spilled its registers (32 lights 5-7%, csg-heavy 10% slower).
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn shade(
        &self,
        ray: &Ray,
        point: Vector3,
        normal: Vector3,
        convex: Option<(u32, Vector3)>,
        material: &RenderMaterial<N>,
        before: &Media,
        after: &Media,
        enters_body: bool,
        (cluster_depth, extent): (f64, f64),
        depth: u32,
        weight: f64,
        trace: &mut TraceState,
    ) -> Spectrum<N> {
        let lighting = self.lighting;
        let view = -ray.direction;
        let cos_view = normal.dot(view).clamp(0.0, 1.0);
        let n_before = self.refractive_index(before);
        let n_after = self.refractive_index(after);
        let transparent = material.transparency.is_some();
        let eta = n_after / n_before;

        // The specular reflectance at incidence cosine c, per band.
        let reflectance = |cos_incident: f64| -> Spectrum<N> {
            if transparent {
                let fresnel = fresnel_dielectric(cos_incident, eta).0;
                if material.pure {
                    // Coloured at normal incidence, white toward grazing.
                    let normal_fresnel = fresnel_dielectric(1.0, eta).0;
                    let toward_white =
                        ((fresnel - normal_fresnel) / (1.0 - normal_fresnel)).clamp(0.0, 1.0);
                    material
                        .color
                        .map(|c| material.specular * fresnel * (c + (1.0 - c) * toward_white))
                } else {
                    Spectrum::splat(material.specular * fresnel)
                }
            } else if material.pure {
                material
                    .effective_index
                    .map(|index| fresnel_of_index(cos_incident, index))
            } else {
                Spectrum::splat(fresnel_of_index(
                    cos_incident,
                    material.effective_index.0[0],
                ))
            }
        };

        let mut result = Spectrum::ZERO;
        let spawn = self.world.epsilon(point, extent) + cluster_depth;

        // Direct light: diffuse and Cook-Torrance highlights.
        // What the lights left untested could have added, all together.
        let mut culled = 0.0;
        let shortcuts = self.shortcuts;
        // Every light's direction, distance and highlight factors at once.
        let surface = SurfacePoint {
            point,
            normal,
            view,
            cos_view,
            specular: material.specular > 0.0,
            roughness: material.roughness,
            fresnel_index: Some(material.effective_index.0[0]).filter(|index| {
                !transparent && !material.pure && *index > 1.0 && index.is_finite()
            }),
        };
        // Four lights or more, four at a time (the rest one by one below).
        let vectorised = (lighting.lights.len() >= 4).then(|| {
            let mut geometry = std::mem::take(&mut trace.lights_at_point);
            let count = geometry.compute(&lighting.table, &surface);
            (geometry, count)
        });
        for (light_index, light) in lighting.lights.iter().enumerate() {
            // Without the shortcut that skips a light, its shadow ray is
            // traced all the same and its answer thrown away.
            let trace_anyway = |to_light: Vector3, distance: f64, trace: &mut TraceState| {
                trace.counters.shadow_rays += 1;
                let end = self.shadow_end(light.position, distance);
                let _ = self.transmittance(
                    &Ray::new(point, to_light),
                    spawn,
                    end,
                    None,
                    &mut trace.counters,
                );
            };
            // A sized light gives `light_samples` points here, each worth
            // its share of the light (light-sample splitting); every other
            // light one, worth all of it (a factor of exactly 1).
            let splits = if light.sized.is_some() {
                self.light_samples
            } else {
                1
            };
            let share = 1.0 / f64::from(splits);
            for split in 0..splits {
                let at = match &vectorised {
                    Some((geometry, count)) if light_index < *count && light.sized.is_none() => {
                        geometry.light(light_index)
                    }
                    _ => match light.shape {
                        LightShape::Beam => light_at(true, -light.axis, light.axis, -2.0, &surface),
                        LightShape::Point => {
                            light_at(false, light.position, light.axis, -2.0, &surface)
                        }
                        LightShape::Spot { cos_cutoff, .. } => {
                            light_at(false, light.position, light.axis, cos_cutoff, &surface)
                        }
                        LightShape::Sphere { .. } | LightShape::Rectangle(_) => {
                            match self.sized_light_at(light, &surface, depth, split, trace) {
                                Some(at) => at,
                                None => {
                                    // Behind a rectangle, inside a sphere.
                                    trace.counters.lights_behind += 1;
                                    continue;
                                }
                            }
                        }
                    },
                };
                let distance = at.distance;
                if distance == 0.0 {
                    continue;
                }
                let to_light = at.direction;
                let mut irradiance = light.emission * at.falloff;
                if let LightShape::Spot {
                    cos_cutoff,
                    concentration,
                } = light.shape
                {
                    let cos_axis = at.cos_axis;
                    if cos_axis < cos_cutoff {
                        trace.counters.lights_outside_cone += 1;
                        if !shortcuts.spot_cones && !light.fill {
                            trace_anyway(to_light, distance, trace);
                        }
                        continue;
                    }
                    irradiance *= concentration.of(cos_axis);
                }
                let cos_light = at.cos_light;
                if cos_light <= 0.0 {
                    trace.counters.lights_behind += 1;
                    if !shortcuts.lights_behind && !light.fill {
                        trace_anyway(to_light, distance, trace);
                    }
                    continue;
                }
                // What the light would give, unshadowed: diffuse and highlight.
                let diffuse = irradiance * (cos_light * material.diffuse);
                let mut highlight = Spectrum::ZERO;
                let highlight_factor = at.highlight;
                if material.glossy {
                    // The same BRDF as the lobe's reflected rays (microfacet.rs).
                    if material.specular > 0.0 {
                        let (factor, cos_half) =
                            glossy_highlight(view, to_light, normal, material.roughness);
                        if factor > 0.0 {
                            highlight = irradiance * reflectance(cos_half) * factor;
                        }
                    }
                } else if material.specular > 0.0 && highlight_factor > 0.0 {
                    let fresnel = match surface.fresnel_index {
                        Some(_) => Spectrum::splat(at.fresnel),
                        None => reflectance(at.cos_half),
                    };
                    highlight = irradiance * fresnel * highlight_factor;
                }
                let unshadowed = (diffuse * material.color + highlight) * share;
                // Adaptive depth control for shadow rays too: lights that could
                // add less than the threshold to the pixel, all of them together,
                // are not tested (one dim light may be left out, thirty-two are
                // not: their sum would show).
                let could_add = weight * unshadowed.max_value();
                if shortcuts.faint_lights && culled + could_add < self.depth_threshold {
                    culled += could_add;
                    trace.counters.shadows_culled += 1;
                    continue;
                }
                let mut transmitted = Spectrum::splat(1.0);
                if light.fill {
                    trace.counters.fill_unshadowed += 1;
                    if !shortcuts.fill_lights {
                        trace_anyway(to_light, distance, trace);
                    }
                } else {
                    trace.counters.shadow_rays += 1;
                    let shadow = Ray::new(point, to_light);
                    let end = self.shadow_end(light.position, distance);
                    if let Some(recorder) = self.recorder {
                        trace.valid_until = trace
                            .valid_until
                            .min(recorder.segment_valid_until(&shadow, end));
                    }
                    let skipped = convex
                        .filter(|(_, outward)| outward.dot(to_light) > 0.0)
                        .map(|(object, _)| object);
                    if skipped.is_some() {
                        trace.counters.convex_skipped += 1;
                    }
                    let cached = trace.last_blockers[light_index];
                    if shortcuts.shadow_cache
                        && cached != u32::MAX
                        && Some(cached) != skipped
                        && self.blocks(cached, &shadow, spawn, end)
                    {
                        continue;
                    }
                    // The candidates, and how far from the light they may begin.
                    let buffered =
                        self.light_buffers[light_index]
                            .as_ref()
                            .and_then(|buffer| match buffer {
                                ShadowBuffer::Point(buffer) => {
                                    let listed = match at.cell {
                                        Some(cell) => buffer.candidates_in(cell)?,
                                        None => buffer.candidates(-to_light)?,
                                    };
                                    Some((listed, distance + buffer.margin))
                                }
                                ShadowBuffer::Beam(buffer) => {
                                    let (listed, depth) = buffer.candidates(point)?;
                                    Some((listed, depth + buffer.margin))
                                }
                            });
                    let outcome = match buffered {
                        Some((listed, reach)) => {
                            trace.counters.light_buffered += 1;
                            let within = (spawn, end, reach);
                            match self.first_blocker(listed, &shadow, within, skipped, trace) {
                                Some(blocker) => Err(blocker),
                                None => Ok(Spectrum::splat(1.0)),
                            }
                        }
                        None => {
                            self.transmittance(&shadow, spawn, end, skipped, &mut trace.counters)
                        }
                    };
                    match outcome {
                        Ok(transmittance) => {
                            if let Some(recorder) = self.recorder {
                                // Through transparent bodies: their factors are
                                // multiplied in the order the hierarchy visits them.
                                if transmittance != Spectrum::splat(1.0) {
                                    trace.valid_until =
                                        trace.valid_until.min(recorder.order_valid_until());
                                }
                            }
                            transmitted = transmittance
                        }
                        Err(blocker) => {
                            trace.last_blockers[light_index] = blocker;
                            continue;
                        }
                    }
                }
                result += unshadowed * transmitted;
            }
        }
        if let Some((geometry, _)) = vectorised {
            trace.lights_at_point = geometry;
        }
        if material.diffuse > 0.0 {
            result += lighting.ambient * material.color * material.diffuse;
        }
        if material.glossy {
            let media = (before, after);
            let at = (point, normal, spawn, extent);
            let lobe = self.glossy_ray(
                ray,
                at,
                material,
                media,
                enters_body,
                eta,
                depth,
                weight,
                reflectance,
                trace,
            );
            return result + lobe;
        }

        // Refraction, and reflection for smoothest surfaces and under TIR.
        let mut reflect_weight: Option<Spectrum<N>> =
            material.mirror.then(|| reflectance(cos_view));
        if transparent && depth < self.max_depth {
            let (fresnel, cos_transmitted) = fresnel_dielectric(cos_view, eta);
            match cos_transmitted {
                Some(cos_t) => {
                    let transmission = material.specular * (1.0 - fresnel);
                    // Light passing into the body is filtered by its colour.
                    let filter = if enters_body {
                        material.color
                    } else {
                        Spectrum::splat(1.0)
                    };
                    let child_weight = weight * transmission * filter.max_value();
                    if self.worth_tracing(child_weight) {
                        let ratio = 1.0 / eta;
                        let direction = ray.direction * ratio + normal * (ratio * cos_view - cos_t);
                        let refracted = Ray::new(point, normalize(direction));
                        trace.counters.refraction_rays += 1;
                        let moved = Ray::new(refracted.at(spawn), refracted.direction);
                        result +=
                            self.radiance(&moved, after, extent, depth + 1, child_weight, trace)
                                * filter
                                * transmission;
                    } else {
                        trace.counters.depth_culled += 1;
                    }
                }
                None => reflect_weight = Some(Spectrum::splat(material.specular)),
            }
        }
        if let Some(weights) = reflect_weight {
            let child_weight = weight * weights.max_value();
            if depth < self.max_depth && self.worth_tracing(child_weight) {
                let direction = ray.direction + normal * (2.0 * cos_view);
                let reflected = Ray::new(point, normalize(direction));
                trace.counters.reflection_rays += 1;
                let moved = Ray::new(reflected.at(spawn), reflected.direction);
                result +=
                    self.radiance(&moved, before, extent, depth + 1, child_weight, trace) * weights;
            } else if child_weight > 0.0 {
                trace.counters.depth_culled += 1;
            }
        }
        result
    }

    /// Point `split` drawn on a sized light for the current pixel sample, as
    /// [`light_at`] gives a point light's geometry (its fall-off the
    /// draw's, `sized_lights::LightSample::falloff`); `None` when the draw
    /// gives no light (behind a rectangle, inside a sphere).
    fn sized_light_at(
        &self,
        light: &RenderLight<N>,
        surface: &SurfacePoint,
        depth: u32,
        split: u32,
        trace: &mut TraceState,
    ) -> Option<super::direct::OneLight> {
        let dimension = self.dimensions.light(depth, light.sized?);
        // The light's pattern at `light_samples` points a pixel sample:
        // sample `index`'s are the aligned run from `index * light_samples`,
        // itself stratified (a (0, 2)-sequence's); with one a sample, the
        // sample's own point.
        let index = trace.sample.index * self.light_samples + split;
        let u = sample_2d(trace.sample.pixel, index, dimension, SEED);
        trace.counters.light_samples += 1;
        let drawn = match light.shape {
            LightShape::Sphere { radius } => {
                sample_sphere(surface.point, light.position, radius, u)
            }
            LightShape::Rectangle(rectangle) => rectangle.sample(surface.point, u),
            _ => None,
        }?;
        // A beam's arithmetic takes the direction as given (no point to
        // subtract); then the draw's distance and fall-off.
        let mut at = light_at(true, drawn.direction, light.axis, -2.0, surface);
        at.distance = drawn.distance;
        at.falloff = drawn.falloff;
        Some(at)
    }

    /// The ray a glossy surface sends into its Beckmann lobe for the
    /// current pixel sample (microfacet.rs): reflected off an opaque one;
    /// reflected or refracted, by Fresnel's odds at the drawn microfacet,
    /// at a transparent one. Its weight is `f cos / pdf`, with the Fresnel
    /// factor of the mirror and refraction paths (`reflectance`; `K_S`
    /// under total internal reflection; `K_S` and the body's filter for a
    /// refraction).
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn glossy_ray(
        &self,
        ray: &Ray,
        (point, normal, spawn, extent): (Vector3, Vector3, f64, f64),
        material: &RenderMaterial<N>,
        (before, after): (&Media, &Media),
        enters_body: bool,
        eta: f64,
        depth: u32,
        weight: f64,
        reflectance: impl Fn(f64) -> Spectrum<N>,
        trace: &mut TraceState,
    ) -> Spectrum<N> {
        if depth >= self.max_depth {
            trace.counters.depth_culled += 1;
            return Spectrum::ZERO;
        }
        let view = -ray.direction;
        let sample = trace.sample;
        let u = sample.pair(self.dimensions.lobe(depth));
        let m = material.roughness;
        trace.counters.lobe_samples += 1;
        let drawn = match material.transparency {
            None => sample_reflection(view, normal, m, u)
                .map(|lobe| (lobe, reflectance(lobe.cos_facet) * lobe.weight)),
            Some(_) => {
                let choice = sample.single(self.dimensions.choice(depth));
                sample_dielectric(view, normal, m, eta, u, choice, fresnel_dielectric).map(
                    |(lobe, fresnel)| {
                        let weights = if lobe.refracted {
                            // Light passing into the body is filtered by its colour.
                            let filter = if enters_body {
                                material.color
                            } else {
                                Spectrum::splat(1.0)
                            };
                            filter * (material.specular * lobe.weight)
                        } else if fresnel >= 1.0 {
                            // Total internal reflection, as on the mirror path.
                            Spectrum::splat(material.specular * lobe.weight)
                        } else {
                            // Chosen with probability F: the reflectance over it.
                            reflectance(lobe.cos_facet) * (lobe.weight / fresnel)
                        };
                        (lobe, weights)
                    },
                )
            }
        };
        // A draw that leaves the surface's side carries no light.
        let Some((lobe, weights)) = drawn else {
            return Spectrum::ZERO;
        };
        let child_weight = weight * weights.max_value();
        if !self.worth_tracing(child_weight) {
            if child_weight > 0.0 {
                trace.counters.depth_culled += 1;
            }
            return Spectrum::ZERO;
        }
        let media = if lobe.refracted {
            trace.counters.refraction_rays += 1;
            after
        } else {
            trace.counters.reflection_rays += 1;
            before
        };
        let moved = Ray::new(point + lobe.direction * spawn, lobe.direction);
        self.radiance(&moved, media, extent, depth + 1, child_weight, trace) * weights
    }

    /// Adaptive depth control: whether a secondary ray that could add at
    /// most `weight` to the pixel is traced.
    fn worth_tracing(&self, weight: f64) -> bool {
        if self.shortcuts.adaptive_depth {
            weight >= self.depth_threshold
        } else {
            weight > 0.0
        }
    }

    /// Where a shadow ray toward a light `distance` away stops: short of the
    /// light by the epsilon of its position, or never for a beam.
    fn shadow_end(&self, position: Vector3, distance: f64) -> f64 {
        if distance.is_finite() {
            distance - self.world.epsilon(position, 0.0)
        } else {
            f64::INFINITY
        }
    }

    fn opaque(&self, primitive: u32) -> bool {
        let material = self.world.primitives[primitive as usize].material;
        self.lighting.materials[material as usize]
            .transparency
            .is_none()
    }

    /// The material of the surface a span is bounded by within the range
    /// it was clipped to: `None` when the range lies wholly inside.
    fn span_material(&self, span: &Span) -> Option<u32> {
        let material_of = |crossing: &Crossing| {
            crossing
                .is_surface()
                .then(|| self.world.primitives[crossing.primitive as usize].material)
        };
        material_of(&span.enter).or_else(|| material_of(&span.exit))
    }

    /// The first of a light buffer cell's objects (all opaque) that blocks
    /// the shadow ray within `(t_min, t_max)`, leaving out `skipped` and
    /// those whose box lies farther from the light than `reach`: the
    /// objects the hierarchy would find, tested as it tests them (box,
    /// then surface), so that the answer is the same.
    fn first_blocker(
        &self,
        listed: &[Candidate],
        ray: &Ray,
        (t_min, t_max, reach): (f64, f64, f64),
        skipped: Option<u32>,
        trace: &mut TraceState,
    ) -> Option<u32> {
        for candidate in listed {
            if Some(candidate.object) == skipped || candidate.nearest > reach {
                continue;
            }
            trace.counters.objects_tested += 1;
            let object = candidate.object;
            let meets = match self.world.single_primitive(object) {
                Some(primitive) => {
                    ray.clip_to_box(&self.world.object_bounds[object as usize], t_min, t_max)
                        .is_some()
                        && self.world.primitive_meets(primitive, ray, t_min, t_max)
                }
                None => self
                    .world
                    .object_spans(object, ray, t_min, t_max)
                    .iter()
                    .any(|span| self.span_material(span).is_some()),
            };
            if meets {
                return Some(object);
            }
        }
        None
    }

    /// Whether `object` blocks the ray within `(t_min, t_max)` by the rule
    /// of `transmittance`: an opaque surface of it lies there.
    fn blocks(&self, object: u32, ray: &Ray, t_min: f64, t_max: f64) -> bool {
        if let Some(primitive) = self.world.single_primitive(object) {
            return self.opaque(primitive)
                && self.world.primitive_meets(primitive, ray, t_min, t_max);
        }
        self.world
            .object_spans(object, ray, t_min, t_max)
            .iter()
            .any(|span| {
                self.span_material(span).is_some_and(|material| {
                    self.lighting.materials[material as usize]
                        .transparency
                        .is_none()
                })
            })
    }

    /// How much light gets from the ray's origin to `t_max` along it, or
    /// the object whose opaque surface blocks it. Transparent bodies pass
    /// light straight through (no refraction), attenuated by Fresnel
    /// transmission at their surfaces and by absorption inside.
    pub fn transmittance(
        &self,
        ray: &Ray,
        t_min: f64,
        t_max: f64,
        skipped: Option<u32>,
        counters: &mut Counters,
    ) -> Result<Spectrum<N>, u32> {
        let lighting = self.lighting;
        let mut result = Spectrum::splat(1.0);
        let opaque = |primitive: u32| self.opaque(primitive);
        let blocker = self.world.for_each_object_spans(
            ray,
            (t_min, t_max),
            self.objects(),
            counters,
            skipped,
            opaque,
            |_, spans| {
                for span in spans {
                    let Some(material_index) = self.span_material(span) else {
                        // Inside a body over the whole segment (a light inside a
                        // transparent body): no surface says which, so no loss.
                        continue;
                    };
                    let material = &lighting.materials[material_index as usize];
                    let Some(transparent) = &material.transparency else {
                        return false;
                    };
                    for crossing in [&span.enter, &span.exit] {
                        if crossing.is_surface() {
                            let normal = self.world.normal(ray, crossing);
                            let cos = normal.dot(ray.direction).abs();
                            let fresnel = fresnel_dielectric(cos, transparent.refractive_index).0;
                            // As a viewing ray through the surface: K_S (1 - F).
                            result *= material.specular * (1.0 - fresnel);
                        }
                    }
                    let length = span.exit.t - span.enter.t;
                    result = result * material.color * (-transparent.absorption * length).exp();
                }
                true
            },
        );
        match blocker {
            Some(object) => Err(object),
            None => Ok(result),
        }
    }
}

fn normalize(vector: Vector3) -> Vector3 {
    let length = vector.length();
    if length > 0.0 {
        vector * (1.0 / length)
    } else {
        vector
    }
}

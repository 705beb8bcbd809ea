//! The renderer: PORTRAY's `scan` and `raytrace` (report 6.2.2). Tiles of
//! the image are traced in parallel (rayon); each pixel's four corner rays
//! are shared with its neighbours and adaptive supersampling refines the
//! pixels whose corners disagree. Every ray depends only on its position in
//! the image, so the result is the same for any thread count or tile size.
//! A scene with a lens, sized lights or glossy surfaces is sampled instead
//! by the distributed sampler (`sampler.rs`): many rays a pixel, each a
//! pure function of the pixel and its index, so again the same image for
//! any split of the work. A motion-blurred frame is rendered from time
//! slices of its shutter interval, each sample traced in one
//! (`time_slices.rs`).

mod adaptive;
mod beam_buffer;
mod bvh;
mod camera;
mod camera_buffer;
mod cell_grid;
mod coherence;
mod csg;
mod direct;
mod integrator;
mod light_buffer;
mod materials;
mod microfacet;
mod optics;
mod ray;
mod sampler;
mod settings;
mod shapes;
mod shortcuts;
mod sized_lights;
mod spectrum;
mod statistics;
#[cfg(test)]
pub(crate) mod test_random;
mod time_slices;
mod world;

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;
use rustc_hash::FxHashMap;

pub use beam_buffer::MOST_BEAMS as BEAM_BUFFER_MOST_BEAMS;
pub use camera::{concentric_disk, PinholeCamera};
pub use coherence::{Frame, FrameReport, SequenceRenderer};
pub use csg::{combine, Crossing, Face, Span, Spans};
pub use light_buffer::{
    MOST_LIGHTS as LIGHT_BUFFER_MOST_LIGHTS, MOST_OBJECTS as LIGHT_BUFFER_MOST_OBJECTS,
    RESOLUTION as LIGHT_BUFFER_RESOLUTION,
};
pub use materials::SpectralInput;
pub use microfacet::{
    glossy_highlight, sample_dielectric, sample_reflection, smith_masking, LobeSample,
};
pub use optics::{
    beckmann, cook_torrance_geometry, effective_index, fresnel_dielectric,
    fresnel_from_normal_reflectance, geometric_attenuation,
};
pub use ray::Ray;
pub use sampler::{sample_1d, sample_2d, sample_time, TimePattern};
pub use settings::{
    AntiAliasing, Region, RenderSettings, SettingsRequest, DEFAULT_SPP, MAX_AA_DEPTH, MAX_BANDS,
    MAX_DEPTH, MAX_SPP, MAX_THREADS, MAX_TIME_SAMPLES,
};
pub use shapes::{outward_normal, shape_spans};
pub use shortcuts::Shortcuts;
pub use sized_lights::{sample_sphere, LightSample, Rectangle};
pub use statistics::Counters;
pub use time_slices::{
    frame_slices, render_slices, render_slices_into, Blur, FrameSlices, Stillness, TimeSlice,
};
pub use world::{World, SCAN_MOST_OBJECTS};

use integrator::{Integrator, Media, SamplePoint, TraceState};
use materials::Lighting;
use sampler::Dimensions;
use spectrum::Spectrum;

use crate::scene::{LightKind, Scene};

/// Whether a scene uses any distributed effect: a lens (`aperture`), a
/// light with a size, or a glossy surface that is not the smoothest. Only
/// then does the distributed sampler render it; otherwise the report's
/// supersampler and the Whitted tracer, exactly as before.
pub fn uses_distributed_effects(scene: &Scene) -> bool {
    scene.camera.lens.is_some()
        || scene.lights.iter().any(|light| {
            matches!(
                light.kind,
                LightKind::Sphere { .. } | LightKind::Rectangle { .. }
            )
        })
        || scene
            .materials
            .iter()
            .any(|material| material.glossy && !material.is_mirror())
}

/// Shared between the render and whoever watches it.
#[derive(Debug, Default)]
pub struct RenderControl {
    pub tiles_done: AtomicUsize,
    pub tiles_total: AtomicUsize,
    pub cancel: AtomicBool,
}

#[derive(Clone, Debug, PartialEq)]
pub enum RenderError {
    Cancelled,
    Invalid(String),
}

impl std::fmt::Display for RenderError {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenderError::Cancelled => write!(formatter, "the render was cancelled"),
            RenderError::Invalid(message) => write!(formatter, "{message}"),
        }
    }
}

impl std::error::Error for RenderError {}

/// A CIE XYZ image, rows from the top, three floats per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub xyz: Vec<f32>,
    pub counters: Counters,
}

pub fn render(
    scene: &Scene,
    input: &SpectralInput,
    settings: &RenderSettings,
    control: &RenderControl,
) -> Result<Image, RenderError> {
    render_in(|| World::new(scene), scene, input, settings, control)
}

/// As [`render`], with the scene's world (its geometry and bounding volume
/// hierarchy) from `world`: what renders of many parts of one scene share,
/// built once (`world` must give `World::new(scene)`). It is called on the
/// render's threads, so that building the hierarchy uses as many as the
/// render may.
pub fn render_in<W: std::borrow::Borrow<World>>(
    world: impl FnOnce() -> W + Send,
    scene: &Scene,
    input: &SpectralInput,
    settings: &RenderSettings,
    control: &RenderControl,
) -> Result<Image, RenderError> {
    validate(scene, input, settings)?;
    let region = settings.region();
    let mut xyz = vec![0.0; region.width as usize * region.height as usize * 3];
    let counters = render_into(world, scene, input, settings, control, &mut xyz)?;
    Ok(Image {
        width: region.width,
        height: region.height,
        xyz,
        counters,
    })
}

/// As [`render_in`], into `xyz`: the region's pixels, rows from the top,
/// X Y Z each (its length must be three times the region's pixel count).
/// A caller that hands its own memory saves the image's allocation and a
/// copy (the Python binding: its bytearray).
pub fn render_into<W: std::borrow::Borrow<World>>(
    world: impl FnOnce() -> W + Send,
    scene: &Scene,
    input: &SpectralInput,
    settings: &RenderSettings,
    control: &RenderControl,
    xyz: &mut [f32],
) -> Result<Counters, RenderError> {
    render_pass(world, scene, input, settings, control, xyz, None)
}

/// As [`render_into`], as one frame of a sequence when `pass` says so
/// (coherence.rs): recording what each pixel's rays met, and tracing only
/// the tiles it asks for (the others keep what `xyz` holds).
fn render_pass<W: std::borrow::Borrow<World>>(
    world: impl FnOnce() -> W + Send,
    scene: &Scene,
    input: &SpectralInput,
    settings: &RenderSettings,
    control: &RenderControl,
    xyz: &mut [f32],
    pass: Option<&coherence::Pass<'_>>,
) -> Result<Counters, RenderError> {
    validate(scene, input, settings)?;
    let region = settings.region();
    let expected = region.width as usize * region.height as usize * 3;
    if xyz.len() != expected {
        return Err(RenderError::Invalid(format!(
            "the image buffer holds {} values, not the {expected} of a {}x{} region",
            xyz.len(),
            region.width,
            region.height
        )));
    }
    let bands = input.bands();
    let job = Job {
        scene,
        input,
        settings,
        control,
        pass,
    };
    macro_rules! dispatch {
        ($($capacity:literal),*) => {
            $(if bands <= $capacity {
                return render_on_pool::<$capacity, W>(world, job, xyz);
            })*
        };
    }
    dispatch!(1, 3, 4, 6, 8, 16, 32, 64, 128, 512);
    Err(RenderError::Invalid(format!(
        "at most {MAX_BANDS} bands, not {bands}"
    )))
}

/// What one render is asked for, checked (by [`validate`]), as the steps
/// below [`render_into`] pass it on.
#[derive(Clone, Copy)]
struct Job<'a> {
    scene: &'a Scene,
    input: &'a SpectralInput,
    settings: &'a RenderSettings,
    control: &'a RenderControl,
    /// One frame of a sequence (coherence.rs), or `None`.
    pass: Option<&'a coherence::Pass<'a>>,
}

/// Starts the render's threads and renders with spectra of `N` bands on
/// them, the world built there first.
fn render_on_pool<const N: usize, W: std::borrow::Borrow<World>>(
    world: impl FnOnce() -> W + Send,
    job: Job<'_>,
    xyz: &mut [f32],
) -> Result<Counters, RenderError> {
    let settings = job.settings;
    // Each level of the ray tree holds a few spectra on the stack: size the
    // worker stacks for the deepest tree and the widest spectra allowed.
    let stack_size = (8 << 20) + settings.max_depth as usize * (N * 8 * 24 + 4096);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.threads)
        .stack_size(stack_size)
        .build()
        .map_err(|error| {
            RenderError::Invalid(format!("cannot start the render threads: {error}"))
        })?;
    pool.install(|| render_with::<N>(world().borrow(), job, xyz))
}

/// Checks a render's settings and spectral input against each other and
/// the scene.
pub fn validate(
    scene: &Scene,
    input: &SpectralInput,
    settings: &RenderSettings,
) -> Result<(), RenderError> {
    let bands = input.bands();
    settings.request(bands).check()?;
    let invalid = |message: &str| Err(RenderError::Invalid(message.into()));
    if input.xyz_weights.iter().any(|row| row.len() != bands)
        || input.materials.len() != scene.materials.len()
        || input.lights.len() != scene.lights.len()
        || input
            .materials
            .iter()
            .chain(&input.lights)
            .any(|row| row.len() != bands)
        || input.ambient.len() != bands
        || input.background.len() != bands
    {
        return invalid("the spectral input does not match the scene or the band count");
    }
    let all = input
        .xyz_weights
        .iter()
        .chain(&input.materials)
        .chain(&input.lights);
    if all
        .flatten()
        .chain(&input.ambient)
        .chain(&input.background)
        .any(|v| !v.is_finite() || *v < 0.0)
    {
        return invalid("spectral values must be finite and not negative");
    }
    Ok(())
}

struct Tile {
    x: u32,
    y: u32,
    width: u32,
    height: u32,
}

fn render_with<const N: usize>(
    world: &World,
    job: Job<'_>,
    xyz: &mut [f32],
) -> Result<Counters, RenderError> {
    let Job {
        scene,
        input,
        settings,
        control,
        pass,
    } = job;
    let lighting = Lighting::<N>::new(scene, input);
    let camera = PinholeCamera::new(&scene.camera, settings.width, settings.height);
    // The buffers of big scenes take milliseconds each: on both threads.
    let (light_buffers, camera_buffer) = rayon::join(
        || integrator::light_buffers(world, &lighting, settings.shortcuts),
        || integrator::camera_buffer(world, &camera, settings.region(), settings.shortcuts),
    );
    let integrator = Integrator {
        world,
        lighting: &lighting,
        max_depth: settings.max_depth,
        depth_threshold: settings.depth_threshold,
        shortcuts: settings.shortcuts,
        light_buffers,
        camera_buffer,
        dimensions: Dimensions {
            sized_lights: lighting.sized_lights,
        },
        recorder: pass.map(|pass| pass.recorder),
        light_samples: settings.light_samples,
    };
    // The hierarchy takes milliseconds to build for big scenes: only when
    // some ray will walk it, and on both threads before the tiles.
    if integrator.may_walk_hierarchy() {
        world.build_hierarchy();
    }
    let media = integrator.media_at(camera.position());

    let size = pass.map_or(settings.tile_size, |pass| pass.tile_size(settings));
    let region = settings.region();
    let mut tiles = Vec::new();
    for y in (region.y..region.y + region.height).step_by(size as usize) {
        for x in (region.x..region.x + region.width).step_by(size as usize) {
            tiles.push(Tile {
                x,
                y,
                width: size.min(region.x + region.width - x),
                height: size.min(region.y + region.height - y),
            });
        }
    }
    let mask = pass.and_then(|pass| pass.mask);
    if let Some(mask) = mask {
        tiles.retain(|tile| coherence::tile_is_asked(mask, region, tile));
    }
    control.tiles_total.store(tiles.len(), Ordering::Relaxed);
    control.tiles_done.store(0, Ordering::Relaxed);
    let distributed = uses_distributed_effects(scene).then_some(Distributed {
        spp: settings.spp,
        error: settings.spp_error,
        lab_error: settings.spp_lab_error,
        white: lighting.to_xyz(&Spectrum([1.0; N])),
    });
    let sampler = Sampler {
        integrator: &integrator,
        camera: &camera,
        media: &media,
        // The distributed sampler filters each pixel itself.
        antialiasing: settings.antialiasing.filter(|_| distributed.is_none()),
        shortcuts: settings.shortcuts,
        distributed,
    };

    // Each finished tile goes straight into the image, so that a big render
    // holds its picture once, not once more as a list of tiles.
    let image = std::sync::Mutex::new((xyz, Counters::default()));
    // The pixel corners on tiles' borders, traced once before the tiles
    // (each tile traced its own: 6% of the corner rays twice at 32 x 32).
    // A sequence's frame that traces some tiles only: each its own corners
    // (the same values, a ray depending only on where it is).
    let borders = sampler.antialiasing.filter(|_| mask.is_none()).map(|_| {
        let (borders, counters) = TileBorders::trace(&sampler, region, size, control);
        image
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .1 += counters;
        borders
    });
    let work = || {
        // One tile a job: rayon's adaptive splitting otherwise leaves runs of
        // neighbouring tiles to one thread, and costly tiles lie together
        // (glass8's glass: two threads took 137 ms instead of 97).
        tiles.par_iter().with_max_len(1).for_each(|tile| {
            if control.cancel.load(Ordering::Relaxed) {
                return;
            }
            let (pixels, counters) = sampler.tile(tile, borders.as_ref());
            let mut guard = image
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner());
            let (xyz, total) = &mut *guard;
            *total += counters;
            place_tile(xyz, region, tile, &pixels);
            drop(guard);
            control.tiles_done.fetch_add(1, Ordering::Relaxed);
        })
    };
    // On the pool `render_on_pool` started.
    work();
    if control.cancel.load(Ordering::Relaxed) {
        return Err(RenderError::Cancelled);
    }
    let (_, counters) = image
        .into_inner()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    Ok(counters)
}

type Xyz = [f64; 3];

/// A sample's value as the float32 image holds it: finite whatever it is
/// (samples are made finite and saturated already; this is where the
/// image's guarantee is kept).
#[inline]
fn image_value(value: f64) -> f32 {
    let largest = f64::from(f32::MAX);
    if value.is_nan() {
        0.0
    } else {
        value.clamp(-largest, largest) as f32
    }
}

struct Sampler<'a, const N: usize> {
    integrator: &'a Integrator<'a, N>,
    camera: &'a PinholeCamera,
    media: &'a Media,
    antialiasing: Option<AntiAliasing>,
    shortcuts: Shortcuts,
    /// The distributed sampler's settings, when the scene uses its effects.
    distributed: Option<Distributed>,
}

/// How the distributed sampler estimates a pixel.
#[derive(Clone, Copy, Debug)]
struct Distributed {
    /// Rays per pixel, or the most with `error`.
    spp: u32,
    /// The adaptive target: the standard error of the pixel's luminance
    /// relative to its mean.
    error: Option<f64>,
    /// The adaptive target in colour: the standard error of the pixel's
    /// CIELAB colour against `white`, in ΔE*ab (`adaptive::ColourMoments`).
    lab_error: Option<f64>,
    /// The XYZ of the scene white (a flat spectrum of 1), which the display
    /// shows as white.
    white: Xyz,
}

/// The adaptive sampler's batch: the least a pixel takes, and how often it
/// looks at its error (an aligned run of 16 Sobol′ points is a (0, 4, 2)-net
/// in each pattern, so every batch is stratified by itself).
const BATCH: u32 = 16;

impl<const N: usize> Sampler<'_, N> {
    fn sample(&self, x: f64, y: f64, trace: &mut TraceState) -> Xyz {
        trace.counters.primary_rays += 1;
        let ray = self.camera.ray(x, y);
        let spectrum: Spectrum<N> =
            self.integrator
                .camera_radiance(&ray, (x, y), self.media, trace);
        if let Some(recorder) = self.integrator.recorder {
            recorder.attribute_point(x, y, std::mem::replace(&mut trace.valid_until, u32::MAX));
        }
        self.finished(&spectrum, trace)
    }

    /// A sample's XYZ, made finite and saturated to float32's range (each
    /// case counted).
    #[inline]
    fn finished(&self, spectrum: &Spectrum<N>, trace: &mut TraceState) -> Xyz {
        let xyz = self.integrator.lighting.to_xyz(spectrum);
        if !xyz.iter().all(|value| value.is_finite()) {
            trace.counters.non_finite_samples += 1;
            return [0.0; 3];
        }
        // The image is float32: brighter than its largest value saturates
        // there (and is counted) rather than becoming infinity.
        let largest = f64::from(f32::MAX);
        if xyz.iter().any(|value| *value > largest) {
            trace.counters.saturated_samples += 1;
            return xyz.map(|value| value.min(largest));
        }
        xyz
    }

    /// Sample `index` of pixel `(column, row)` for the distributed effects:
    /// a point of the pixel (a box filter over it) and of the lens, and the
    /// ray tree's own numbers after them, all from the sampler.
    fn distributed_sample(
        &self,
        (column, row): (u32, u32),
        index: u32,
        trace: &mut TraceState,
    ) -> Xyz {
        trace.counters.primary_rays += 1;
        trace.sample = SamplePoint {
            pixel: (column, row),
            index,
        };
        let [dx, dy] = trace.sample.pair(Dimensions::PIXEL);
        let (x, y) = (f64::from(column) + dx, f64::from(row) + dy);
        let spectrum: Spectrum<N> = if self.camera.has_lens() {
            let ray = self
                .camera
                .lens_ray(x, y, trace.sample.pair(Dimensions::LENS));
            self.integrator
                .radiance(&ray, self.media, 0.0, 0, 1.0, trace)
        } else {
            let ray = self.camera.ray(x, y);
            self.integrator
                .camera_radiance(&ray, (x, y), self.media, trace)
        };
        if let Some(recorder) = self.integrator.recorder {
            let valid_until = std::mem::replace(&mut trace.valid_until, u32::MAX);
            recorder.attribute_pixel(column, row, valid_until);
        }
        self.finished(&spectrum, trace)
    }

    /// A pixel's value by the distributed sampler: the mean of its `spp`
    /// samples, or, adaptive, of as many batches as its luminance's
    /// standard error (Welford's running variance, relative to the mean)
    /// needs to fall below the target.
    fn distributed_pixel(
        &self,
        pixel: (u32, u32),
        distributed: Distributed,
        trace: &mut TraceState,
    ) -> Xyz {
        trace.counters.distributed_pixels += 1;
        let (xyz, stopped_early) = estimate_pixel(distributed, |index| {
            self.distributed_sample(pixel, index, trace)
        });
        if stopped_early {
            trace.counters.stopped_early += 1;
        }
        xyz
    }

    fn tile(&self, tile: &Tile, borders: Option<&TileBorders>) -> (Vec<f32>, Counters) {
        let mut trace = TraceState::new(self.integrator.lighting.lights.len());
        let mut pixels = Vec::with_capacity((tile.width * tile.height * 3) as usize);
        if let Some(distributed) = self.distributed {
            for row in 0..tile.height {
                for column in 0..tile.width {
                    let pixel = (tile.x + column, tile.y + row);
                    let xyz = self.distributed_pixel(pixel, distributed, &mut trace);
                    pixels.extend(xyz.map(image_value));
                }
            }
            return (pixels, trace.counters);
        }
        match self.antialiasing {
            None => {
                for row in 0..tile.height {
                    for column in 0..tile.width {
                        let xyz = self.sample(
                            f64::from(tile.x + column) + 0.5,
                            f64::from(tile.y + row) + 0.5,
                            &mut trace,
                        );
                        pixels.extend(xyz.map(image_value));
                    }
                }
            }
            Some(antialiasing) => {
                // The corner rays, shared between neighbouring pixels; those
                // on the tile's border, with the tiles beside it too.
                let corners_wide = (tile.width + 1) as usize;
                let mut corners = Vec::with_capacity(corners_wide * (tile.height + 1) as usize);
                for row in 0..=tile.height {
                    for column in 0..=tile.width {
                        let bordered =
                            borders.and_then(|borders| borders.corner(tile, column, row));
                        corners.push(match bordered {
                            Some(xyz) => xyz,
                            None => self.sample(
                                f64::from(tile.x + column),
                                f64::from(tile.y + row),
                                &mut trace,
                            ),
                        });
                    }
                }
                let mut lattice = Lattice {
                    origin: (f64::from(tile.x), f64::from(tile.y)),
                    scale: f64::from(1u32 << antialiasing.depth),
                    values: FxHashMap::default(),
                    shared: self.shortcuts.shared_edges,
                };
                for row in 0..tile.height as usize {
                    for column in 0..tile.width as usize {
                        let at = |r: usize, c: usize| corners[r * corners_wide + c];
                        let square = [
                            at(row, column),
                            at(row, column + 1),
                            at(row + 1, column),
                            at(row + 1, column + 1),
                        ];
                        let x = f64::from(tile.x) + column as f64;
                        let y = f64::from(tile.y) + row as f64;
                        let xyz = self.refine(
                            x,
                            y,
                            1.0,
                            square,
                            1,
                            antialiasing,
                            &mut lattice,
                            &mut trace,
                        );
                        pixels.extend(xyz.map(image_value));
                    }
                }
            }
        }
        (pixels, trace.counters)
    }

    /// The value of the square at `(x, y)` of side `size` whose corner
    /// samples are `[top-left, top-right, bottom-left, bottom-right]`: their
    /// mean, or, when a corner strays from it by more than the threshold,
    /// the mean of the four quarter squares (report 6.2.2: five more rays
    /// make a 3 x 3 grid; one level of this is its 1-2-1 Bartlett filter).
    #[allow(clippy::too_many_arguments)]
    fn refine(
        &self,
        x: f64,
        y: f64,
        size: f64,
        square: [Xyz; 4],
        level: u32,
        antialiasing: AntiAliasing,
        lattice: &mut Lattice,
        trace: &mut TraceState,
    ) -> Xyz {
        let mean = average(&square);
        if level > antialiasing.depth || !self.refines(&square, &mean, antialiasing) {
            return mean;
        }
        if level == 1 {
            trace.counters.refined_pixels += 1;
        }
        let half = size * 0.5;
        // A square's centre lies inside it alone; the middles of its edges
        // are shared with the squares beside it.
        let top = self.lattice_sample(x + half, y, lattice, trace);
        let left = self.lattice_sample(x, y + half, lattice, trace);
        let centre = self.sample(x + half, y + half, trace);
        let right = self.lattice_sample(x + size, y + half, lattice, trace);
        let bottom = self.lattice_sample(x + half, y + size, lattice, trace);
        self.subdivide(
            x,
            y,
            size,
            square,
            [top, left, centre, right, bottom],
            level,
            antialiasing,
            lattice,
            trace,
        )
    }

    /// The sample at a point of the tile's refinement lattice, traced the
    /// first time a square asks for it. A ray's value depends only on where
    /// it is, so sharing them changes nothing but the count.
    fn lattice_sample(&self, x: f64, y: f64, lattice: &mut Lattice, trace: &mut TraceState) -> Xyz {
        if !lattice.shared {
            return self.sample(x, y, trace);
        }
        // Exact: every coordinate is the tile's corner plus a multiple of
        // 1 / 2^depth.
        let key = (
            ((x - lattice.origin.0) * lattice.scale) as u32,
            ((y - lattice.origin.1) * lattice.scale) as u32,
        );
        *lattice
            .values
            .entry(key)
            .or_insert_with(|| self.sample(x, y, trace))
    }

    /// Whether a square is refined: when a corner strays from the mean by
    /// more than the threshold in any of X, Y, Z, or always without the
    /// edges-only shortcut.
    fn refines(&self, square: &[Xyz; 4], mean: &Xyz, antialiasing: AntiAliasing) -> bool {
        !self.shortcuts.edges_only
            || square
                .iter()
                .any(|corner| (0..3).any(|k| (corner[k] - mean[k]).abs() > antialiasing.threshold))
    }

    /// The mean of the four quarters of a square that strays, given the
    /// five rays that split it: the middles of its top, left, right and
    /// bottom edges and its centre (`[top, left, centre, right, bottom]`).
    #[allow(clippy::too_many_arguments)]
    fn subdivide(
        &self,
        x: f64,
        y: f64,
        size: f64,
        square: [Xyz; 4],
        [top, left, centre, right, bottom]: [Xyz; 5],
        level: u32,
        antialiasing: AntiAliasing,
        lattice: &mut Lattice,
        trace: &mut TraceState,
    ) -> Xyz {
        let half = size * 0.5;
        let [top_left, top_right, bottom_left, bottom_right] = square;
        // Top left, top right, bottom left, bottom right, in this order.
        let quarters = [
            (0.0, 0.0, [top_left, top, left, centre]),
            (half, 0.0, [top, top_right, centre, right]),
            (0.0, half, [left, centre, bottom_left, bottom]),
            (half, half, [centre, right, bottom, bottom_right]),
        ]
        .map(|(dx, dy, corners)| {
            let level = level + 1;
            self.refine(
                x + dx,
                y + dy,
                half,
                corners,
                level,
                antialiasing,
                lattice,
                trace,
            )
        });
        average(&quarters)
    }
}

/// A pixel's value by the distributed sampler from its samples (`sample`
/// gives sample `index`): the mean of `spp` of them, or, adaptive, of as
/// many batches as its luminance's standard error (Welford's running
/// variance, relative to the mean) needs to fall below the target; and
/// whether it stopped before `spp`.
fn estimate_pixel(distributed: Distributed, mut sample: impl FnMut(u32) -> Xyz) -> (Xyz, bool) {
    if distributed.lab_error.is_some() {
        return estimate_pixel_by_colour(distributed, sample);
    }
    let mut sum = [0.0; 3];
    let (mut mean, mut squares) = (0.0, 0.0);
    let mut count = 0;
    let mut stopped_early = false;
    loop {
        let end = match distributed.error {
            Some(_) => (count + BATCH).min(distributed.spp),
            None => distributed.spp,
        };
        while count < end {
            let xyz = sample(count);
            count += 1;
            for k in 0..3 {
                sum[k] += xyz[k];
            }
            let delta = xyz[1] - mean;
            mean += delta / f64::from(count);
            squares += delta * (xyz[1] - mean);
        }
        if count >= distributed.spp {
            break;
        }
        if let Some(target) = distributed.error {
            // The standard error squared, var / n, against (E mean)^2.
            let variance = squares / f64::from(count - 1);
            if variance / f64::from(count) <= (target * mean) * (target * mean) {
                stopped_early = true;
                break;
            }
        }
    }
    (sum.map(|value| value / f64::from(count)), stopped_early)
}

/// Copies a tile's pixels (XYZ, `tile.width` a row, rows from the top)
/// into `xyz`, the image of `region`.
fn place_tile(xyz: &mut [f32], region: Region, tile: &Tile, pixels: &[f32]) {
    let width = (tile.width * 3) as usize;
    for row in 0..tile.height {
        let start = (((tile.y - region.y + row) * region.width + tile.x - region.x) * 3) as usize;
        let source = (row * tile.width * 3) as usize;
        xyz[start..start + width].copy_from_slice(&pixels[source..source + width]);
    }
}

/// A pixel's value by the adaptive sampler with a colour target: the mean
/// of as many batches as the standard error of its CIELAB colour needs to
/// fall below `lab_error` (and its luminance's below `error`, when that is
/// given too), at least one batch and at most `spp` rays; and whether it
/// stopped before `spp`.
fn estimate_pixel_by_colour(
    distributed: Distributed,
    mut sample: impl FnMut(u32) -> Xyz,
) -> (Xyz, bool) {
    let mut sum = [0.0; 3];
    let mut moments = adaptive::ColourMoments::default();
    let mut count = 0;
    let mut stopped_early = false;
    while count < distributed.spp {
        let end = (count + BATCH).min(distributed.spp);
        while count < end {
            let xyz = sample(count);
            count += 1;
            for k in 0..3 {
                sum[k] += xyz[k];
            }
            moments.add(xyz);
        }
        if count >= distributed.spp {
            break;
        }
        let colour_known = distributed
            .lab_error
            .is_none_or(|target| moments.lab_error_squared(distributed.white) <= target * target);
        let luminance_known = distributed
            .error
            .is_none_or(|target| moments.luminance_within(target));
        if colour_known && luminance_known {
            stopped_early = true;
            break;
        }
    }
    (sum.map(|value| value / f64::from(count)), stopped_early)
}

/// The samples at the pixel corners on the tiles' borders: the rows of
/// corners along the tops and bottoms of the tiles, each the region's width
/// and one, and the columns along their sides, each its height and one
/// (the corners where a row crosses a column are the row's).
struct TileBorders {
    region: Region,
    size: u32,
    rows: Vec<Xyz>,
    columns: Vec<Xyz>,
}

/// Border corners traced in a job (most of two tiles' sides at 32 x 32).
const BORDER_JOB: usize = 64;

impl TileBorders {
    /// Traces the corners on the borders of the `size`-pixel tiles of
    /// `region`, in parallel; returns them and the work's counters.
    fn trace<const N: usize>(
        sampler: &Sampler<'_, N>,
        region: Region,
        size: u32,
        control: &RenderControl,
    ) -> (TileBorders, Counters) {
        let wide = region.width as usize + 1;
        let high = region.height as usize + 1;
        let row_count = region.height.div_ceil(size) as usize + 1;
        let column_count = region.width.div_ceil(size) as usize + 1;
        let mut borders = TileBorders {
            region,
            size,
            rows: vec![[0.0; 3]; row_count * wide],
            columns: vec![[0.0; 3]; column_count * high],
        };
        let line = |index: usize, length: u32| (index as u32 * size).min(length);
        let lights = sampler.integrator.lighting.lights.len();
        let total = std::sync::Mutex::new(Counters::default());
        // Each job traces a stretch of a row or a column, into its own part
        // of the arrays: rows first, then the columns between the rows.
        let (rows, columns) = (&mut borders.rows, &mut borders.columns);
        let jobs = rows
            .chunks_mut(BORDER_JOB)
            .enumerate()
            .map(|(job, values)| (true, job * BORDER_JOB, values))
            .chain(
                columns
                    .chunks_mut(BORDER_JOB)
                    .enumerate()
                    .map(|(job, values)| (false, job * BORDER_JOB, values)),
            )
            .collect::<Vec<_>>();
        jobs.into_par_iter()
            .with_max_len(1)
            .for_each(|(along_row, first, values)| {
                if control.cancel.load(Ordering::Relaxed) {
                    return;
                }
                let mut trace = TraceState::new(lights);
                for (offset, value) in values.iter_mut().enumerate() {
                    let index = first + offset;
                    let (x, y) = if along_row {
                        (index % wide, line(index / wide, region.height) as usize)
                    } else {
                        let y = index % high;
                        if y as u32 % size == 0 || y + 1 == high {
                            continue; // on a row
                        }
                        (line(index / high, region.width) as usize, y)
                    };
                    *value = sampler.sample(
                        f64::from(region.x) + x as f64,
                        f64::from(region.y) + y as f64,
                        &mut trace,
                    );
                }
                *total
                    .lock()
                    .unwrap_or_else(|poisoned| poisoned.into_inner()) += trace.counters;
            });
        let counters = total
            .into_inner()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        (borders, counters)
    }

    /// The sample at corner `(column, row)` of `tile` (a tile of the
    /// region's grid), if it lies on the tile's border.
    fn corner(&self, tile: &Tile, column: u32, row: u32) -> Option<Xyz> {
        let x = (tile.x - self.region.x + column) as usize;
        let y = (tile.y - self.region.y + row) as usize;
        if row == 0 || row == tile.height {
            let line = (tile.y - self.region.y + row).div_ceil(self.size) as usize;
            return Some(self.rows[line * (self.region.width as usize + 1) + x]);
        }
        if column == 0 || column == tile.width {
            let line = (tile.x - self.region.x + column).div_ceil(self.size) as usize;
            return Some(self.columns[line * (self.region.height as usize + 1) + y]);
        }
        None
    }
}

/// The refinement samples of one tile other than pixel corners and square
/// centres, by their place on the finest grid the depth allows.
struct Lattice {
    origin: (f64, f64),
    scale: f64,
    /// Hashed by Fx, not SipHash: the keys are ours, and a refined pixel
    /// looks up four of them.
    values: FxHashMap<(u32, u32), Xyz>,
    shared: bool,
}

fn average(values: &[Xyz; 4]) -> Xyz {
    let mut sum = [0.0; 3];
    for value in values {
        for k in 0..3 {
            sum[k] += value[k];
        }
    }
    sum.map(|v| v * 0.25)
}

#[cfg(test)]
mod tests {
    use super::{image_value, test_random};

    #[test]
    fn image_values_are_finite_and_keep_every_float32() {
        let mut random = test_random::Random(0x5eed_f32f_32f3_2f32);
        for _ in 0..100_000 {
            let magnitude = 10f64.powf(random.within(-320.0, 309.0));
            let value = if random.uniform() < 0.5 {
                -magnitude
            } else {
                magnitude
            };
            let image = image_value(value);
            assert!(image.is_finite(), "{value}");
            if value.abs() <= f64::from(f32::MAX) {
                assert_eq!(image, value as f32);
            }
        }
        for value in [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            3.4028236e38,
        ] {
            assert!(image_value(value).is_finite(), "{value}");
        }
        assert_eq!(image_value(f64::INFINITY), f32::MAX);
    }
}

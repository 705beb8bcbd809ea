//! Motion blur (issue 23): a frame's shutter interval as one more
//! dimension of the distributed sampler.
//!
//! The scene language evaluates its time functions as it parses (a compiled
//! scene is the model at one time), so a frame's exposure
//! `[t_k, t_k + exposure]` is cut into `K` equal time slices and the scene
//! compiled at each slice's middle ([`frame_slices`]). Each pixel sample
//! draws its time from a pattern of its own ([`sample_time`], stratified
//! across the pixel's samples like every other pattern) and is traced wholly
//! in the slice that time falls in: camera, objects, lights and fog as they
//! are then ([`render_slices_into`]). Every sample is still a pure function
//! of its pixel and index, so the picture is the same for any thread count,
//! tile, band, region or cluster split.
//!
//! A frame whose slices would all be the same model (a shutter of 0, a scene
//! with no time function, or one that does not move while the shutter is
//! open) has one slice, the frame's model at `t_k`, and is rendered by
//! exactly the sharp frame's path: the same picture, bit for bit, and the
//! same work.

use std::path::Path;
use std::sync::atomic::Ordering;
use std::sync::Mutex;

use rayon::prelude::*;

use super::camera::PinholeCamera;
use super::integrator::{self, Integrator, Media, TraceState};
use super::materials::{Lighting, SpectralInput};
use super::sampler::{Dimensions, TimePattern};
use super::spectrum::Spectrum;
use super::statistics::Counters;
use super::world::World;
use super::{
    estimate_pixel, image_value, place_tile, render_into, validate, Distributed, RenderControl,
    RenderError, RenderSettings, Sampler, Tile, MAX_BANDS,
};
use crate::scene::resolve::SINGLE_FRAME;
use crate::scene::{compile_file_at, compile_file_frame, Compiled, Scene, SceneError, Sequence};

/// Why a frame has a single time slice: nothing would change between them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stillness {
    /// The scene has no function of time.
    Static,
    /// The shutter angle is 0: the shutter is open for no time.
    ClosedShutter,
    /// One time sample was asked for (`time_samples` 1).
    OneSample,
    /// Every slice compiles to the frame's model at `t_k`: nothing moves
    /// while the shutter is open.
    Still,
}

/// Whether a frame is blurred, and why not.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Blur {
    /// Its slices differ: each pixel sample is traced at its own time.
    On,
    /// One slice, the sharp frame.
    Off(Stillness),
}

/// A frame of an animated scene as time slices: the models at the middles
/// of `K` equal parts of its shutter interval, or the one model at its
/// opening when nothing would differ between them.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameSlices {
    /// The models, in time order.
    pub scenes: Vec<Scene>,
    /// The time of each, in seconds from the start of the sequence.
    pub times: Vec<f64>,
    /// The frame, from 1.
    pub frame: u32,
    /// The sequence the frame belongs to (the override, the scene's own
    /// statement, or a single frame at 24 a second).
    pub sequence: Sequence,
    /// When the shutter opens: `t_k = (k - 1) / rate`.
    pub opening: f64,
    /// How long it stays open: `shutter / 360 / rate`.
    pub exposure: f64,
    /// Whether any number or point of the scene is a function of time.
    pub animated: bool,
    pub blur: Blur,
}

/// Compiles frame `frame` (from 1) of the scene file at `path` as `count`
/// time slices (see the module's description); `sequence` overrides the
/// scene's own `sequence` statement. A frame whose slices would all be the
/// same has one, the model [`compile_file_frame`] gives. An error is the
/// first slice's in time order, its message naming the frame and the time.
pub fn frame_slices(
    path: &Path,
    display: &str,
    frame: u32,
    sequence: Option<Sequence>,
    count: u32,
) -> Result<FrameSlices, SceneError> {
    let sharp = compile_file_frame(path, display, frame, sequence)?;
    slices_of(sharp, frame, sequence, count, |seconds| {
        compile_file_at(path, display, seconds)
    })
}

/// [`frame_slices`] with the frame's model at its opening, `sharp`, and
/// `compile` for the model at a time.
fn slices_of(
    sharp: Compiled,
    frame: u32,
    sequence: Option<Sequence>,
    count: u32,
    compile: impl Fn(f64) -> Result<Compiled, SceneError> + Sync,
) -> Result<FrameSlices, SceneError> {
    let sequence = sequence.or(sharp.sequence).unwrap_or(SINGLE_FRAME);
    let opening = sequence.frame_time(frame);
    let exposure = sequence.exposure();
    let animated = sharp.animated;
    let one = |scene: Scene, stillness: Stillness| FrameSlices {
        scenes: vec![scene],
        times: vec![opening],
        frame,
        sequence,
        opening,
        exposure,
        animated,
        blur: Blur::Off(stillness),
    };
    if !animated {
        return Ok(one(sharp.scene, Stillness::Static));
    }
    if exposure.is_nan() || exposure <= 0.0 {
        return Ok(one(sharp.scene, Stillness::ClosedShutter));
    }
    if count <= 1 {
        return Ok(one(sharp.scene, Stillness::OneSample));
    }
    let times: Vec<f64> = (0..count)
        .map(|slice| opening + exposure * (f64::from(slice) + 0.5) / f64::from(count))
        .collect();
    // Each slice is a parse of its own: on every thread. The first error
    // in time order is the one reported, whichever thread met it first.
    let compiled: Vec<Result<Compiled, SceneError>> =
        times.par_iter().map(|&seconds| compile(seconds)).collect();
    let mut scenes = Vec::with_capacity(compiled.len());
    for (result, &seconds) in compiled.into_iter().zip(&times) {
        scenes.push(
            result
                .map_err(|error| within_shutter(error, frame, seconds))?
                .scene,
        );
    }
    if scenes.iter().all(|scene| *scene == sharp.scene) {
        return Ok(one(sharp.scene, Stillness::Still));
    }
    Ok(FrameSlices {
        scenes,
        times,
        frame,
        sequence,
        opening,
        exposure,
        animated,
        blur: Blur::On,
    })
}

/// `error`, its message saying at which frame and time within its shutter
/// it arose.
fn within_shutter(error: SceneError, frame: u32, seconds: f64) -> SceneError {
    SceneError {
        message: format!(
            "{} (at frame {frame}, t = {seconds} s, while its shutter is open)",
            error.message
        ),
        ..error
    }
}

/// One time slice of a frame as the renderer takes it: the model then and
/// its spectra.
#[derive(Clone, Copy)]
pub struct TimeSlice<'a> {
    pub scene: &'a Scene,
    pub input: &'a SpectralInput,
}

/// Renders a frame from its time slices (in time order, the same band
/// count in each): with one slice, exactly [`render`](super::render) of it;
/// with more, the distributed sampler, each pixel sample traced in the
/// slice its time falls in.
pub fn render_slices(
    slices: &[TimeSlice<'_>],
    settings: &RenderSettings,
    control: &RenderControl,
) -> Result<super::Image, RenderError> {
    let region = settings.region();
    let mut xyz = vec![0.0; region.width as usize * region.height as usize * 3];
    let counters = render_slices_into(
        |slice| World::new(slices[slice].scene),
        slices,
        settings,
        control,
        &mut xyz,
    )?;
    Ok(super::Image {
        width: region.width,
        height: region.height,
        xyz,
        counters,
    })
}

/// As [`render_slices`], into `xyz` (as [`render_into`]), with slice
/// `k`'s world from `world(k)` (called on the render's threads).
pub fn render_slices_into<W: std::borrow::Borrow<World> + Send>(
    world: impl Fn(usize) -> W + Sync + Send,
    slices: &[TimeSlice<'_>],
    settings: &RenderSettings,
    control: &RenderControl,
    xyz: &mut [f32],
) -> Result<Counters, RenderError> {
    let Some(first) = slices.first() else {
        return Err(RenderError::Invalid(
            "a frame needs at least one time slice".into(),
        ));
    };
    if slices.len() == 1 {
        return render_into(
            || world(0),
            first.scene,
            first.input,
            settings,
            control,
            xyz,
        );
    }
    let bands = first.input.bands();
    for slice in slices {
        validate(slice.scene, slice.input, settings)?;
        if slice.input.bands() != bands {
            return Err(RenderError::Invalid(
                "every time slice must have the same band count".into(),
            ));
        }
    }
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
    macro_rules! dispatch {
        ($($capacity:literal),*) => {
            $(if bands <= $capacity {
                return slices_on_pool::<$capacity, W>(&world, slices, settings, control, xyz);
            })*
        };
    }
    dispatch!(1, 3, 4, 6, 8, 16, 32, 64, 128, 512);
    Err(RenderError::Invalid(format!(
        "at most {MAX_BANDS} bands, not {bands}"
    )))
}

/// Starts the render's threads (as `render_on_pool`) and renders the
/// slices with spectra of `N` bands on them.
fn slices_on_pool<const N: usize, W: std::borrow::Borrow<World> + Send>(
    world: &(impl Fn(usize) -> W + Sync),
    slices: &[TimeSlice<'_>],
    settings: &RenderSettings,
    control: &RenderControl,
    xyz: &mut [f32],
) -> Result<Counters, RenderError> {
    let stack_size = (8 << 20) + settings.max_depth as usize * (N * 8 * 24 + 4096);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.threads)
        .stack_size(stack_size)
        .build()
        .map_err(|error| {
            RenderError::Invalid(format!("cannot start the render threads: {error}"))
        })?;
    pool.install(|| {
        let worlds: Vec<W> = (0..slices.len()).into_par_iter().map(world).collect();
        let worlds: Vec<&World> = worlds.iter().map(std::borrow::Borrow::borrow).collect();
        render_slices_with::<N>(&worlds, slices, settings, control, xyz)
    })
}

fn render_slices_with<const N: usize>(
    worlds: &[&World],
    slices: &[TimeSlice<'_>],
    settings: &RenderSettings,
    control: &RenderControl,
    xyz: &mut [f32],
) -> Result<Counters, RenderError> {
    let region = settings.region();
    let lightings: Vec<Lighting<N>> = slices
        .iter()
        .map(|slice| Lighting::new(slice.scene, slice.input))
        .collect();
    let cameras: Vec<PinholeCamera> = slices
        .iter()
        .map(|slice| PinholeCamera::new(&slice.scene.camera, settings.width, settings.height))
        .collect();
    // Each slice's buffers and hierarchy, as the sharp render builds them,
    // the slices on every thread.
    let integrators: Vec<Integrator<'_, N>> = (0..slices.len())
        .into_par_iter()
        .map(|slice| {
            let (world, lighting, camera) = (worlds[slice], &lightings[slice], &cameras[slice]);
            let integrator = Integrator {
                world,
                lighting,
                max_depth: settings.max_depth,
                depth_threshold: settings.depth_threshold,
                shortcuts: settings.shortcuts,
                light_buffers: integrator::light_buffers(world, lighting, settings.shortcuts),
                camera_buffer: integrator::camera_buffer(world, camera, region, settings.shortcuts),
                dimensions: Dimensions {
                    sized_lights: lighting.sized_lights,
                },
                light_samples: settings.light_samples,
                // Blurred frames are not rendered coherently (a sequence of
                // them renders each frame alone).
                recorder: None,
            };
            if integrator.may_walk_hierarchy() {
                world.build_hierarchy();
            }
            integrator
        })
        .collect();
    let media: Vec<Media> = integrators
        .iter()
        .zip(&cameras)
        .map(|(integrator, camera)| integrator.media_at(camera.position()))
        .collect();
    // The slices share the spectral layout, so one slice's white is every one's.
    let distributed = Distributed {
        spp: settings.spp,
        error: settings.spp_error,
        lab_error: settings.spp_lab_error,
        white: lightings[0].to_xyz(&Spectrum([1.0; N])),
    };
    let samplers: Vec<Sampler<'_, N>> = (0..slices.len())
        .map(|slice| Sampler {
            integrator: &integrators[slice],
            camera: &cameras[slice],
            media: &media[slice],
            // The distributed sampler filters each pixel itself.
            antialiasing: None,
            shortcuts: settings.shortcuts,
            distributed: Some(distributed),
        })
        .collect();

    let size = settings.tile_size;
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
    control.tiles_total.store(tiles.len(), Ordering::Relaxed);
    control.tiles_done.store(0, Ordering::Relaxed);
    let image = Mutex::new((xyz, Counters::default()));
    tiles.par_iter().with_max_len(1).for_each(|tile| {
        if control.cancel.load(Ordering::Relaxed) {
            return;
        }
        let (pixels, counters) = blurred_tile(&samplers, tile, distributed);
        let mut guard = image
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        let (xyz, total) = &mut *guard;
        *total += counters;
        place_tile(xyz, region, tile, &pixels);
        drop(guard);
        control.tiles_done.fetch_add(1, Ordering::Relaxed);
    });
    if control.cancel.load(Ordering::Relaxed) {
        return Err(RenderError::Cancelled);
    }
    let (_, counters) = image
        .into_inner()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    Ok(counters)
}

/// The slice a pixel's sample `index` is traced in (the pixel's time
/// pattern `pattern`): the one its time falls in, of `count` equal slices.
#[inline]
fn slice_of(pattern: TimePattern, index: u32, count: usize) -> usize {
    ((pattern.time(index) * count as f64) as usize).min(count - 1)
}

/// A tile's pixels, each sample traced in its time's slice. Each slice has
/// its own trace state (its shadow cache names that slice's objects).
fn blurred_tile<const N: usize>(
    samplers: &[Sampler<'_, N>],
    tile: &Tile,
    distributed: Distributed,
) -> (Vec<f32>, Counters) {
    let mut traces: Vec<TraceState> = samplers
        .iter()
        .map(|sampler| TraceState::new(sampler.integrator.lighting.lights.len()))
        .collect();
    let mut pixels = Vec::with_capacity((tile.width * tile.height * 3) as usize);
    let mut counters = Counters::default();
    for row in 0..tile.height {
        for column in 0..tile.width {
            let pixel = (tile.x + column, tile.y + row);
            let pattern = TimePattern::new(pixel);
            counters.distributed_pixels += 1;
            let (xyz, stopped_early) = estimate_pixel(distributed, |index| {
                let slice = slice_of(pattern, index, samplers.len());
                samplers[slice].distributed_sample(pixel, index, &mut traces[slice])
            });
            if stopped_early {
                counters.stopped_early += 1;
            }
            pixels.extend(xyz.map(image_value));
        }
    }
    for trace in traces {
        counters += trace.counters;
    }
    (pixels, counters)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_slice_takes_its_share_of_a_pixel_s_samples() {
        // 64 samples over 64 slices: one each (the pattern is stratified);
        // over 16, four each.
        for pixel in [(0, 0), (31, 7), (1000, 999)] {
            for (count, each) in [(64usize, 1usize), (16, 4), (2, 32)] {
                let mut taken = vec![0; count];
                for index in 0..64 {
                    taken[slice_of(TimePattern::new(pixel), index, count)] += 1;
                }
                assert!(
                    taken.iter().all(|&n| n == each),
                    "{pixel:?} {count}: {taken:?}"
                );
            }
        }
    }

    #[test]
    fn time_is_independent_of_the_pixel_filter() {
        // The time and the pixel's x are uncorrelated over many samples.
        let count = 1 << 14;
        let mut sum = 0.0;
        for index in 0..count {
            let time = super::super::sampler::sample_time((3, 4), index);
            let [x, _] = super::super::sample_2d((3, 4), index, Dimensions::PIXEL, 0);
            sum += (time - 0.5) * (x - 0.5);
        }
        assert!((sum / f64::from(count)).abs() < 4e-3, "{sum}");
    }
}

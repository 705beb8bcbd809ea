//! Frame-to-frame coherence for a sequence of frames (issue 23, item 3;
//! docs/coherence.md): each frame exactly as it renders alone, tracing
//! again only the pixels whose rays may meet something that changed.
//!
//! All the frames' scenes are known before the first is traced. Between
//! each frame and the one before it, [`Future`] notes what changed: the
//! camera, settings, fog, ambient, background or the scene's size (every
//! pixel then), the lights (every pixel whose rays shaded a surface), and
//! the objects that moved or changed their look (the boxes they leave and
//! the boxes they take, padded). While a frame is traced, each ray — camera,
//! reflected, refracted, shadow — asks for the first later frame in which a
//! changed box meets its segment; a pixel keeps the least answer over the
//! rays of all its samples (the adaptive supersampler's included: a pixel's
//! value depends only on samples in its own closed square), one `u32` a
//! pixel. A later frame traces again the tiles that hold a pixel whose
//! answer has come; the others keep their bits.

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

use super::ray::Ray;
use super::{
    render_pass, uses_distributed_effects, validate, Counters, Region, RenderControl, RenderError,
    RenderSettings, SpectralInput, Tile, World,
};
use crate::geometry::{Bounds3, Vector3};
use crate::scene::model::CsgNode;
use crate::scene::Scene;

/// One frame of a sequence: its scene, spectra and settings.
#[derive(Clone, Debug)]
pub struct Frame {
    pub scene: Scene,
    pub input: SpectralInput,
    pub settings: RenderSettings,
}

/// What rendering one frame of a sequence did.
#[derive(Clone, Debug, Default)]
pub struct FrameReport {
    /// The frame's index in the sequence, from 0.
    pub frame: usize,
    /// The work of its rays.
    pub counters: Counters,
    /// How many pixels were traced (the rest kept the frame before's bits).
    pub traced_pixels: usize,
    /// Whether every pixel was traced because something that every pixel
    /// sees changed (or it is the first frame).
    pub whole: bool,
    /// Whether the world (objects and their hierarchy) of the frame before
    /// served unchanged.
    pub world_reused: bool,
}

/// How much a changed object's boxes are enlarged on every side, relative
/// to the size of the scene's numbers: far more than any epsilon or
/// cluster distance of the tracer (`world::RELATIVE_EPSILON`,
/// `CLUSTER_FACTOR`: 1e-9 of it), so that a ray whose segment misses the
/// padded box can meet nothing of the object, nor end at an interface
/// that the object's surface would join.
const PADDING: f64 = 1e-6;

/// The side of the tiles a frame that keeps some pixels traces again: finer
/// than a whole render's (a render's picture does not depend on its tiling),
/// so that a change traces few pixels beside the ones it may reach. A tile
/// traces its own corners, (8 + 1)^2 rays for 64 pixels.
const RETRACED_TILE: u32 = 8;

/// What changes from a frame to the next.
#[derive(Debug, Default)]
struct Change {
    /// Something every pixel depends on.
    global: bool,
    /// A light (every pixel that shaded a surface).
    lights: bool,
    /// The objects, so that the hierarchy is built again and may visit
    /// them in another order.
    objects: bool,
    /// The padded boxes, before and after, of the objects that changed.
    boxes: Vec<Bounds3>,
}

/// Every frame's changes, arranged for the rays' questions.
pub struct Future {
    changes: Vec<Change>,
    /// For each frame, the next one whose lights change (`u32::MAX`: none).
    next_lights: Vec<u32>,
    /// For each frame, the next one that traces every pixel (`u32::MAX`:
    /// none): no answer beyond it matters.
    next_global: Vec<u32>,
    /// For each frame, the next one whose objects change: the order in
    /// which rays visit objects (the hierarchy's, a camera buffer cell's,
    /// nearest box first) may change with it, and two things depend on that
    /// order — transmittance through several transparent bodies (a product)
    /// and which of coincident surfaces at one distance sets a cluster's reach.
    next_order: Vec<u32>,
    /// The changed boxes as a tree over the frames: node `i`'s box holds
    /// those of its children `2i` and `2i + 1`; leaf `leaves + m` is frame
    /// `m`'s.
    nodes: Vec<Bounds3>,
    leaves: usize,
}

fn padded(bounds: Bounds3, pad: f64) -> Bounds3 {
    let pad = Vector3::new(pad, pad, pad);
    Bounds3::new(bounds.min - pad, bounds.max + pad)
}

/// The sizes that set the tracer's epsilons and the buffers' margins
/// (`World::magnitude`, `geometry_magnitude`), as numbers that differ
/// whenever those do.
fn magnitudes(scene: &Scene) -> [f64; 3] {
    let camera = scene
        .camera
        .position
        .to_array()
        .into_iter()
        .map(f64::abs)
        .fold(0.0, f64::max);
    let mut boxes: f64 = 0.0;
    let mut tight: f64 = 0.0;
    for object in &scene.objects {
        boxes = boxes.max(object.bounds().magnitude());
        tight = tight.max(object.tight_bounds().magnitude());
    }
    [camera, boxes, tight]
}

fn materials_of(node: &CsgNode, into: &mut Vec<usize>) {
    match node {
        CsgNode::Leaf(primitive) => into.push(primitive.material),
        CsgNode::Branch { left, right, .. } => {
            materials_of(left, into);
            materials_of(right, into);
        }
    }
}

/// What changed from `before` to `after`.
fn change(before: &Frame, after: &Frame) -> Change {
    let (old, new) = (&before.scene, &after.scene);
    let global = before.settings != after.settings
        || old.camera != new.camera
        || old.ambient != new.ambient
        || old.background != new.background
        || old.fog != new.fog
        || old.objects.len() != new.objects.len()
        || old.materials.len() != new.materials.len()
        || old.lights.len() != new.lights.len()
        || before.input.xyz_weights != after.input.xyz_weights
        || before.input.ambient != after.input.ambient
        || before.input.background != after.input.background
        || uses_distributed_effects(old) != uses_distributed_effects(new)
        || magnitudes(old) != magnitudes(new);
    if global {
        return Change {
            global,
            ..Change::default()
        };
    }
    let lights = old.lights != new.lights || before.input.lights != after.input.lights;
    let changed_materials: Vec<bool> = (0..new.materials.len())
        .map(|index| {
            old.materials[index] != new.materials[index]
                || before.input.materials[index] != after.input.materials[index]
        })
        .collect();
    let pad = PADDING * magnitudes(new).into_iter().fold(1.0, f64::max);
    let mut boxes = Vec::new();
    let mut objects = false;
    let mut used = Vec::new();
    for (old_object, new_object) in old.objects.iter().zip(&new.objects) {
        let moved = old_object != new_object;
        objects |= moved;
        used.clear();
        materials_of(new_object, &mut used);
        materials_of(old_object, &mut used);
        if moved || used.iter().any(|&material| changed_materials[material]) {
            for bounds in [old_object.bounds(), new_object.bounds()] {
                if !bounds.is_empty() {
                    boxes.push(padded(bounds, pad));
                }
            }
        }
    }
    // The camera inside a body that changed: the media its rays start in.
    let camera = Bounds3::from_point(new.camera.position);
    if boxes.iter().any(|bounds| bounds.contains(&camera, 0.0)) {
        return Change {
            global: true,
            ..Change::default()
        };
    }
    Change {
        global,
        lights,
        objects,
        boxes,
    }
}

/// Whether the ray's segment `[0, end]` meets the box.
fn meets(ray: &Ray, bounds: &Bounds3, end: f64) -> bool {
    !bounds.is_empty() && ray.clip_to_box(bounds, 0.0, end).is_some()
}

impl Future {
    fn new(frames: &[Frame]) -> Future {
        let mut changes = vec![Change {
            global: true,
            ..Change::default()
        }];
        changes.extend(frames.windows(2).map(|pair| change(&pair[0], &pair[1])));
        let count = changes.len();
        let mut next_lights = vec![u32::MAX; count];
        let mut next_global = vec![u32::MAX; count];
        let mut next_order = vec![u32::MAX; count];
        for index in (0..count.saturating_sub(1)).rev() {
            let later = &changes[index + 1];
            let at = (index + 1) as u32;
            next_global[index] = if later.global {
                at
            } else {
                next_global[index + 1]
            };
            next_lights[index] = if later.lights {
                at
            } else {
                next_lights[index + 1]
            };
            next_order[index] = if later.objects {
                at
            } else {
                next_order[index + 1]
            };
        }
        let leaves = count.next_power_of_two();
        let mut nodes = vec![Bounds3::EMPTY; 2 * leaves];
        for (index, change) in changes.iter().enumerate() {
            nodes[leaves + index] = change
                .boxes
                .iter()
                .fold(Bounds3::EMPTY, |all, bounds| all.union(bounds));
        }
        for index in (1..leaves).rev() {
            nodes[index] = nodes[2 * index].union(&nodes[2 * index + 1]);
        }
        Future {
            changes,
            next_lights,
            next_global,
            next_order,
            nodes,
            leaves,
        }
    }

    /// The first frame after `frame`, before the next that traces every
    /// pixel, in which a changed box meets the segment `[0, end]` of `ray`,
    /// or `u32::MAX`.
    fn first_meeting(&self, ray: &Ray, end: f64, frame: usize) -> u32 {
        let until = (self.next_global[frame] as usize).min(self.changes.len());
        self.descend(1, (0, self.leaves), ray, end, (frame + 1, until))
    }

    /// [`Future::first_meeting`] among the frames `[low, high)` of `node`,
    /// of those in `[from, until)`.
    fn descend(
        &self,
        node: usize,
        (low, high): (usize, usize),
        ray: &Ray,
        end: f64,
        (from, until): (usize, usize),
    ) -> u32 {
        if high <= from || low >= until || !meets(ray, &self.nodes[node], end) {
            return u32::MAX;
        }
        if high - low == 1 {
            let hit = self.changes[low]
                .boxes
                .iter()
                .any(|bounds| meets(ray, bounds, end));
            return if hit { low as u32 } else { u32::MAX };
        }
        let middle = (low + high) / 2;
        let first = self.descend(2 * node, (low, middle), ray, end, (from, until));
        if first != u32::MAX {
            return first;
        }
        self.descend(2 * node + 1, (middle, high), ray, end, (from, until))
    }
}

/// What the tracer records into while it traces one frame of a sequence:
/// for each pixel, the first later frame in which it must be traced again.
pub struct Recorder<'a> {
    frame: usize,
    future: &'a Future,
    valid_until: &'a [AtomicU32],
    region: Region,
}

impl Recorder<'_> {
    /// A ray that went `end` along (infinity: to the background) and ended
    /// on `hits` crossings: a surface, which every light may light, when
    /// there are any; coincident surfaces of several objects when there
    /// are more than one (which of them sets the cluster's reach depends on
    /// the order the hierarchy visits them in, should their distances tie).
    pub fn ray_valid_until(&self, ray: &Ray, end: f64, hits: usize) -> u32 {
        let mut valid_until = self.future.first_meeting(ray, end, self.frame);
        if hits > 0 {
            valid_until = valid_until.min(self.future.next_lights[self.frame]);
        }
        if hits > 1 {
            valid_until = valid_until.min(self.future.next_order[self.frame]);
        }
        valid_until
    }

    /// A shadow ray's segment, up to `end`.
    pub fn segment_valid_until(&self, ray: &Ray, end: f64) -> u32 {
        self.future.first_meeting(ray, end, self.frame)
    }

    /// A shadow ray that passed transparent bodies.
    pub fn order_valid_until(&self) -> u32 {
        self.future.next_order[self.frame]
    }

    fn narrow(&self, column: i64, row: i64, valid_until: u32) {
        let region = self.region;
        let (column, row) = (column - i64::from(region.x), row - i64::from(region.y));
        if column < 0 || row < 0 || column >= i64::from(region.width) {
            return;
        }
        if row >= i64::from(region.height) {
            return;
        }
        let index = row as usize * region.width as usize + column as usize;
        self.valid_until[index].fetch_min(valid_until, Ordering::Relaxed);
    }

    /// A sample at image position `(x, y)`: every pixel whose closed
    /// square holds the point uses it.
    pub fn attribute_point(&self, x: f64, y: f64, valid_until: u32) {
        let span = |value: f64| {
            let low = value.floor() as i64;
            if value == value.floor() {
                [low - 1, low]
            } else {
                [low, low]
            }
        };
        let (columns, rows) = (span(x), span(y));
        for row in rows[0]..=rows[1] {
            for column in columns[0]..=columns[1] {
                self.narrow(column, row, valid_until);
            }
        }
    }

    /// A sample of pixel `(column, row)` alone (the distributed sampler's).
    pub fn attribute_pixel(&self, column: u32, row: u32, valid_until: u32) {
        self.narrow(i64::from(column), i64::from(row), valid_until);
    }
}

/// One frame's render as a sequence asks for it.
pub struct Pass<'a> {
    pub recorder: &'a Recorder<'a>,
    /// The region's pixels to trace (by tiles of [`RETRACED_TILE`]: a tile
    /// with one is traced whole), or `None` for all.
    pub mask: Option<&'a [bool]>,
}

impl Pass<'_> {
    /// The side of the tiles a render traces for this pass.
    pub fn tile_size(&self, settings: &RenderSettings) -> u32 {
        if self.mask.is_some() {
            RETRACED_TILE.min(settings.tile_size)
        } else {
            settings.tile_size
        }
    }
}

/// Whether `mask` asks for a pixel of `tile`.
pub(super) fn tile_is_asked(mask: &[bool], region: Region, tile: &Tile) -> bool {
    (tile.y..tile.y + tile.height).any(|y| {
        let start = ((y - region.y) * region.width + tile.x - region.x) as usize;
        mask[start..start + tile.width as usize]
            .iter()
            .any(|&asked| asked)
    })
}

/// Renders the frames of a sequence one after another, each bit for bit as
/// it renders alone, reusing what the frame before leaves valid: its world
/// (objects and hierarchy) when the objects did not change, and the pixels
/// whose rays can meet nothing that changed (docs/coherence.md).
pub struct SequenceRenderer {
    frames: Vec<Frame>,
    future: Future,
    next: usize,
    image: Vec<f32>,
    valid_until: Vec<AtomicU32>,
    world: Option<Arc<World>>,
}

impl SequenceRenderer {
    /// A renderer of `frames` (each checked as a render checks it; all of
    /// one region's size).
    pub fn new(frames: Vec<Frame>) -> Result<SequenceRenderer, RenderError> {
        let Some(first) = frames.first() else {
            return Err(RenderError::Invalid("a sequence needs a frame".into()));
        };
        let region = first.settings.region();
        for frame in &frames {
            validate(&frame.scene, &frame.input, &frame.settings)?;
            let other = frame.settings.region();
            if (other.width, other.height) != (region.width, region.height) {
                return Err(RenderError::Invalid(
                    "every frame of a sequence has the same size".into(),
                ));
            }
        }
        let pixels = region.width as usize * region.height as usize;
        Ok(SequenceRenderer {
            future: Future::new(&frames),
            frames,
            next: 0,
            image: vec![0.0; pixels * 3],
            valid_until: (0..pixels).map(|_| AtomicU32::new(0)).collect(),
            world: None,
        })
    }

    pub fn frame_count(&self) -> usize {
        self.frames.len()
    }

    /// The index of the frame [`SequenceRenderer::render_next`] renders.
    pub fn next_frame(&self) -> usize {
        self.next
    }

    /// Renders the next frame; gives its XYZ (the region's pixels, rows
    /// from the top) and what it took.
    pub fn render_next(
        &mut self,
        control: &RenderControl,
    ) -> Result<(&[f32], FrameReport), RenderError> {
        let index = self.next;
        let Some(frame) = self.frames.get(index) else {
            return Err(RenderError::Invalid(
                "every frame of the sequence is rendered".into(),
            ));
        };
        let change = &self.future.changes[index];
        let world_reused = self.world.is_some() && !change.objects && !change.global;
        let world = match (&self.world, world_reused) {
            (Some(world), true) => Arc::clone(world),
            _ => Arc::new(World::new(&frame.scene)),
        };
        let settings = &frame.settings;
        let region = settings.region();
        let whole = change.global;
        let mut mask = Vec::new();
        if !whole {
            mask = self
                .valid_until
                .iter()
                .map(|valid| valid.load(Ordering::Relaxed) as usize <= index)
                .collect();
            widen_to_tiles(&mut mask, region, RETRACED_TILE.min(settings.tile_size));
        }
        let traced_pixels = if whole {
            self.valid_until.len()
        } else {
            mask.iter().filter(|&&asked| asked).count()
        };
        let mut report = FrameReport {
            frame: index,
            traced_pixels,
            whole,
            world_reused,
            ..FrameReport::default()
        };
        if traced_pixels > 0 {
            for (valid, asked) in self.valid_until.iter().zip(
                mask.iter()
                    .copied()
                    .chain(std::iter::repeat(true))
                    .take(self.valid_until.len()),
            ) {
                if whole || asked {
                    valid.store(u32::MAX, Ordering::Relaxed);
                }
            }
            let recorder = Recorder {
                frame: index,
                future: &self.future,
                valid_until: &self.valid_until,
                region,
            };
            let pass = Pass {
                recorder: &recorder,
                mask: (!whole).then_some(mask.as_slice()),
            };
            // Nothing to record for when the next frame traces every pixel.
            let next_whole = self.future.next_global[index] as usize == index + 1
                || index + 1 == self.frames.len();
            let pass = (!(whole && next_whole)).then_some(&pass);
            let shared = Arc::clone(&world);
            let rendered = render_pass(
                move || shared,
                &frame.scene,
                &frame.input,
                settings,
                control,
                &mut self.image,
                pass,
            );
            match rendered {
                Ok(counters) => report.counters = counters,
                Err(error) => {
                    // Part of the frame traced: the next call traces it all.
                    for valid in &self.valid_until {
                        valid.store(0, Ordering::Relaxed);
                    }
                    self.world = None;
                    return Err(error);
                }
            }
        }
        self.world = Some(world);
        self.next += 1;
        Ok((&self.image, report))
    }
}

/// Asks for every pixel of each tile (of the render's tiling) that holds
/// one asked for: a traced tile records all its pixels anew.
fn widen_to_tiles(mask: &mut [bool], region: Region, size: u32) {
    for y in (region.y..region.y + region.height).step_by(size as usize) {
        for x in (region.x..region.x + region.width).step_by(size as usize) {
            let tile = Tile {
                x,
                y,
                width: size.min(region.x + region.width - x),
                height: size.min(region.y + region.height - y),
            };
            if tile_is_asked(mask, region, &tile) {
                for row in tile.y..tile.y + tile.height {
                    let start = ((row - region.y) * region.width + tile.x - region.x) as usize;
                    mask[start..start + tile.width as usize].fill(true);
                }
            }
        }
    }
}

//! The scene's geometry flattened for tracing: primitives, CSG nodes in an
//! arena, objects, and a BVH over the objects.

use smallvec::SmallVec;

use super::bvh::Bvh;
use super::csg::{clip, clip_one, combine, Crossing, Face, Span, Spans};
use super::light_buffer::Candidate;
use super::ray::Ray;
use super::shapes::{convex_span, outward_normal, shape_spans, Ball};
use super::statistics::Counters;
use crate::geometry::{Affine3, Bounds3, Vector3};
use crate::scene::{CsgNode, CsgOperator, Scene, Shape};

/// Epsilons are this fraction of the size of the numbers involved.
pub const RELATIVE_EPSILON: f64 = 1e-10;
/// Crossings of different objects within this many epsilons of each other
/// are one interface.
pub const CLUSTER_FACTOR: f64 = 10.0;
/// Scenes of at most this many objects are searched object by object: their
/// hierarchy is one four-wide node, whose walk (a box around all, four boxes,
/// a sort and a stack) only adds to the objects' own box tests (spotlit, 4
/// objects: 6% of a render; glass8: 3%).
pub const SCAN_MOST_OBJECTS: usize = 4;

pub struct WorldPrimitive {
    pub shape: Shape,
    pub material: u32,
    pub object_from_world: Affine3,
    /// A sphere placed without distortion, as a ball in world space.
    pub ball: Option<Ball>,
    /// Where the world normals of the primitive's flat faces begin in
    /// [`World`]'s table of them ([`flat_faces`]), or `u32::MAX` for a
    /// sphere, which has none.
    flat_normals: u32,
}

/// The faces of `shape` whose outward normal is the same all over (the
/// planes of blocks, the caps of cylinders and cones), in the order of
/// their normals in [`World`]'s table.
fn flat_faces(shape: Shape) -> &'static [Face] {
    match shape {
        Shape::Sphere => &[],
        Shape::Cylinder | Shape::Cone => &[Face::CapLow, Face::CapHigh],
        Shape::Block => &[
            Face::BlockLowX,
            Face::BlockHighX,
            Face::BlockLowY,
            Face::BlockHighY,
            Face::BlockLowZ,
            Face::BlockHighZ,
        ],
    }
}

/// The place of `face` among [`flat_faces`] of `shape`, if it is one.
#[inline]
fn flat_face_index(shape: Shape, face: Face) -> Option<u32> {
    match (shape, face) {
        (Shape::Sphere, _) | (_, Face::Quadric | Face::Open) => None,
        (Shape::Cylinder | Shape::Cone, Face::CapLow) => Some(0),
        (Shape::Cylinder | Shape::Cone, Face::CapHigh) => Some(1),
        (Shape::Cylinder | Shape::Cone, _) => None,
        (Shape::Block, Face::BlockLowX) => Some(0),
        (Shape::Block, Face::BlockHighX) => Some(1),
        (Shape::Block, Face::BlockLowY) => Some(2),
        (Shape::Block, Face::BlockHighY) => Some(3),
        (Shape::Block, Face::BlockLowZ) => Some(4),
        (Shape::Block, Face::BlockHighZ) => Some(5),
        (Shape::Block, Face::CapLow | Face::CapHigh) => None,
    }
}

enum Node {
    Leaf(u32),
    Branch {
        operator: CsgOperator,
        left: u32,
        right: u32,
    },
}

pub struct World {
    pub primitives: Vec<WorldPrimitive>,
    nodes: Vec<Node>,
    node_bounds: Vec<Bounds3>,
    /// The world normals of the primitives' flat faces, worked out once
    /// as [`World::normal`] works out any other (the same bits): most
    /// hits of floors, walls and caps look theirs up.
    flat_normals: Vec<Vector3>,
    /// Root node of each object.
    roots: Vec<u32>,
    pub object_bounds: Vec<Bounds3>,
    /// The longest side of each object's tight box (as the compiler gives
    /// it, whatever box a `.csd` stored): the size of its numbers.
    object_extents: Vec<f64>,
    /// The primitive of each object that is a single primitive, else
    /// `u32::MAX`: such objects (most, in big scenes) skip the span lists.
    single_primitives: Vec<u32>,
    /// Built when a render sees that some ray will walk it
    /// ([`World::build_hierarchy`]), or else by the first ray that does.
    bvh: std::sync::OnceLock<Bvh>,
    /// The size of the numbers in the scene: the largest coordinate of any
    /// object box or of the camera. The buffers' paddings are relative to it.
    pub magnitude: f64,
    /// As `magnitude`, over the objects' tight boxes: epsilons are relative
    /// to it, so that boxes enlarged by hand change no picture.
    geometry_magnitude: f64,
}

/// Which objects a ray's search visits.
#[derive(Clone, Copy, Debug)]
pub enum Objects<'a> {
    /// Those the hierarchy finds (every one, in scenes of at most
    /// [`SCAN_MOST_OBJECTS`]).
    Hierarchy,
    /// Every object in turn.
    Every,
    /// These, nearest box first (a camera buffer's cell), while their box
    /// is no farther than the search's reach by more than `margin`.
    Listed {
        candidates: &'a [Candidate],
        margin: f64,
    },
}

/// The first surface an object's solid presents along a ray.
#[derive(Clone, Copy, Debug)]
pub struct ObjectCrossing {
    pub object: u32,
    pub crossing: Crossing,
    /// Whether the ray enters the solid there (else it leaves).
    pub entering: bool,
}

impl ObjectCrossing {
    /// `span`'s entry as `object`'s crossing if the entry counts, else its
    /// exit if that counts.
    #[inline]
    fn entry_or_exit(
        object: u32,
        span: &Span,
        entry_counts: bool,
        exit_counts: bool,
    ) -> Option<ObjectCrossing> {
        let (crossing, entering) = if entry_counts {
            (span.enter, true)
        } else if exit_counts {
            (span.exit, false)
        } else {
            return None;
        };
        Some(ObjectCrossing {
            object,
            crossing,
            entering,
        })
    }
}

impl World {
    pub fn new(scene: &Scene) -> World {
        let mut world = World {
            primitives: Vec::with_capacity(scene.primitive_count()),
            nodes: Vec::new(),
            node_bounds: Vec::new(),
            flat_normals: Vec::new(),
            roots: Vec::with_capacity(scene.objects.len()),
            object_bounds: Vec::with_capacity(scene.objects.len()),
            object_extents: Vec::with_capacity(scene.objects.len()),
            single_primitives: Vec::new(),
            bvh: std::sync::OnceLock::new(),
            magnitude: 0.0,
            geometry_magnitude: 0.0,
        };
        let mut geometry_magnitude: f64 = 0.0;
        for object in &scene.objects {
            let tight = object.tight_bounds();
            let extent = if tight.is_empty() {
                0.0
            } else {
                let side = tight.max - tight.min;
                side.x.max(side.y).max(side.z)
            };
            geometry_magnitude = geometry_magnitude.max(tight.magnitude());
            world.object_bounds.push(object.bounds());
            world.object_extents.push(extent);
        }
        // Primitives and CSG nodes are stored in Morton order of the
        // objects' centres, so that objects met one after another along a
        // ray (or listed in one cell of a buffer) mostly lie together in
        // memory; objects with empty boxes come last.
        world.roots = vec![u32::MAX; scene.objects.len()];
        for object in morton_order(&world.object_bounds) {
            world.roots[object as usize] = world.add_node(&scene.objects[object as usize]);
        }
        world.single_primitives = world
            .roots
            .iter()
            .map(|&root| match world.nodes[root as usize] {
                Node::Leaf(primitive) => primitive,
                Node::Branch { .. } => u32::MAX,
            })
            .collect();
        let mut magnitude = scene
            .camera
            .position
            .to_array()
            .into_iter()
            .map(f64::abs)
            .fold(0.0, f64::max);
        world.geometry_magnitude = magnitude.max(geometry_magnitude).max(f64::MIN_POSITIVE);
        for bounds in &world.object_bounds {
            magnitude = magnitude.max(bounds.magnitude());
        }
        world.magnitude = magnitude.max(f64::MIN_POSITIVE);
        world
    }

    fn add_node(&mut self, node: &CsgNode) -> u32 {
        let index = self.nodes.len() as u32;
        self.node_bounds.push(node.bounds());
        match node {
            CsgNode::Leaf(primitive) => {
                let primitive_index = self.primitives.len() as u32;
                let faces = flat_faces(primitive.shape);
                let flat_normals = if faces.is_empty() {
                    u32::MAX
                } else {
                    self.flat_normals.len() as u32
                };
                // The point does not enter a flat face's normal.
                self.flat_normals.extend(faces.iter().map(|&face| {
                    outward_normal(
                        primitive.shape,
                        face,
                        Vector3::ZERO,
                        &primitive.object_from_world,
                    )
                }));
                self.primitives.push(WorldPrimitive {
                    shape: primitive.shape,
                    material: primitive.material as u32,
                    object_from_world: primitive.object_from_world,
                    ball: (primitive.shape == Shape::Sphere)
                        .then(|| Ball::of_placement(&primitive.world_from_object))
                        .flatten(),
                    flat_normals,
                });
                self.nodes.push(Node::Leaf(primitive_index));
            }
            CsgNode::Branch {
                operator,
                left,
                right,
                ..
            } => {
                self.nodes.push(Node::Branch {
                    operator: *operator,
                    left: 0,
                    right: 0,
                });
                let left_index = self.add_node(left);
                let right_index = self.add_node(right);
                self.nodes[index as usize] = Node::Branch {
                    operator: *operator,
                    left: left_index,
                    right: right_index,
                };
            }
        }
        index
    }

    pub fn object_count(&self) -> usize {
        self.roots.len()
    }

    /// Builds the hierarchy over the objects now, on the current threads,
    /// unless it is built already: a render does this before tracing when
    /// some ray will walk it.
    pub fn build_hierarchy(&self) {
        self.bvh.get_or_init(|| Bvh::build(&self.object_bounds));
    }

    /// Whether the hierarchy is built.
    pub fn has_hierarchy(&self) -> bool {
        self.bvh.get().is_some()
    }

    /// The hierarchy, built here if no render has built it (on this thread
    /// alone: a parallel build inside a render's tile would let the waiting
    /// thread take up another tile that needs the hierarchy too).
    fn hierarchy(&self) -> &Bvh {
        self.bvh
            .get_or_init(|| Bvh::build_serially(&self.object_bounds))
    }

    /// Whether `predicate` holds for every primitive of `object`'s tree.
    pub fn every_primitive(&self, object: u32, predicate: impl Fn(u32) -> bool) -> bool {
        let mut pending = vec![self.roots[object as usize]];
        while let Some(node) = pending.pop() {
            match self.nodes[node as usize] {
                Node::Leaf(primitive) => {
                    if !predicate(primitive) {
                        return false;
                    }
                }
                Node::Branch { left, right, .. } => pending.extend([left, right]),
            }
        }
        true
    }

    /// The spans of the ray inside `object` within `[t_min, t_max]`.
    pub fn object_spans(&self, object: u32, ray: &Ray, t_min: f64, t_max: f64) -> Spans {
        self.node_spans(self.roots[object as usize], ray, t_min, t_max)
    }

    /// The single primitive `object` consists of, if it is one.
    #[inline]
    pub fn single_primitive(&self, object: u32) -> Option<u32> {
        let primitive = self.single_primitives[object as usize];
        (primitive != u32::MAX).then_some(primitive)
    }

    /// The span of the ray inside a primitive, found without a list where
    /// `convex_span` finds it: in world space for a ball.
    #[inline]
    fn primitive_convex_span(&self, primitive: u32, ray: &Ray) -> Option<Option<Span>> {
        let primitive_data = &self.primitives[primitive as usize];
        if let Some(ball) = &primitive_data.ball {
            return Some(ball.span(primitive, ray.origin, ray.direction));
        }
        let (origin, direction) = self.local_ray(primitive, ray);
        convex_span(primitive_data.shape, primitive, origin, direction)
    }

    /// The spans of the ray inside `primitive`, in the primitive's coordinates.
    fn primitive_spans(&self, primitive: u32, ray: &Ray) -> Spans {
        let (origin, direction) = self.local_ray(primitive, ray);
        shape_spans(
            self.primitives[primitive as usize].shape,
            primitive,
            origin,
            direction,
        )
    }

    /// The ray's origin and direction in `primitive`'s coordinates.
    #[inline]
    fn local_ray(&self, primitive: u32, ray: &Ray) -> (Vector3, Vector3) {
        let transform = &self.primitives[primitive as usize].object_from_world;
        (
            transform.apply_point(ray.origin),
            transform.apply_vector(ray.direction),
        )
    }

    /// Whether the ray crosses a surface of the single primitive
    /// `primitive` in `(t_min, t_max)`: the any-hit test of shadow rays.
    #[inline]
    pub fn primitive_meets(&self, primitive: u32, ray: &Ray, t_min: f64, t_max: f64) -> bool {
        // A surface within the range, as the clipped spans would have it:
        // a range wholly inside the solid crosses no surface.
        let meets = |span: &Span| {
            span.exit.t > t_min
                && span.enter.t < t_max
                && (span.enter.t > t_min || span.exit.t < t_max)
        };
        match self.primitive_convex_span(primitive, ray) {
            // One span at most: no list.
            Some(span) => span.is_some_and(|span| meets(&span)),
            None => self.primitive_spans(primitive, ray).iter().any(meets),
        }
    }

    /// The first surface crossing of `object` in `(t_min, t_max)`: what
    /// `first_crossing` finds in the clipped spans, without building them
    /// for a single primitive.
    fn first_object_crossing(
        &self,
        object: u32,
        ray: &Ray,
        t_min: f64,
        t_max: f64,
    ) -> Option<ObjectCrossing> {
        let Some(primitive) = self.single_primitive(object) else {
            return first_crossing(object, &self.object_spans(object, ray, t_min, t_max));
        };
        ray.clip_to_box(&self.object_bounds[object as usize], t_min, t_max)?;
        let spans;
        let single_span;
        let span = match self.primitive_convex_span(primitive, ray) {
            // Most objects of big scenes, and floors and walls: one span at
            // most, no list.
            Some(span) => {
                single_span = span?;
                (single_span.exit.t > t_min && single_span.enter.t < t_max)
                    .then_some(&single_span)?
            }
            None => {
                spans = self.primitive_spans(primitive, ray);
                spans
                    .iter()
                    .find(|span| span.exit.t > t_min && span.enter.t < t_max)?
            }
        };
        ObjectCrossing::entry_or_exit(object, span, span.enter.t > t_min, span.exit.t < t_max)
    }

    fn node_spans(&self, node: u32, ray: &Ray, t_min: f64, t_max: f64) -> Spans {
        if ray
            .clip_to_box(&self.node_bounds[node as usize], t_min, t_max)
            .is_none()
        {
            return Spans::new();
        }
        match &self.nodes[node as usize] {
            Node::Leaf(primitive) => {
                match self.primitive_convex_span(*primitive, ray) {
                    // One span at most: no list to build and clip.
                    Some(span) => {
                        let mut spans = Spans::new();
                        if let Some(span) = span.and_then(|span| clip_one(span, t_min, t_max)) {
                            spans.push(span);
                        }
                        spans
                    }
                    None => {
                        let mut spans = self.primitive_spans(*primitive, ray);
                        clip(&mut spans, t_min, t_max);
                        spans
                    }
                }
            }
            Node::Branch {
                operator,
                left,
                right,
            } => {
                let left_spans = self.node_spans(*left, ray, t_min, t_max);
                if left_spans.is_empty() && *operator != CsgOperator::Union {
                    return left_spans;
                }
                let right_spans = self.node_spans(*right, ray, t_min, t_max);
                if right_spans.is_empty() && *operator != CsgOperator::Intersection {
                    return left_spans;
                }
                combine(*operator, &left_spans, &right_spans)
            }
        }
    }

    /// How far from `point` a hit may be a numerical echo of a surface of
    /// an object of size `extent`: relative to the numbers involved there,
    /// not to the whole scene, so that a huge object elsewhere changes
    /// nothing here. The tiny scene-relative floor keeps it above zero.
    pub fn epsilon(&self, point: Vector3, extent: f64) -> f64 {
        let size = point.x.abs().max(point.y.abs()).max(point.z.abs());
        RELATIVE_EPSILON * (size + extent) + 1e-15 * self.geometry_magnitude
    }

    pub fn object_extent(&self, object: u32) -> f64 {
        self.object_extents[object as usize]
    }

    /// The nearest surface crossings in `(t_min, t_max]`: the nearest one
    /// and every other object's crossing close enough to it to be the same
    /// interface (coincident surfaces of different objects, such as
    /// glass8's liquid and glass).
    pub fn closest_crossings(
        &self,
        ray: &Ray,
        t_min: f64,
        t_max: f64,
    ) -> SmallVec<[ObjectCrossing; 2]> {
        self.closest_crossings_counted(
            ray,
            t_min,
            t_max,
            Objects::Hierarchy,
            &mut Counters::default(),
        )
    }

    /// Calls `visit(object, far)` for each object the ray may meet within
    /// `[t_min, far]`, `far` starting at `t_max` and narrowed to what each
    /// visit returns, until one returns `None`: the objects `objects` says.
    fn visit_objects(
        &self,
        ray: &Ray,
        t_min: f64,
        t_max: f64,
        objects: Objects,
        counters: &mut Counters,
        mut visit: impl FnMut(u32, f64) -> Option<f64>,
    ) {
        let mut far = t_max;
        match objects {
            Objects::Hierarchy if self.object_count() > SCAN_MOST_OBJECTS => self
                .hierarchy()
                .traverse(ray, t_min, t_max, counters, visit),
            Objects::Hierarchy | Objects::Every => {
                for object in 0..self.object_count() as u32 {
                    counters.objects_tested += 1;
                    match visit(object, far) {
                        Some(narrowed) => far = narrowed,
                        None => return,
                    }
                }
            }
            Objects::Listed { candidates, margin } => {
                for candidate in candidates {
                    if candidate.nearest > far + margin {
                        return;
                    }
                    counters.objects_tested += 1;
                    match visit(candidate.object, far) {
                        Some(narrowed) => far = narrowed,
                        None => return,
                    }
                }
            }
        }
    }

    /// As [`World::closest_crossings`], adding the traversal's work to `counters`.
    pub fn closest_crossings_counted(
        &self,
        ray: &Ray,
        t_min: f64,
        t_max: f64,
        objects: Objects,
        counters: &mut Counters,
    ) -> SmallVec<[ObjectCrossing; 2]> {
        let mut found: SmallVec<[ObjectCrossing; 2]> = SmallVec::new();
        let mut nearest = t_max;
        let mut cluster = 0.0;
        self.visit_objects(ray, t_min, t_max, objects, counters, |object, far| {
            if let Some(crossing) = self.first_object_crossing(object, ray, t_min, far) {
                let t = crossing.crossing.t;
                if t <= nearest + cluster {
                    if t < nearest {
                        nearest = t;
                        cluster =
                            CLUSTER_FACTOR * self.epsilon(ray.at(t), self.object_extent(object));
                    }
                    found.push(crossing);
                    found.retain(|kept| kept.crossing.t <= nearest + cluster);
                }
            }
            Some((nearest + cluster).min(t_max))
        });
        // Ties in object order, whatever order the objects were visited in.
        found.sort_by(|a, b| {
            a.crossing
                .t
                .total_cmp(&b.crossing.t)
                .then(a.object.cmp(&b.object))
        });
        found
    }

    /// Calls `visit(object, spans)` for every object the ray passes within
    /// `[t_min, t_max]`, until `visit` returns false; returns the object it
    /// stopped at. A single-primitive object for which `blocks(primitive)`
    /// holds stops the walk as soon as the ray crosses its surface, without
    /// its spans: the shadow rays' fast path for opaque objects. The
    /// `skipped` object is known not to meet the ray and is not tested.
    #[allow(clippy::too_many_arguments)]
    pub fn for_each_object_spans(
        &self,
        ray: &Ray,
        (t_min, t_max): (f64, f64),
        objects: Objects,
        counters: &mut Counters,
        skipped: Option<u32>,
        blocks: impl Fn(u32) -> bool,
        mut visit: impl FnMut(u32, &Spans) -> bool,
    ) -> Option<u32> {
        let mut stopped = None;
        self.visit_objects(ray, t_min, t_max, objects, counters, |object, far| {
            if Some(object) == skipped {
                return Some(far);
            }
            if let Some(primitive) = self.single_primitive(object) {
                if blocks(primitive) {
                    if ray
                        .clip_to_box(&self.object_bounds[object as usize], t_min, far)
                        .is_some()
                        && self.primitive_meets(primitive, ray, t_min, far)
                    {
                        stopped = Some(object);
                        return None;
                    }
                    return Some(far);
                }
            }
            let spans = self.object_spans(object, ray, t_min, far);
            if spans.is_empty() || visit(object, &spans) {
                Some(far)
            } else {
                stopped = Some(object);
                None
            }
        });
        stopped
    }

    /// The unit outward normal of the solid at a crossing, in world space.
    pub fn normal(&self, ray: &Ray, crossing: &Crossing) -> Vector3 {
        let primitive = &self.primitives[crossing.primitive as usize];
        let unit = match flat_face_index(primitive.shape, crossing.face) {
            Some(index) => self.flat_normals[(primitive.flat_normals + index) as usize],
            None => {
                let transform = &primitive.object_from_world;
                let local = transform.apply_point(ray.at(crossing.t));
                outward_normal(primitive.shape, crossing.face, local, transform)
            }
        };
        // The apex of a cone has no normal: face the ray.
        let unit = if unit.is_finite() {
            unit
        } else {
            -ray.direction
        };
        if crossing.flipped {
            -unit
        } else {
            unit
        }
    }

    /// Whether `point` lies inside the solid of `object`.
    pub fn contains(&self, object: u32, point: Vector3) -> bool {
        let ray = Ray::new(
            point,
            Vector3::new(
                0.577_350_269_189_625_8,
                0.577_350_269_189_625_8,
                0.577_350_269_189_625_8,
            ),
        );
        let spans = self.object_spans(object, &ray, 0.0, f64::INFINITY);
        spans
            .first()
            .is_some_and(|span: &Span| !span.enter.is_surface())
    }
}

/// The objects with boxes in Morton order of their boxes' centres (21 bits
/// an axis over the box of all centres), then those without.
fn morton_order(bounds: &[Bounds3]) -> Vec<u32> {
    let centre = |box_: &Bounds3| (box_.min + box_.max) * 0.5;
    let all = bounds
        .iter()
        .filter(|box_| !box_.is_empty())
        .fold(Bounds3::EMPTY, |all, box_| {
            all.union(&Bounds3::from_point(centre(box_)))
        });
    let size = all.max - all.min;
    let scale = |side: f64| {
        if side > 0.0 && side.is_finite() {
            2_097_151.0 / side
        } else {
            0.0
        }
    };
    let scales = [scale(size.x), scale(size.y), scale(size.z)];
    // Every third bit of a 63-bit key from each of the three 21-bit coordinates.
    let spread = |value: u64| {
        let mut value = value & 0x1f_ffff;
        value = (value | value << 32) & 0x1f_0000_0000_ffff;
        value = (value | value << 16) & 0x1f_0000_ff00_00ff;
        value = (value | value << 8) & 0x100f_00f0_0f00_f00f;
        value = (value | value << 4) & 0x10c3_0c30_c30c_30c3;
        (value | value << 2) & 0x1249_2492_4924_9249
    };
    let mut keyed: Vec<(u64, u32)> = bounds
        .iter()
        .enumerate()
        .map(|(object, box_)| {
            if box_.is_empty() {
                return (u64::MAX, object as u32);
            }
            let point = (centre(box_) - all.min).to_array();
            let cell = |axis: usize| (point[axis] * scales[axis]).clamp(0.0, 2_097_151.0) as u64;
            (
                spread(cell(0)) | spread(cell(1)) << 1 | spread(cell(2)) << 2,
                object as u32,
            )
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, object)| object).collect()
}

fn first_crossing(object: u32, spans: &Spans) -> Option<ObjectCrossing> {
    let span = spans.first()?;
    ObjectCrossing::entry_or_exit(
        object,
        span,
        span.enter.is_surface(),
        span.exit.is_surface(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::test_random::Random;
    use crate::scene::compile_text;

    /// The normal as it was worked out for every face before flat faces
    /// had their table: from the hit's local point.
    fn normal_from_the_point(world: &World, ray: &Ray, crossing: &Crossing) -> Vector3 {
        let primitive = &world.primitives[crossing.primitive as usize];
        let transform = &primitive.object_from_world;
        let local = transform.apply_point(ray.at(crossing.t));
        let unit = outward_normal(primitive.shape, crossing.face, local, transform);
        let unit = if unit.is_finite() {
            unit
        } else {
            -ray.direction
        };
        if crossing.flipped {
            -unit
        } else {
            unit
        }
    }

    /// Flat faces' normals from the table are the very bits that the hit
    /// points give, over placed, scaled and rotated blocks, cylinders and
    /// cones, in unions and differences (whose subtracted faces flip).
    #[test]
    fn flat_face_normals_are_the_bits_the_hit_point_gives() {
        let mut random = Random(0xf1a7_face);
        let mut text = String::from("camera at (0, 0, 100)\n");
        let placement = |random: &mut Random| {
            format!(
                "at ({}, {}, {}) scale ({}, {}, {}) rotate ({}, {}, {})",
                random.within(-5.0, 5.0),
                random.within(-5.0, 5.0),
                random.within(-5.0, 5.0),
                random.within(0.1, 4.0),
                random.within(0.1, 4.0),
                random.within(0.1, 4.0),
                random.within(-180.0, 180.0),
                random.within(-180.0, 180.0),
                random.within(-180.0, 180.0),
            )
        };
        for shape in ["block", "cylinder", "cone"] {
            for _ in 0..4 {
                text += &format!("object is white {shape} {}\n", placement(&mut random));
            }
            let (outer, inner) = (placement(&mut random), placement(&mut random));
            text += &format!("object is white {shape} {outer} - block {inner}\n");
            text += &format!("object is white {shape} {outer} + sphere {inner}\n");
        }
        let scene = compile_text(&text, "t.scn", std::path::Path::new(".")).expect("compiles");
        let world = World::new(&scene);
        let (mut flat, mut curved) = (0, 0);
        for _ in 0..20_000 {
            let origin = Vector3::new(
                random.within(-20.0, 20.0),
                random.within(-20.0, 20.0),
                random.within(-20.0, 20.0),
            );
            let toward = Vector3::new(
                random.within(-6.0, 6.0),
                random.within(-6.0, 6.0),
                random.within(-6.0, 6.0),
            );
            let direction = toward - origin;
            let ray = Ray::new(origin, direction * (1.0 / direction.length()));
            for object in 0..world.object_count() as u32 {
                for span in world.object_spans(object, &ray, 0.0, f64::INFINITY) {
                    for crossing in [span.enter, span.exit] {
                        if !crossing.is_surface() {
                            continue;
                        }
                        let shape = world.primitives[crossing.primitive as usize].shape;
                        if flat_face_index(shape, crossing.face).is_some() {
                            flat += 1;
                        } else {
                            curved += 1;
                        }
                        let table = world.normal(&ray, &crossing);
                        let point = normal_from_the_point(&world, &ray, &crossing);
                        assert_eq!(
                            table.to_array().map(f64::to_bits),
                            point.to_array().map(f64::to_bits),
                            "{crossing:?} of {shape:?}"
                        );
                    }
                }
            }
        }
        assert!(
            flat > 10_000 && curved > 10_000,
            "{flat} flat, {curved} curved"
        );
    }

    /// Every face a shape's spans give is either among its flat faces, at
    /// the place the table keeps it, or curved.
    #[test]
    fn flat_faces_are_where_their_index_says() {
        for shape in Shape::ALL {
            for (index, &face) in flat_faces(shape).iter().enumerate() {
                assert_eq!(flat_face_index(shape, face), Some(index as u32));
            }
            assert_eq!(flat_face_index(shape, Face::Quadric), None);
            assert_eq!(flat_face_index(shape, Face::Open), None);
        }
    }
}

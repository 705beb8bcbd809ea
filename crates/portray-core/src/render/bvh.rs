//! A bounding volume hierarchy over objects, built with the surface-area
//! heuristic over binned centroids as a binary tree and then collapsed into
//! four-wide nodes, whose child boxes are stored side by side so that one
//! node opening tests four boxes in a loop the compiler vectorises.

use smallvec::SmallVec;

use crate::geometry::{Bounds3, Vector3};

use super::ray::Ray;
use super::statistics::Counters;

/// A node of the binary tree the build makes first.
#[derive(Clone, Debug)]
struct Node {
    bounds: Bounds3,
    /// Leaf: `count > 0`, items `first..first + count` of `order`.
    /// Interior: `count == 0`, children `first` and `second`.
    first: u32,
    second: u32,
    count: u32,
}

const WIDTH: usize = 4;

/// Four children's boxes, axis by axis, and what each child is.
#[derive(Clone, Debug)]
struct WideNode {
    low: [[f64; WIDTH]; 3],
    high: [[f64; WIDTH]; 3],
    children: [Child; WIDTH],
    child_count: u32,
}

/// A wide node (`count == 0`, `first` its index) or a leaf of `count`
/// items `first..first + count` of `order`.
#[derive(Clone, Copy, Debug, Default)]
struct Child {
    first: u32,
    count: u32,
}

#[derive(Clone, Debug)]
pub struct Bvh {
    /// The binary tree; only the build and the tests read it.
    nodes: Vec<Node>,
    wide: Vec<WideNode>,
    /// The box of everything, tested once per ray.
    root_bounds: Bounds3,
    /// Item indices in leaf order.
    order: Vec<u32>,
}

impl Default for Bvh {
    fn default() -> Self {
        Bvh {
            nodes: Vec::new(),
            wide: Vec::new(),
            root_bounds: Bounds3::EMPTY,
            order: Vec::new(),
        }
    }
}

const BINS: usize = 16;
const LEAF_ITEMS: usize = 2;

impl Bvh {
    /// Builds over the items' boxes; items with empty boxes are left out.
    pub fn build(bounds: &[Bounds3]) -> Bvh {
        Bvh::build_with(bounds, PARALLEL_ITEMS)
    }

    /// As [`Bvh::build`], on the current thread alone.
    pub fn build_serially(bounds: &[Bounds3]) -> Bvh {
        Bvh::build_with(bounds, usize::MAX)
    }

    /// As [`Bvh::build`], building subtrees of `parallel_items` or more
    /// items in parallel.
    fn build_with(bounds: &[Bounds3], parallel_items: usize) -> Bvh {
        // Each item with its box and centre side by side: the build's passes
        // read them in order rather than gathering them by index.
        let mut items: Vec<Item> = (0..bounds.len() as u32)
            .filter(|&i| !bounds[i as usize].is_empty())
            .map(|index| {
                let bounds = bounds[index as usize];
                Item {
                    bounds,
                    centre: (bounds.min + bounds.max) * 0.5,
                    index,
                }
            })
            .collect();
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(items.len() * 2),
            order: Vec::with_capacity(items.len()),
            ..Bvh::default()
        };
        if !items.is_empty() {
            let count = items.len();
            bvh.build_node(parallel_items, &mut items, 0, count, 0);
            bvh.root_bounds = bvh.nodes[0].bounds;
            bvh.collapse(0);
            bvh.nodes = Vec::new();
        }
        bvh
    }

    /// Makes the wide node for binary interior node `index`: its children
    /// are found by opening the largest interior descendant until there are
    /// four. Returns the wide node's index.
    fn collapse(&mut self, index: u32) -> u32 {
        let as_child = |node: &Node, index: u32| Child {
            first: if node.count > 0 { node.first } else { index },
            count: node.count,
        };
        let mut members: SmallVec<[u32; WIDTH]> = SmallVec::new();
        let root = &self.nodes[index as usize];
        if root.count > 0 {
            members.push(index);
        } else {
            members.push(root.first);
            members.push(root.second);
        }
        while members.len() < WIDTH {
            let largest = members
                .iter()
                .enumerate()
                .filter(|(_, &member)| self.nodes[member as usize].count == 0)
                .max_by(|(_, &a), (_, &b)| {
                    area(&self.nodes[a as usize].bounds)
                        .total_cmp(&area(&self.nodes[b as usize].bounds))
                })
                .map(|(position, _)| position);
            let Some(position) = largest else { break };
            let node = &self.nodes[members[position] as usize];
            let (first, second) = (node.first, node.second);
            members[position] = first;
            members.push(second);
        }
        let wide_index = self.wide.len() as u32;
        self.wide.push(WideNode {
            low: [[f64::INFINITY; WIDTH]; 3],
            high: [[f64::NEG_INFINITY; WIDTH]; 3],
            children: [Child::default(); WIDTH],
            child_count: members.len() as u32,
        });
        for (slot, &member) in members.iter().enumerate() {
            let node = &self.nodes[member as usize];
            let bounds = node.bounds;
            let mut child = as_child(node, member);
            if child.count == 0 {
                child.first = self.collapse(member);
            }
            let wide = &mut self.wide[wide_index as usize];
            for (axis, (low, high)) in [
                (bounds.min.x, bounds.max.x),
                (bounds.min.y, bounds.max.y),
                (bounds.min.z, bounds.max.z),
            ]
            .into_iter()
            .enumerate()
            {
                wide.low[axis][slot] = low;
                wide.high[axis][slot] = high;
            }
            wide.children[slot] = child;
        }
        wide_index
    }

    /// Calls `visit(item, t_far)` for every item whose subtree box the ray
    /// meets within `[t_min, t_far]`, nearer subtrees first; `visit` returns
    /// the new `t_far` (shrink it to prune), or `None` to stop.
    pub fn traverse(
        &self,
        ray: &Ray,
        t_min: f64,
        mut t_far: f64,
        counters: &mut Counters,
        mut visit: impl FnMut(u32, f64) -> Option<f64>,
    ) {
        if self.wide.is_empty() {
            return;
        }
        counters.boxes_tested += 1;
        if ray.clip_to_box(&self.root_bounds, t_min, t_far).is_none() {
            counters.boxes_missed += 1;
            return;
        }
        // Children are tested when their parent is opened, and pushed with
        // their entry distance so that a subtree behind the nearest hit
        // found since is skipped without touching its boxes again.
        let origin = [ray.origin.x, ray.origin.y, ray.origin.z];
        let inverse = ray.finite_inverse_direction();
        let mut stack: SmallVec<[(Child, f64); 64]> = SmallVec::new();
        // The nearest child hit is opened next without a trip through the
        // stack; the order is the stack's all the same.
        let mut next = Some((Child { first: 0, count: 0 }, t_min));
        while let Some((child, entry)) = next.take().or_else(|| stack.pop()) {
            if entry > t_far {
                continue;
            }
            if child.count > 0 {
                let items = &self.order[child.first as usize..(child.first + child.count) as usize];
                for &item in items {
                    counters.objects_tested += 1;
                    match visit(item, t_far) {
                        Some(t) => t_far = t,
                        None => return,
                    }
                }
                continue;
            }
            let node = &self.wide[child.first as usize];
            let (near, far) = slabs(node, &origin, &inverse, t_min, t_far);
            // Push the hit children farthest first, the nearest last or next:
            // an insertion sort of at most four, by entry distance.
            let mut hits = [(0.0, 0usize); WIDTH];
            let mut count = 0;
            for slot in 0..node.child_count as usize {
                if near[slot] <= far[slot] {
                    let mut at = count;
                    while at > 0 && hits[at - 1].0 < near[slot] {
                        hits[at] = hits[at - 1];
                        at -= 1;
                    }
                    hits[at] = (near[slot], slot);
                    count += 1;
                }
            }
            counters.boxes_tested += u64::from(node.child_count);
            counters.boxes_missed += u64::from(node.child_count) - count as u64;
            if let Some((&(distance, slot), farther)) = hits[..count].split_last() {
                for &(distance, slot) in farther {
                    stack.push((node.children[slot], distance));
                }
                next = Some((node.children[slot], distance));
            }
        }
    }

    /// Builds the subtree over `items` into `self` (its nodes in pre-order,
    /// left before right, its leaves' items appended to `order`) and
    /// returns its root's index; `depth` is the subtree root's depth. Big
    /// subtrees build their two halves on two threads and splice them in:
    /// the same nodes in the same order as building them one after the
    /// other.
    fn build_node(
        &mut self,
        parallel_items: usize,
        items: &mut [Item],
        start: usize,
        end: usize,
        depth: usize,
    ) -> u32 {
        let slice = &mut items[start..end];
        let (node_bounds, split) = if depth < SAH_DEPTH {
            choose_split(slice)
        } else {
            median_split(slice)
        };
        // Every split leaves items on both sides, so each level is smaller
        // than its parent; the median splits below `SAH_DEPTH` halve them.
        debug_assert!(split.is_none_or(|middle| 0 < middle && middle < slice.len()));
        let index = self.nodes.len() as u32;
        self.nodes.push(Node {
            bounds: node_bounds,
            first: 0,
            second: 0,
            count: 0,
        });
        let Some(middle) = split else {
            let first = self.order.len() as u32;
            self.order.extend(slice.iter().map(|item| item.index));
            let node = &mut self.nodes[index as usize];
            node.first = first;
            node.count = slice.len() as u32;
            return index;
        };
        let (left, right) = if slice.len() >= parallel_items {
            let (low, high) = slice.split_at_mut(middle);
            let (mut left, mut right) = (Bvh::default(), Bvh::default());
            rayon::join(
                || left.build_node(parallel_items, low, 0, middle, depth + 1),
                || right.build_node(parallel_items, high, 0, end - start - middle, depth + 1),
            );
            let left_root = self.splice(left);
            let right_root = self.splice(right);
            (left_root, right_root)
        } else {
            let left = self.build_node(parallel_items, items, start, start + middle, depth + 1);
            let right = self.build_node(parallel_items, items, start + middle, end, depth + 1);
            (left, right)
        };
        let node = &mut self.nodes[index as usize];
        node.first = left;
        node.second = right;
        index
    }

    /// Appends a subtree built on its own, renumbering its nodes and its
    /// leaves' items; returns its root's new index.
    fn splice(&mut self, part: Bvh) -> u32 {
        let node_offset = self.nodes.len() as u32;
        let order_offset = self.order.len() as u32;
        self.nodes.extend(part.nodes.into_iter().map(|mut node| {
            if node.count > 0 {
                node.first += order_offset;
            } else {
                node.first += node_offset;
                node.second += node_offset;
            }
            node
        }));
        self.order.extend(part.order);
        node_offset
    }

    #[cfg(test)]
    pub fn depth(&self) -> usize {
        fn walk(nodes: &[WideNode], index: usize) -> usize {
            let node = &nodes[index];
            1 + node.children[..node.child_count as usize]
                .iter()
                .map(|child| {
                    if child.count > 0 {
                        0
                    } else {
                        walk(nodes, child.first as usize)
                    }
                })
                .max()
                .unwrap_or(0)
        }
        if self.wide.is_empty() {
            0
        } else {
            walk(&self.wide, 0)
        }
    }
}

/// Subtrees of at least this many items build their halves in parallel.
const PARALLEL_ITEMS: usize = 4096;
/// Below this depth nodes split at their median instead of by the
/// surface-area heuristic, which may cut off one item a level (centroids
/// spread exponentially, boxes whose areas overflow): the tree is then at
/// most this deep plus the 32 halvings of `u32` items, and its build and
/// walks recurse no deeper however the boxes lie.
const SAH_DEPTH: usize = 64;

/// An item of the build: its index, box and the box's centre.
#[derive(Clone, Copy, Debug)]
struct Item {
    bounds: Bounds3,
    centre: Vector3,
    index: u32,
}

/// The union of two boxes that are each empty (`Bounds3::EMPTY`) or not,
/// as every item's is: `Bounds3::union` without its branches.
#[inline]
fn merge(a: &Bounds3, b: &Bounds3) -> Bounds3 {
    let low = |p: f64, q: f64| if q < p { q } else { p };
    let high = |p: f64, q: f64| if q > p { q } else { p };
    Bounds3::new(
        Vector3::new(
            low(a.min.x, b.min.x),
            low(a.min.y, b.min.y),
            low(a.min.z, b.min.z),
        ),
        Vector3::new(
            high(a.max.x, b.max.x),
            high(a.max.y, b.max.y),
            high(a.max.z, b.max.z),
        ),
    )
}

/// The node's box and its items' centroids' box, in one pass.
fn bounds_and_centroids(slice: &[Item]) -> (Bounds3, Bounds3) {
    slice
        .iter()
        .fold((Bounds3::EMPTY, Bounds3::EMPTY), |(boxes, points), item| {
            (
                merge(&boxes, &item.bounds),
                merge(&points, &Bounds3::from_point(item.centre)),
            )
        })
}

/// The coordinate, of a vector, along which the centroids spread most.
fn widest_axis(centroid_bounds: &Bounds3) -> impl Fn(Vector3) -> f64 {
    let extent = centroid_bounds.max - centroid_bounds.min;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    move |v: Vector3| [v.x, v.y, v.z][axis]
}

/// The box of `slice`'s items and where to split them (reordering
/// `slice` so that the first part comes first), or `None` for a leaf: the
/// split of least surface-area cost over binned centroids.
fn choose_split(slice: &mut [Item]) -> (Bounds3, Option<usize>) {
    let (node_bounds, centroid_bounds) = bounds_and_centroids(slice);
    if slice.len() <= LEAF_ITEMS {
        return (node_bounds, None);
    }
    let component = widest_axis(&centroid_bounds);
    let extent = centroid_bounds.max - centroid_bounds.min;
    let (low, width) = (component(centroid_bounds.min), component(extent));
    if width <= 0.0 {
        return (node_bounds, None);
    }
    if slice.len() <= EXACT_ITEMS {
        return (
            node_bounds,
            exact_split(slice, &node_bounds, |item| component(item.centre)),
        );
    }
    // Bin the centroids and pick the split of least surface-area cost.
    let bins_per_unit = BINS as f64 / width;
    let bin_of =
        |item: &Item| (((component(item.centre) - low) * bins_per_unit) as usize).min(BINS - 1);
    let mut bin_bounds = [Bounds3::EMPTY; BINS];
    let mut bin_counts = [0usize; BINS];
    for item in slice.iter() {
        let bin = bin_of(item);
        bin_bounds[bin] = merge(&bin_bounds[bin], &item.bounds);
        bin_counts[bin] += 1;
    }
    // Sweep once from each side: the box and count left of every split.
    let mut left_areas = [0.0; BINS];
    let mut left_counts = [0usize; BINS];
    let (mut running, mut count) = (Bounds3::EMPTY, 0);
    for bin in 0..BINS - 1 {
        running = running.union(&bin_bounds[bin]);
        count += bin_counts[bin];
        left_areas[bin + 1] = area(&running);
        left_counts[bin + 1] = count;
    }
    let mut best = (f64::INFINITY, 0);
    let (mut running, mut right_count) = (Bounds3::EMPTY, 0);
    for split in (1..BINS).rev() {
        running = running.union(&bin_bounds[split]);
        right_count += bin_counts[split];
        let left_count = left_counts[split];
        if left_count == 0 || right_count == 0 {
            continue;
        }
        let cost = left_areas[split] * left_count as f64 + area(&running) * right_count as f64;
        if cost < best.0 {
            best = (cost, split);
        }
    }
    let leaf_cost = area(&node_bounds) * slice.len() as f64;
    if best.0 >= leaf_cost && slice.len() <= 8 {
        return (node_bounds, None);
    }
    let mut middle = if best.0.is_finite() {
        partition(slice, |item| bin_of(item) < best.1)
    } else {
        slice.len() / 2
    };
    if middle == 0 || middle == slice.len() {
        slice.sort_by(|a, b| component(a.centre).total_cmp(&component(b.centre)));
        middle = slice.len() / 2;
    }
    (node_bounds, Some(middle))
}

/// Nodes of at most this many items are split by sorting their items:
/// every split is priced, at less cost than setting up the bins.
const EXACT_ITEMS: usize = 12;

/// Where [`choose_split`] splits a node of at most [`EXACT_ITEMS`] items
/// (or `None` for a leaf): sorted along the axis by `key`, every split
/// between neighbours priced.
fn exact_split(
    slice: &mut [Item],
    node_bounds: &Bounds3,
    key: impl Fn(&Item) -> f64,
) -> Option<usize> {
    // By insertion: the runs are short, and ties keep their order.
    for next in 1..slice.len() {
        let mut at = next;
        while at > 0 && key(&slice[at]) < key(&slice[at - 1]) {
            slice.swap(at, at - 1);
            at -= 1;
        }
    }
    let count = slice.len();
    let mut right_areas = [0.0; EXACT_ITEMS];
    let mut running = Bounds3::EMPTY;
    for index in (1..count).rev() {
        running = merge(&running, &slice[index].bounds);
        right_areas[index] = area(&running);
    }
    let mut best = (f64::INFINITY, 0);
    let mut running = Bounds3::EMPTY;
    for index in 1..count {
        running = merge(&running, &slice[index - 1].bounds);
        let cost = area(&running) * index as f64 + right_areas[index] * (count - index) as f64;
        if cost < best.0 {
            best = (cost, index);
        }
    }
    if best.0 >= area(node_bounds) * count as f64 && count <= 8 {
        return None;
    }
    // No split was priced (areas that overflow or are NaN): the median of
    // the sorted items, so that both sides keep some.
    Some(if best.1 == 0 { count / 2 } else { best.1 })
}

/// The box of `slice`'s items and the split at their median along the
/// axis their centroids spread most along (reordering `slice`), or `None`
/// for a leaf of at most [`LEAF_ITEMS`]: a split that always halves,
/// whatever the boxes (NaN and infinite coordinates sort by `total_cmp`).
fn median_split(slice: &mut [Item]) -> (Bounds3, Option<usize>) {
    let (node_bounds, centroid_bounds) = bounds_and_centroids(slice);
    if slice.len() <= LEAF_ITEMS {
        return (node_bounds, None);
    }
    let component = widest_axis(&centroid_bounds);
    slice.sort_unstable_by(|a, b| component(a.centre).total_cmp(&component(b.centre)));
    (node_bounds, Some(slice.len() / 2))
}

/// The near and far ends of `[t_min, t_max]` within each child box of
/// `node`; a child is missed where near > far. The far ends are widened by
/// a few ulps so that round-off never culls a grazing hit; the inverse
/// direction is finite, so no product is NaN and plain comparisons serve
/// as min and max.
#[inline]
fn slabs(
    node: &WideNode,
    origin: &[f64; 3],
    inverse: &[f64; 3],
    t_min: f64,
    t_max: f64,
) -> ([f64; WIDTH], [f64; WIDTH]) {
    let mut near = [t_min; WIDTH];
    let mut far = [t_max; WIDTH];
    for axis in 0..3 {
        for slot in 0..WIDTH {
            let t0 = (node.low[axis][slot] - origin[axis]) * inverse[axis];
            let t1 = (node.high[axis][slot] - origin[axis]) * inverse[axis];
            let (entry, exit) = if t0 < t1 { (t0, t1) } else { (t1, t0) };
            let exit = exit * (1.0 + 4.0 * f64::EPSILON);
            near[slot] = if entry > near[slot] {
                entry
            } else {
                near[slot]
            };
            far[slot] = if exit < far[slot] { exit } else { far[slot] };
        }
    }
    (near, far)
}

fn area(bounds: &Bounds3) -> f64 {
    if bounds.is_empty() {
        return 0.0;
    }
    let d = bounds.max - bounds.min;
    2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
}

fn partition<T>(slice: &mut [T], predicate: impl Fn(&T) -> bool) -> usize {
    let mut next = 0;
    for index in 0..slice.len() {
        if predicate(&slice[index]) {
            slice.swap(next, index);
            next += 1;
        }
    }
    next
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::test_random::Random;

    /// The items a walk along all of `ray` visits, in the order visited.
    fn visited(bvh: &Bvh, ray: &Ray) -> Vec<u32> {
        let mut items = Vec::new();
        bvh.traverse(
            ray,
            0.0,
            f64::INFINITY,
            &mut Counters::default(),
            |item, far| {
                items.push(item);
                Some(far)
            },
        );
        items
    }

    /// A box of a hostile kind: huge, infinite, NaN, of zero size, equal to
    /// others, or spread exponentially, mixed with ordinary ones.
    fn hostile_box(random: &mut Random, kind: u32, index: usize) -> Bounds3 {
        let coordinate = |random: &mut Random| match (random.uniform() * 8.0) as u32 {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => random.within(-1.0, 1.0) * f64::MAX,
            4 => random.within(-1e300, 1e300),
            5 => random.within(-1e154, 1e154) * 10.0,
            _ => random.within(-10.0, 10.0),
        };
        match kind {
            // Every coordinate from the hostile list.
            0 => {
                let a = Vector3::new(coordinate(random), coordinate(random), coordinate(random));
                let b = Vector3::new(coordinate(random), coordinate(random), coordinate(random));
                Bounds3::new(a.min(b), a.max(b))
            }
            // All the same box.
            1 => Bounds3::new(
                Vector3::new(1e300, -1e300, 0.0),
                Vector3::new(f64::MAX, 1e300, 1.0),
            ),
            // Points (zero size), many of them equal.
            2 => Bounds3::from_point(Vector3::new(
                (index % 3) as f64,
                0.0,
                f64::from(index as u32 % 2),
            )),
            // Centroids 2^k apart: the surface-area heuristic cuts one a level.
            3 => {
                let at = 2f64.powi((index % 1000) as i32 - 100);
                Bounds3::new(Vector3::new(at, 0.0, 0.0), Vector3::new(at * 1.5, 1.0, 1.0))
            }
            // Boxes whose areas overflow, side by side.
            4 => {
                let x = index as f64 * 1e150;
                Bounds3::new(
                    Vector3::new(x, -1e154, -1e154),
                    Vector3::new(x + 1e150, 1e154, 1e154),
                )
            }
            _ => {
                let centre = Vector3::new(
                    random.within(-10.0, 10.0),
                    random.within(-10.0, 10.0),
                    random.within(-10.0, 10.0),
                );
                Bounds3::new(centre, centre + Vector3::new(1.0, 1.0, 1.0))
            }
        }
    }

    /// Thousands of hostile box sets: every build ends, holds each item
    /// with a box once, stays shallow, and a walk visits every finite box
    /// a ray meets.
    #[test]
    fn hostile_boxes_build_shallow_complete_trees() {
        let mut random = Random(0x0bad_c0de_dead_beef);
        let mut sets = 0;
        for round in 0..3000 {
            let kind = round % 6;
            let count = match round % 5 {
                0 => 1 + (random.uniform() * 12.0) as usize,
                1 => 9 + (random.uniform() * 4.0) as usize,
                2 => 13 + (random.uniform() * 100.0) as usize,
                3 => 1000 + (random.uniform() * 1000.0) as usize,
                _ => 2 + (random.uniform() * 30.0) as usize,
            };
            let bounds: Vec<Bounds3> = (0..count)
                .map(|index| {
                    // A few ordinary boxes among the hostile ones.
                    let kind = if random.uniform() < 0.1 { 5 } else { kind };
                    hostile_box(&mut random, kind as u32, index)
                })
                .collect();
            let parallel = if round % 7 == 0 { 64 } else { usize::MAX };
            let bvh = Bvh::build_with(&bounds, parallel);
            let mut listed = bvh.order.clone();
            listed.sort_unstable();
            let expected: Vec<u32> = (0..count as u32)
                .filter(|&i| !bounds[i as usize].is_empty())
                .collect();
            assert_eq!(listed, expected, "round {round}");
            assert!(
                bvh.depth() <= SAH_DEPTH + 33,
                "round {round}: depth {}",
                bvh.depth()
            );
            let ray = Ray::new(
                Vector3::new(
                    -20.0,
                    random.within(-10.0, 10.0),
                    random.within(-10.0, 10.0),
                ),
                Vector3::new(1.0, 0.0, 0.0),
            );
            let mut seen = vec![false; count];
            for item in visited(&bvh, &ray) {
                seen[item as usize] = true;
            }
            for (index, box_) in bounds.iter().enumerate() {
                let finite = box_.min.is_finite() && box_.max.is_finite();
                if finite && ray.clip_to_box(box_, 0.0, f64::INFINITY).is_some() {
                    assert!(
                        seen[index],
                        "round {round}: box {index} {box_:?} not visited"
                    );
                }
            }
            sets += 1;
        }
        assert_eq!(sets, 3000);
    }

    /// The split of a node whose every cost overflows keeps items on both
    /// sides (it returned 0, and the build recursed forever: SIGSEGV).
    #[test]
    fn a_node_of_overflowing_areas_splits_in_two() {
        for count in 3..=EXACT_ITEMS {
            let mut items: Vec<Item> = (0..count)
                .map(|index| {
                    let bounds = hostile_box(&mut Random(1), 4, index);
                    Item {
                        bounds,
                        centre: (bounds.min + bounds.max) * 0.5,
                        index: index as u32,
                    }
                })
                .collect();
            let (_, split) = choose_split(&mut items);
            assert!(
                split.is_none_or(|middle| 0 < middle && middle < count),
                "{count}: {split:?}"
            );
        }
    }

    #[test]
    fn the_parallel_build_makes_the_same_tree() {
        let mut state = 7u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let bounds: Vec<Bounds3> = (0..20_000)
            .map(|_| {
                let c = Vector3::new(next() * 100.0, next() * 100.0, next() * 100.0);
                let r = next() + 0.01;
                Bounds3::new(c, c + Vector3::new(r, r, r))
            })
            .collect();
        let one_by_one = Bvh::build_with(&bounds, usize::MAX);
        let parallel = Bvh::build_with(&bounds, 64);
        assert_eq!(one_by_one.order, parallel.order);
        assert_eq!(one_by_one.wide.len(), parallel.wide.len());
        for (a, b) in one_by_one.wide.iter().zip(&parallel.wide) {
            assert_eq!(
                (a.low, a.high, a.child_count),
                (b.low, b.high, b.child_count)
            );
            for (x, y) in a.children.iter().zip(&b.children) {
                assert_eq!((x.first, x.count), (y.first, y.count));
            }
        }
    }

    #[test]
    fn every_item_is_found_once() {
        let bounds: Vec<Bounds3> = (0..1000)
            .map(|i| {
                let c = Vector3::new(
                    (i % 10) as f64 * 3.0,
                    ((i / 10) % 10) as f64 * 3.0,
                    (i / 100) as f64 * 3.0,
                );
                Bounds3::new(c, c + Vector3::new(1.0, 1.0, 1.0))
            })
            .collect();
        let bvh = Bvh::build(&bounds);
        assert!(bvh.depth() < 40, "depth {}", bvh.depth());
        let mut sorted = bvh.order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..1000).collect::<Vec<u32>>());
        // A ray along x through the row y = z = 0.5 meets exactly ten boxes.
        let ray = Ray::new(Vector3::new(-5.0, 0.5, 0.5), Vector3::new(1.0, 0.0, 0.0));
        let mut seen: Vec<u32> = visited(&bvh, &ray)
            .into_iter()
            .filter(|&item| {
                ray.clip_to_box(&bounds[item as usize], 0.0, f64::INFINITY)
                    .is_some()
            })
            .collect();
        seen.sort_unstable();
        assert_eq!(seen, (0..10).collect::<Vec<u32>>());
    }
}

//! A bounding volume hierarchy over objects, built with the surface-area
//! heuristic over binned centroids.

use smallvec::SmallVec;

use crate::geometry::{Bounds3, Vector3};

use super::ray::Ray;

#[derive(Clone, Debug)]
struct Node {
    bounds: Bounds3,
    /// Leaf: `count > 0`, items `first..first + count` of `order`.
    /// Interior: `count == 0`, children `first` and `first + 1`... stored as
    /// the left child index in `first` and the right in `second`.
    first: u32,
    second: u32,
    count: u32,
}

#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// Item indices in leaf order.
    order: Vec<u32>,
}

const BINS: usize = 16;
const LEAF_ITEMS: usize = 2;

impl Bvh {
    /// Builds over the items' boxes; items with empty boxes are left out.
    pub fn build(bounds: &[Bounds3]) -> Bvh {
        let mut items: Vec<u32> = (0..bounds.len() as u32)
            .filter(|&i| !bounds[i as usize].is_empty())
            .collect();
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(items.len() * 2),
            order: Vec::with_capacity(items.len()),
        };
        if !items.is_empty() {
            let count = items.len();
            bvh.build_node(bounds, &mut items, 0, count);
        }
        bvh
    }

    fn build_node(
        &mut self,
        bounds: &[Bounds3],
        items: &mut [u32],
        start: usize,
        end: usize,
    ) -> u32 {
        let slice = &mut items[start..end];
        let node_bounds = slice
            .iter()
            .fold(Bounds3::EMPTY, |acc, &i| acc.union(&bounds[i as usize]));
        let index = self.nodes.len() as u32;
        self.nodes.push(Node {
            bounds: node_bounds,
            first: 0,
            second: 0,
            count: 0,
        });
        let make_leaf = |bvh: &mut Bvh, slice: &[u32]| {
            let first = bvh.order.len() as u32;
            bvh.order.extend_from_slice(slice);
            let node = &mut bvh.nodes[index as usize];
            node.first = first;
            node.count = slice.len() as u32;
        };
        if slice.len() <= LEAF_ITEMS {
            make_leaf(self, slice);
            return index;
        }
        let centre = |i: u32| {
            let b = &bounds[i as usize];
            (b.min + b.max) * 0.5
        };
        let centroid_bounds = slice.iter().fold(Bounds3::EMPTY, |acc, &i| {
            acc.union(&Bounds3::from_point(centre(i)))
        });
        let extent = centroid_bounds.max - centroid_bounds.min;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let component = |v: Vector3| [v.x, v.y, v.z][axis];
        let (low, width) = (component(centroid_bounds.min), component(extent));
        if width <= 0.0 {
            make_leaf(self, slice);
            return index;
        }
        // Bin the centroids and pick the split of least surface-area cost.
        let bin_of =
            |i: u32| (((component(centre(i)) - low) / width * BINS as f64) as usize).min(BINS - 1);
        let mut bin_bounds = [Bounds3::EMPTY; BINS];
        let mut bin_counts = [0usize; BINS];
        for &i in slice.iter() {
            let bin = bin_of(i);
            bin_bounds[bin] = bin_bounds[bin].union(&bounds[i as usize]);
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
            make_leaf(self, slice);
            return index;
        }
        let mut middle = if best.0.is_finite() {
            partition(slice, |&i| bin_of(i) < best.1)
        } else {
            slice.len() / 2
        };
        if middle == 0 || middle == slice.len() {
            slice.sort_by(|&a, &b| component(centre(a)).total_cmp(&component(centre(b))));
            middle = slice.len() / 2;
        }
        let left = self.build_node(bounds, items, start, start + middle);
        let right = self.build_node(bounds, items, start + middle, end);
        let node = &mut self.nodes[index as usize];
        node.first = left;
        node.second = right;
        index
    }

    /// Calls `visit(item, t_far)` for every item whose subtree box the ray
    /// meets within `[t_min, t_far]`, nearer subtrees first; `visit` returns
    /// the new `t_far` (shrink it to prune), or `None` to stop.
    pub fn traverse(
        &self,
        ray: &Ray,
        t_min: f64,
        mut t_far: f64,
        mut visit: impl FnMut(u32, f64) -> Option<f64>,
    ) {
        if self.nodes.is_empty() {
            return;
        }
        // Children are tested when their parent is opened, and pushed with
        // their entry distance so that a subtree behind the nearest hit
        // found since is skipped without touching its box again.
        let Some((root_near, _)) = ray.clip_to_box(&self.nodes[0].bounds, t_min, t_far) else {
            return;
        };
        let mut stack: SmallVec<[(u32, f64); 64]> = SmallVec::new();
        stack.push((0, root_near));
        while let Some((index, entry)) = stack.pop() {
            if entry > t_far {
                continue;
            }
            let node = &self.nodes[index as usize];
            if node.count > 0 {
                for &item in &self.order[node.first as usize..(node.first + node.count) as usize] {
                    match visit(item, t_far) {
                        Some(t) => t_far = t,
                        None => return,
                    }
                }
                continue;
            }
            let first = ray.clip_to_box(&self.nodes[node.first as usize].bounds, t_min, t_far);
            let second = ray.clip_to_box(&self.nodes[node.second as usize].bounds, t_min, t_far);
            match (first, second) {
                (Some((a, _)), Some((b, _))) => {
                    // The nearer child goes on top, to be opened first.
                    if a <= b {
                        stack.push((node.second, b));
                        stack.push((node.first, a));
                    } else {
                        stack.push((node.first, a));
                        stack.push((node.second, b));
                    }
                }
                (Some((a, _)), None) => stack.push((node.first, a)),
                (None, Some((b, _))) => stack.push((node.second, b)),
                (None, None) => {}
            }
        }
    }

    #[cfg(test)]
    pub fn depth(&self) -> usize {
        fn walk(nodes: &[Node], index: usize) -> usize {
            let node = &nodes[index];
            if node.count > 0 {
                1
            } else {
                1 + walk(nodes, node.first as usize).max(walk(nodes, node.second as usize))
            }
        }
        if self.nodes.is_empty() {
            0
        } else {
            walk(&self.nodes, 0)
        }
    }
}

fn area(bounds: &Bounds3) -> f64 {
    if bounds.is_empty() {
        return 0.0;
    }
    let d = bounds.max - bounds.min;
    2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
}

fn partition(slice: &mut [u32], predicate: impl Fn(&u32) -> bool) -> usize {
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
        let mut seen = Vec::new();
        bvh.traverse(&ray, 0.0, f64::INFINITY, |item, far| {
            if ray.clip_to_box(&bounds[item as usize], 0.0, far).is_some() {
                seen.push(item);
            }
            Some(far)
        });
        seen.sort_unstable();
        assert_eq!(seen, (0..10).collect::<Vec<u32>>());
    }
}

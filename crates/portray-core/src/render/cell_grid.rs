//! A grid of cells over a rectangle of a plane, each listing the objects
//! whose footprints (rectangles of the plane) touch it: what the camera
//! buffer and the beam buffer are made of. Each object's box lands on the
//! plane by some projection, the grid lists it where it lands, and a ray
//! whose points all land in one place looks that place's cell up.

use super::light_buffer::Candidate;

/// A cell's range that stands for "walk the hierarchy".
const HIERARCHY: (u32, u32) = (u32::MAX, u32::MAX);
/// The listing may take at most this many entries per cell; footprints too
/// big for the cells take bigger cells.
const ENTRIES_PER_CELL: usize = 32;
/// At most this many cells along either side: a rectangle of the plane
/// far longer than wide (a huge or infinite footprint beside a thin one)
/// would otherwise ask for more columns than memory holds.
const MOST_CELLS_ALONG: f64 = 65_536.0;

/// Where an object's box lands on the grid's plane.
#[derive(Clone, Copy, Debug)]
pub enum Footprint {
    Nowhere,
    Everywhere,
    /// The rectangle from `low` to `high`, both corners included.
    Within {
        low: [f64; 2],
        high: [f64; 2],
    },
}

/// What a grid is built for.
pub struct Layout {
    /// The corner of the covered rectangle and its size.
    pub corner: [f64; 2],
    pub size: [f64; 2],
    /// About this many cells (at least one, and fewer while footprints
    /// would take more than `ENTRIES_PER_CELL` entries a cell).
    pub cells: usize,
    /// A cell listing more objects than this leaves its rays to the hierarchy.
    pub most_candidates: usize,
    /// Whether each cell lists its objects nearest first (else in the
    /// objects' order).
    pub nearest_first: bool,
}

pub struct CellGrid {
    corner: [f64; 2],
    cells_per_unit: f64,
    columns: usize,
    rows: usize,
    /// Each cell's range of `candidates`, row by row.
    cells: Vec<(u32, u32)>,
    /// Each cell's objects.
    candidates: Vec<Candidate>,
    /// Whether some cell sends its rays to the hierarchy.
    pub defers: bool,
}

impl CellGrid {
    /// The grid of `footprints` (object `i` is `footprints[i]`, at
    /// `nearest[i]`); cells that would list an object for which `listable`
    /// fails send their rays through the hierarchy.
    pub fn new(
        layout: &Layout,
        footprints: &[Footprint],
        nearest: &[f64],
        listable: impl Fn(u32) -> bool,
    ) -> CellGrid {
        let area = layout.size[0] * layout.size[1];
        let mut side = if area > 0.0 && area.is_finite() {
            (area / layout.cells.max(1) as f64).sqrt()
        } else {
            f64::INFINITY
        };
        // Then the grid has at most `cells + 2 MOST_CELLS_ALONG + 1` cells.
        side = side.max(layout.size[0].max(layout.size[1]) / MOST_CELLS_ALONG);
        let (mut grid, rectangles) = loop {
            let count = |length: f64| {
                let cells = (length / side).ceil();
                if cells.is_finite() && cells >= 1.0 {
                    cells as usize
                } else {
                    1
                }
            };
            let grid = CellGrid {
                corner: layout.corner,
                cells_per_unit: if side.is_finite() { 1.0 / side } else { 0.0 },
                columns: count(layout.size[0]),
                rows: count(layout.size[1]),
                cells: Vec::new(),
                candidates: Vec::new(),
                defers: false,
            };
            let rectangles: Vec<(u32, Rectangle)> = (0..footprints.len() as u32)
                .filter_map(|object| Some((object, grid.rectangle(&footprints[object as usize])?)))
                .collect();
            let entries: usize = rectangles.iter().map(|(_, r)| r.cell_count()).sum();
            let cell_count = grid.columns * grid.rows;
            if entries <= ENTRIES_PER_CELL * cell_count || cell_count == 1 {
                break (grid, rectangles);
            }
            side *= 2.0;
        };

        // Count each cell's objects (a cell that must defer to the hierarchy
        // takes the top bit), then lay the lists out one after another.
        const DEFER: u32 = 1 << 31;
        let cell_count = grid.columns * grid.rows;
        let mut counts = vec![0u32; cell_count];
        for (object, rectangle) in &rectangles {
            let defer = if listable(*object) { 0 } else { DEFER };
            rectangle.each_cell(grid.columns, |cell| {
                counts[cell] = (counts[cell] + 1) | defer
            });
        }
        let mut cells = counts;
        let mut next = 0u32;
        for cell in &mut cells {
            let count = *cell;
            *cell = if count as usize <= layout.most_candidates {
                next += count;
                next - count
            } else {
                u32::MAX
            };
        }
        let mut cells: Vec<(u32, u32)> = cells
            .into_iter()
            .map(|start| {
                if start == u32::MAX {
                    HIERARCHY
                } else {
                    (start, start)
                }
            })
            .collect();
        let mut candidates = vec![
            Candidate {
                object: 0,
                nearest: 0.0
            };
            next as usize
        ];
        for &(object, ref rectangle) in &rectangles {
            let nearest = nearest[object as usize];
            rectangle.each_cell(grid.columns, |cell| {
                let range = &mut cells[cell];
                if *range != HIERARCHY {
                    candidates[range.1 as usize] = Candidate { object, nearest };
                    range.1 += 1;
                }
            });
        }
        // Nearest first, so that a search for the first hit stops at the
        // first object beyond it; by insertion, the lists being short.
        for &(start, end) in cells.iter().filter(|_| layout.nearest_first) {
            if (start, end) != HIERARCHY && end - start > 1 {
                let list = &mut candidates[start as usize..end as usize];
                for next in 1..list.len() {
                    let mut at = next;
                    while at > 0 && before(&list[at], &list[at - 1]) {
                        list.swap(at, at - 1);
                        at -= 1;
                    }
                }
            }
        }
        grid.defers = cells.contains(&HIERARCHY);
        grid.cells = cells;
        grid.candidates = candidates;
        grid
    }

    /// The objects whose footprints may hold the point `(u, v)` of the
    /// plane (nearest first if the layout said so), or `None` when its rays must walk the hierarchy.
    #[inline]
    pub fn candidates_at(&self, u: f64, v: f64) -> Option<&[Candidate]> {
        let cell = self.row_of(v) * self.columns + self.column_of(u);
        let (start, end) = self.cells[cell];
        (start != u32::MAX).then(|| &self.candidates[start as usize..end as usize])
    }

    /// The number of cells, and how many of them send their rays to the
    /// hierarchy.
    #[cfg(test)]
    pub fn cell_counts(&self) -> (usize, usize) {
        let deferred = self.cells.iter().filter(|&&cell| cell == HIERARCHY).count();
        (self.cells.len(), deferred)
    }

    /// Which column `u` falls in: monotonic, so that a rectangle covers
    /// every column its points fall in.
    #[inline]
    fn column_of(&self, u: f64) -> usize {
        cell_index((u - self.corner[0]) * self.cells_per_unit, self.columns)
    }

    #[inline]
    fn row_of(&self, v: f64) -> usize {
        cell_index((v - self.corner[1]) * self.cells_per_unit, self.rows)
    }

    fn rectangle(&self, footprint: &Footprint) -> Option<Rectangle> {
        match *footprint {
            Footprint::Nowhere => None,
            Footprint::Everywhere => Some(Rectangle {
                columns: (0, self.columns - 1),
                rows: (0, self.rows - 1),
            }),
            Footprint::Within { low, high } => {
                if !(low[0] <= high[0] && low[1] <= high[1]) {
                    return None;
                }
                Some(Rectangle {
                    columns: (self.column_of(low[0]), self.column_of(high[0])),
                    rows: (self.row_of(low[1]), self.row_of(high[1])),
                })
            }
        }
    }
}

/// Whether candidate `a` comes before `b`: nearer, or as near and first.
#[inline]
fn before(a: &Candidate, b: &Candidate) -> bool {
    a.nearest
        .total_cmp(&b.nearest)
        .then(a.object.cmp(&b.object))
        .is_lt()
}

/// The cell of a position measured in cells, clamped to `0..count`: a
/// point beyond the grid's edge takes the edge's cell, whose list holds
/// every footprint reaching that far.
#[inline]
fn cell_index(position: f64, count: usize) -> usize {
    // `as` truncates toward zero, saturates (a negative position, however
    // small, gives 0) and takes NaN to 0: the floor of the position clamped
    // at 0, without a rounding step.
    (position as usize).min(count - 1)
}

struct Rectangle {
    columns: (usize, usize),
    rows: (usize, usize),
}

impl Rectangle {
    fn cell_count(&self) -> usize {
        (self.columns.1 + 1 - self.columns.0) * (self.rows.1 + 1 - self.rows.0)
    }

    fn each_cell(&self, columns: usize, mut visit: impl FnMut(usize)) {
        for row in self.rows.0..=self.rows.1 {
            for column in self.columns.0..=self.columns.1 {
                visit(row * columns + column);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::test_random::Random;

    /// The cell index is the floor of the position clamped to the grid,
    /// as it was worked out before (`floor`, then `max(0)`), for every kind
    /// of position: fractions, whole numbers, tiny and huge magnitudes of
    /// either sign, signed zeros, infinities and NaN.
    #[test]
    fn cell_indices_are_the_clamped_floors() {
        let clamped_floor =
            |position: f64, count: usize| (position.floor().max(0.0) as usize).min(count - 1);
        let mut random = Random(0xce11_1dea);
        let mut positions = vec![
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            0.5,
            -0.5,
            1.0,
            -1.0,
            1.0 - f64::EPSILON,
            -1.0 + f64::EPSILON,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            18_446_744_073_709_551_616.0,
        ];
        for _ in 0..100_000 {
            let magnitude = 10f64.powf(random.within(-20.0, 25.0));
            let whole = (random.within(0.0, 70.0)).floor();
            let sign = if random.uniform() < 0.5 { -1.0 } else { 1.0 };
            positions.extend([sign * magnitude, sign * whole, sign * (whole + 0.5)]);
        }
        for count in [1, 2, 7, 64, 1 << 20] {
            for &position in &positions {
                assert_eq!(
                    cell_index(position, count),
                    clamped_floor(position, count),
                    "{position} of {count}"
                );
            }
        }
    }

    #[test]
    fn footprints_are_listed_in_every_cell_they_touch_nearest_first() {
        let layout = Layout {
            corner: [0.0, 0.0],
            size: [10.0, 10.0],
            cells: 100,
            most_candidates: 2,
            nearest_first: true,
        };
        let footprints = [
            Footprint::Within {
                low: [0.5, 0.5],
                high: [2.0, 1.5],
            },
            Footprint::Everywhere,
            Footprint::Nowhere,
            Footprint::Within {
                low: [1.9, -5.0],
                high: [30.0, 0.2],
            },
        ];
        let grid = CellGrid::new(&layout, &footprints, &[3.0, 5.0, 0.0, 1.0], |_| true);
        let objects = |u, v| {
            grid.candidates_at(u, v)
                .map(|listed| listed.iter().map(|c| c.object).collect::<Vec<_>>())
        };
        assert_eq!(objects(0.7, 1.2), Some(vec![0, 1]));
        assert_eq!(objects(5.0, 5.0), Some(vec![1]));
        assert_eq!(objects(2.0, 1.0), Some(vec![0, 1]));
        assert_eq!(objects(9.0, 0.1), Some(vec![3, 1]));
        // Beyond the edge: the edge's cell.
        assert_eq!(objects(40.0, -3.0), Some(vec![3, 1]));
        // Three objects in a cell (two cells): more than two, so the hierarchy.
        assert_eq!(objects(1.95, 0.1), None);
        assert_eq!(grid.cell_counts(), (100, 2));
        assert!(grid.defers);
        let opaque = CellGrid::new(&layout, &footprints, &[3.0, 5.0, 0.0, 1.0], |o| o != 0);
        assert_eq!(opaque.candidates_at(0.7, 1.2), None);
        assert!(opaque.candidates_at(5.0, 5.0).is_some());
    }

    /// Grids over hostile rectangles (huge, infinite, NaN, of zero size,
    /// far longer than wide) stay small, and every point's cell lists
    /// every finite footprint holding it.
    #[test]
    fn hostile_layouts_make_small_grids_that_miss_nothing() {
        let mut random = crate::render::test_random::Random(0x1234_5678_9abc_def1);
        let value = |random: &mut crate::render::test_random::Random| match (random.uniform() * 9.0)
            as u32
        {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => -f64::MAX,
            3 => random.within(-1e300, 1e300),
            4 => random.within(-1e-300, 1e-300),
            5 => 0.0,
            _ => random.within(-100.0, 100.0),
        };
        for round in 0..2000 {
            let cells = 1 + (random.uniform() * 70_000.0) as usize;
            let corner = [value(&mut random), value(&mut random)];
            let size = [value(&mut random).abs(), value(&mut random).abs()];
            let layout = Layout {
                corner,
                size,
                cells,
                most_candidates: 1 + round % 40,
                nearest_first: round % 2 == 0,
            };
            let footprints: Vec<Footprint> = (0..1 + round % 50)
                .map(|_| match (random.uniform() * 6.0) as u32 {
                    0 => Footprint::Nowhere,
                    1 => Footprint::Everywhere,
                    _ => {
                        let (a, b) = (value(&mut random), value(&mut random));
                        let (c, d) = (value(&mut random), value(&mut random));
                        Footprint::Within {
                            low: [a.min(b), c.min(d)],
                            high: [a.max(b), c.max(d)],
                        }
                    }
                })
                .collect();
            let nearest: Vec<f64> = footprints.iter().map(|_| random.uniform()).collect();
            let grid = CellGrid::new(&layout, &footprints, &nearest, |_| true);
            let (count, _) = grid.cell_counts();
            assert!(
                count <= cells + 2 * MOST_CELLS_ALONG as usize + 1,
                "round {round}: {count} cells for {cells}"
            );
            for _ in 0..20 {
                let (u, v) = (value(&mut random), value(&mut random));
                let Some(listed) = grid.candidates_at(u, v) else {
                    continue;
                };
                for (object, footprint) in footprints.iter().enumerate() {
                    let holds = match *footprint {
                        Footprint::Nowhere => false,
                        Footprint::Everywhere => true,
                        Footprint::Within { low, high } => {
                            low[0] <= u && u <= high[0] && low[1] <= v && v <= high[1]
                        }
                    };
                    if holds {
                        assert!(
                            listed.iter().any(|c| c.object == object as u32),
                            "round {round}: footprint {object} missing at ({u}, {v})"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn footprints_too_big_for_the_cells_take_bigger_cells() {
        let layout = Layout {
            corner: [0.0, 0.0],
            size: [100.0, 100.0],
            cells: 10_000,
            most_candidates: 100,
            nearest_first: false,
        };
        let everywhere = vec![Footprint::Everywhere; 100];
        let grid = CellGrid::new(&layout, &everywhere, &[0.0; 100], |_| true);
        // Every footprint in every cell: only one cell keeps within the entries.
        assert_eq!(grid.cell_counts(), (1, 0));
        assert!(!grid.defers);
        assert_eq!(grid.candidates_at(50.0, 50.0).map(<[_]>::len), Some(100));
    }
}

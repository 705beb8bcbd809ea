//! The distributed effects' sample numbers: Owen-scrambled Sobol′ points
//! after Burley, "Practical Hash-based Owen Scrambling" (JCGT 9(4), 2020),
//! each a pure function of (pixel, sample index, dimension, seed), so that
//! a pixel's samples are the same whatever thread, tile, band or Dask
//! worker traces it.
//!
//! Every integrand of the tracer is one- or two-dimensional (the pixel's
//! area, the lens, a point on a light, a microfacet normal, a choice), so
//! the points are "padded": each pair of dimensions takes the first two
//! dimensions of Sobol′ (a (0, 2)-sequence: the first 2^k points, and every
//! aligned run of 2^k, put one point in each elementary interval of area
//! 2^-k), scrambled and shuffled by its own seed. Burley's shuffle (the
//! sample index Owen-scrambled) decorrelates the pairs without breaking
//! that stratification.

/// The first two dimensions of Sobol′ (0: van der Corput; 1: the
/// primitive polynomial x + 1, Joe and Kuo's first line), 32 bits.
const DIRECTIONS: [[u32; 32]; 2] = directions();

const fn directions() -> [[u32; 32]; 2] {
    let mut table = [[0u32; 32]; 2];
    let mut bit = 0;
    while bit < 32 {
        table[0][bit] = 1 << (31 - bit);
        // Degree 1, m_1 = 1: v_k = v_{k-1} ^ (v_{k-1} >> 1).
        table[1][bit] = if bit == 0 {
            1 << 31
        } else {
            table[1][bit - 1] ^ (table[1][bit - 1] >> 1)
        };
        bit += 1;
    }
    table
}

/// Sobol′'s second dimension by bytes: being linear over XOR in the
/// index's bits, its point is the XOR of one entry per byte of the index
/// (entry `b` of table `k` the point of `b << 8k`).
const SECOND_BY_BYTE: [[u32; 256]; 4] = second_by_byte();

const fn second_by_byte() -> [[u32; 256]; 4] {
    let mut table = [[0u32; 256]; 4];
    let mut byte = 0;
    while byte < 4 {
        let mut value = 0;
        while value < 256 {
            let mut point = 0;
            let mut bit = 0;
            while bit < 8 {
                if value & (1 << bit) != 0 {
                    point ^= DIRECTIONS[1][8 * byte + bit];
                }
                bit += 1;
            }
            table[byte][value] = point;
            value += 1;
        }
        byte += 1;
    }
    table
}

/// Sobol′ point `index` in dimension `dimension` (0 or 1), as 32 bits of
/// a fraction: the same bits as [`sobol`], without a step per bit (the
/// first dimension is the index's bits reversed, the second four table
/// entries).
#[inline]
fn sobol_fast(index: u32, dimension: usize) -> u32 {
    if dimension == 0 {
        index.reverse_bits()
    } else {
        let [a, b, c, d] = index.to_le_bytes();
        SECOND_BY_BYTE[0][a as usize]
            ^ SECOND_BY_BYTE[1][b as usize]
            ^ SECOND_BY_BYTE[2][c as usize]
            ^ SECOND_BY_BYTE[3][d as usize]
    }
}

/// Sobol′ point `index` in dimension `dimension` (0 or 1), as 32 bits of
/// a fraction, by its definition (the XOR of the direction numbers of the
/// index's set bits).
#[cfg_attr(not(test), allow(dead_code))]
fn sobol(index: u32, dimension: usize) -> u32 {
    let mut value = 0;
    let mut rest = index;
    let mut bit = 0;
    while rest != 0 {
        if rest & 1 != 0 {
            value ^= DIRECTIONS[dimension][bit];
        }
        rest >>= 1;
        bit += 1;
    }
    value
}

/// A Laine–Karras-style permutation: each output bit depends on the input
/// bits below it only. The constants are Vegard's improved hash (the one
/// pbrt-v4's `FastOwenScrambler` takes), of better quality than the
/// paper's.
#[inline]
fn laine_karras(mut x: u32, seed: u32) -> u32 {
    x ^= x.wrapping_mul(0x3d20_adea);
    x = x.wrapping_add(seed);
    x = x.wrapping_mul((seed >> 16) | 1);
    x ^= x.wrapping_mul(0x0552_6c56);
    x ^= x.wrapping_mul(0x53a2_2864);
    x
}

/// Owen scrambling of a 32-bit fraction: each bit flipped by a hash of the
/// bits above it (the permutation on the reversed bits).
#[inline]
fn owen_scramble(x: u32, seed: u32) -> u32 {
    laine_karras(x.reverse_bits(), seed).reverse_bits()
}

/// A well-mixed 32-bit hash of the pixel, dimension and seed (the
/// finaliser of SplitMix64 over the four packed in 64 bits twice).
#[inline]
fn pattern_seed(pixel: (u32, u32), dimension: u32, seed: u32) -> u32 {
    let mix = |mut z: u64| {
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    };
    let first = mix((u64::from(pixel.0) << 32 | u64::from(pixel.1)) ^ 0x9e37_79b9_7f4a_7c15);
    let second = mix(first ^ (u64::from(dimension) << 32 | u64::from(seed)));
    (second >> 32) as u32
}

/// 32 bits of a fraction as a number in [0, 1) (exact in f64).
#[inline]
fn fraction(bits: u32) -> f64 {
    f64::from(bits) * (1.0 / 4_294_967_296.0)
}

/// The point `index` of the two-dimensional pattern that starts at
/// `dimension` (it takes `dimension` and `dimension + 1`) for `pixel`,
/// both coordinates in [0, 1).
#[inline]
pub fn sample_2d(pixel: (u32, u32), index: u32, dimension: u32, seed: u32) -> [f64; 2] {
    let pattern = pattern_seed(pixel, dimension, seed);
    let shuffled = owen_scramble(index, pattern);
    let x = owen_scramble(sobol_fast(shuffled, 0), hash_combine(pattern, 0));
    let y = owen_scramble(sobol_fast(shuffled, 1), hash_combine(pattern, 1));
    [fraction(x), fraction(y)]
}

/// The point `index` of the one-dimensional pattern `dimension` for
/// `pixel`, in [0, 1).
#[inline]
pub fn sample_1d(pixel: (u32, u32), index: u32, dimension: u32, seed: u32) -> f64 {
    let pattern = pattern_seed(pixel, dimension, seed);
    let shuffled = owen_scramble(index, pattern);
    fraction(owen_scramble(
        sobol_fast(shuffled, 0),
        hash_combine(pattern, 0),
    ))
}

/// Burley's `hash_combine`: one seed per coordinate of a pattern.
#[inline]
fn hash_combine(seed: u32, value: u32) -> u32 {
    seed ^ (value
        .wrapping_add(seed << 6)
        .wrapping_add(seed >> 2)
        .wrapping_add(0x9e37_79b9))
}

/// The render's global seed (the design fixes it at 0).
pub const SEED: u32 = 0;

/// Where each effect's numbers come from: the pixel filter and the lens
/// first, then for each bounce (ray depth) the sized lights' points, one
/// pair each, the lobe's microfacet normal (a pair) and its choice between
/// reflection and refraction (one).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dimensions {
    /// The number of sized (sphere and rectangle) lights.
    pub sized_lights: u32,
}

impl Dimensions {
    /// The pixel filter: x and y within the pixel.
    pub const PIXEL: u32 = 0;
    /// The lens: u and v on its disk.
    pub const LENS: u32 = 2;
    /// The first dimension of bounce 0.
    const BOUNCES: u32 = 4;

    fn stride(self) -> u32 {
        2 * self.sized_lights + 3
    }

    /// Sized light `light` (counted among the sized ones) at `depth`.
    pub fn light(self, depth: u32, light: u32) -> u32 {
        Self::BOUNCES + depth.wrapping_mul(self.stride()) + 2 * light
    }

    /// The microfacet normal at `depth`.
    pub fn lobe(self, depth: u32) -> u32 {
        Self::BOUNCES + depth.wrapping_mul(self.stride()) + 2 * self.sized_lights
    }

    /// The choice between reflection and refraction at `depth`.
    pub fn choice(self, depth: u32) -> u32 {
        self.lobe(depth) + 2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether `points` put exactly one point in every elementary interval
    /// of area 1 / points.len() (a (0, k, 2)-net).
    fn is_net(points: &[[f64; 2]]) -> bool {
        let count = points.len();
        let k = count.trailing_zeros();
        assert!(count.is_power_of_two());
        (0..=k).all(|a| {
            let (columns, rows) = (1usize << a, 1usize << (k - a));
            let mut seen = vec![false; count];
            points.iter().all(|[x, y]| {
                let cell = (x * columns as f64) as usize * rows + (y * rows as f64) as usize;
                !std::mem::replace(&mut seen[cell], true)
            })
        })
    }

    #[test]
    fn the_fast_points_are_the_definition_s() {
        let mut state = 0x2545_f491_u32;
        let indices = (0..1 << 16).chain((0..1 << 16).map(|_| {
            // A xorshift's whole 32-bit indices, as the shuffle makes them.
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        }));
        for index in indices.chain([u32::MAX, 1 << 31]) {
            for dimension in 0..2 {
                assert_eq!(
                    sobol_fast(index, dimension),
                    sobol(index, dimension),
                    "{index}"
                );
            }
        }
    }

    #[test]
    fn sobol_starts_as_published() {
        // Joe and Kuo's points 0..4 in the first two dimensions.
        let first: Vec<[f64; 2]> = (0..4)
            .map(|i| [fraction(sobol(i, 0)), fraction(sobol(i, 1))])
            .collect();
        assert_eq!(first, [[0.0, 0.0], [0.5, 0.5], [0.25, 0.75], [0.75, 0.25]]);
    }

    #[test]
    fn prefixes_and_aligned_runs_are_stratified() {
        for pixel in [(0, 0), (17, 3), (4095, 2047)] {
            for dimension in [0, 2, 7, 1000] {
                let points: Vec<[f64; 2]> = (0..4096)
                    .map(|i| sample_2d(pixel, i, dimension, SEED))
                    .collect();
                for k in 0..=12 {
                    assert!(is_net(&points[..1 << k]), "{pixel:?} {dimension} 2^{k}");
                }
                // Batches of 16 (the adaptive mode's) are nets themselves.
                for batch in points.chunks(16) {
                    assert!(is_net(batch));
                }
                let line: Vec<f64> = (0..256)
                    .map(|i| sample_1d(pixel, i, dimension, SEED))
                    .collect();
                for k in 0..=8 {
                    let mut cells: Vec<usize> = line[..1 << k]
                        .iter()
                        .map(|x| (x * f64::from(1u32 << k)) as usize)
                        .collect();
                    cells.sort_unstable();
                    assert_eq!(cells, (0..1 << k).collect::<Vec<_>>());
                }
            }
        }
    }

    #[test]
    fn a_pure_function_of_its_arguments() {
        let a = sample_2d((5, 9), 37, 4, SEED);
        // Other calls between change nothing.
        for i in 0..100 {
            let _ = sample_2d((i, i), i, i, SEED);
        }
        assert_eq!(sample_2d((5, 9), 37, 4, SEED), a);
        assert_ne!(sample_2d((9, 5), 37, 4, SEED), a);
        assert_ne!(sample_2d((5, 9), 37, 6, SEED), a);
        assert_ne!(sample_2d((5, 9), 37, 4, 1), a);
    }

    #[test]
    fn patterns_are_independent_of_each_other() {
        // Padding: pairs of dimensions, and pixels, are decorrelated.
        let count = 1 << 14;
        let mut sum_xy = 0.0;
        let mut sum_pixels = 0.0;
        for i in 0..count {
            let [a, _] = sample_2d((3, 4), i, 4, SEED);
            let [b, _] = sample_2d((3, 4), i, 6, SEED);
            let [c, _] = sample_2d((4, 4), i, 4, SEED);
            sum_xy += (a - 0.5) * (b - 0.5);
            sum_pixels += (a - 0.5) * (c - 0.5);
        }
        // Independent uniforms: the mean product has sd 1/(12 sqrt n) = 6.5e-4.
        assert!((sum_xy / f64::from(count)).abs() < 4e-3, "{sum_xy}");
        assert!((sum_pixels / f64::from(count)).abs() < 4e-3, "{sum_pixels}");
    }

    #[test]
    fn integrates_smooth_functions_fast() {
        // The mean of x y over 1024 points: within 1e-4 of 1/4 (random points
        // would be about 3e-3 off).
        let mean = (0..1024)
            .map(|i| {
                let [x, y] = sample_2d((1, 2), i, 2, SEED);
                x * y
            })
            .sum::<f64>()
            / 1024.0;
        assert!((mean - 0.25).abs() < 1e-4, "{mean}");
    }

    #[test]
    fn dimensions_do_not_overlap() {
        let dimensions = Dimensions { sized_lights: 2 };
        let mut used = vec![Dimensions::PIXEL, Dimensions::PIXEL + 1, Dimensions::LENS];
        used.push(Dimensions::LENS + 1);
        for depth in 0..4 {
            for light in 0..2 {
                used.extend([
                    dimensions.light(depth, light),
                    dimensions.light(depth, light) + 1,
                ]);
            }
            used.extend([dimensions.lobe(depth), dimensions.lobe(depth) + 1]);
            used.push(dimensions.choice(depth));
        }
        let mut sorted = used.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), used.len());
        assert_eq!(sorted, (0..used.len() as u32).collect::<Vec<_>>());
    }
}

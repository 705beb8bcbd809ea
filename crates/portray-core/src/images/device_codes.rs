//! Scene XYZ to a device's code values (up to 16 bits), pixel by pixel:
//! the fast path of `portray.display.pipeline.xyz_to_device_codes`, which
//! a picture takes on its way to PNG, JPEG, TIFF and LIBIMG files, frame
//! buffers and film recorders. The arithmetic is that of the numpy pipeline, operation for
//! operation (the same sums in the same order, no fused multiply-adds), so
//! the codes are the same bit for bit:
//!
//! 1. the 3 x 3 matrix from scene XYZ to linear device RGB;
//! 2. gamut mapping into [0, 1] (`portray.display.gamut`): chromaticity
//!    first (toward the grey of equal luminance, or clipping negatives),
//!    then luminance (toward white, scaling, or clipping);
//! 3. the transfer curve's inverse and rounding, as a search among the
//!    linear values where each code begins. Python works those thresholds
//!    out from its own curve, so no curve is written twice, and the search
//!    costs less than the power function it replaces.

/// How colours outside the triangle of the primaries are brought in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GamutMethod {
    /// Toward the grey of equal luminance until no component is negative.
    Desaturate,
    /// Negative components become zero.
    Clip,
}

/// How colours brighter than the device's white are brought in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HighlightMethod {
    /// Toward white at constant luminance; white where the luminance is.
    Desaturate,
    /// Divided by the largest component.
    Scale,
    /// Each component at most 1.
    Clip,
}

/// Scene XYZ to a device's codes: the matrix, the gamut mapping and each
/// channel's code search.
pub struct DeviceCodes {
    /// Scene XYZ to linear device RGB, by rows.
    pub device_from_xyz: [[f64; 3]; 3],
    /// The Y row of the device's RGB-to-XYZ matrix.
    pub luminance: [f64; 3],
    pub gamut: GamutMethod,
    pub highlights: HighlightMethod,
    pub channels: [CodeSearch; 3],
}

impl DeviceCodes {
    /// The codes of one colour.
    #[inline]
    pub fn codes(&self, xyz: [f64; 3]) -> [u16; 3] {
        let linear = self.linear(xyz);
        std::array::from_fn(|channel| self.channels[channel].code(linear[channel]))
    }

    /// The codes of every colour of `xyz`, in order.
    pub fn all_codes(&self, xyz: impl Iterator<Item = [f64; 3]>) -> Vec<u16> {
        let mut codes = Vec::with_capacity(xyz.size_hint().0 * 3);
        for color in xyz {
            codes.extend(self.codes(color));
        }
        codes
    }

    /// Linear device RGB in [0, 1] of a scene colour.
    #[inline]
    pub fn linear(&self, xyz: [f64; 3]) -> [f64; 3] {
        let rgb = self
            .device_from_xyz
            .map(|row| row[0] * xyz[0] + row[1] * xyz[1] + row[2] * xyz[2]);
        map_gamut(rgb, self.luminance, self.gamut, self.highlights)
    }
}

/// Buckets of equal width over [0, 1] in a channel's code search: at least
/// this many, and at least one a code.
const FEWEST_BUCKETS: usize = 4096;

/// A channel's code of a linear value: the number of its code thresholds
/// at or below the value.
pub struct CodeSearch {
    /// Ascending: code `k` begins at `thresholds[k - 1]`.
    thresholds: Vec<f64>,
    /// The code at the start of each bucket, and after the last, 1: a
    /// value's code lies between those of its bucket's two ends, mostly a
    /// step or two apart.
    bucket_codes: Vec<u16>,
    buckets: usize,
}

impl CodeSearch {
    /// The search among `thresholds`, or `None` unless they are at most
    /// 65,535 ascending values.
    pub fn new(thresholds: Vec<f64>) -> Option<CodeSearch> {
        let ascending = thresholds.windows(2).all(|pair| pair[0] <= pair[1]);
        if thresholds.len() > usize::from(u16::MAX) || !ascending {
            return None;
        }
        let buckets = (thresholds.len() + 1)
            .next_power_of_two()
            .max(FEWEST_BUCKETS);
        // One walk along buckets and thresholds together.
        let mut code = 0;
        let bucket_codes = (0..=buckets)
            .map(|bucket| {
                let start = bucket as f64 / buckets as f64;
                while code < thresholds.len() && thresholds[code] <= start {
                    code += 1;
                }
                code as u16
            })
            .collect();
        Some(CodeSearch {
            thresholds,
            bucket_codes,
            buckets,
        })
    }

    /// The number of thresholds at or below `value` (0 for NaN).
    #[inline]
    pub fn code(&self, value: f64) -> u16 {
        if value.is_nan() {
            return 0;
        }
        let bucket = ((value * self.buckets as f64) as usize).min(self.buckets - 1);
        let low = usize::from(self.bucket_codes[bucket]);
        let high = usize::from(self.bucket_codes[bucket + 1]);
        let mut code =
            low + self.thresholds[low..high].partition_point(|&threshold| threshold <= value);
        // Exact even where rounding put the value in the bucket beside its
        // own, or the value lies outside [0, 1].
        while code < self.thresholds.len() && self.thresholds[code] <= value {
            code += 1;
        }
        while code > 0 && self.thresholds[code - 1] > value {
            code -= 1;
        }
        code as u16
    }
}

/// `portray.display.gamut.map_gamut` for one colour: NaN and infinities
/// become 0, colours within [0, 1] stay as they are, others are mapped
/// (chromaticity, then luminance) and clipped to [0, 1].
#[inline]
pub fn map_gamut(
    rgb: [f64; 3],
    luminance: [f64; 3],
    gamut: GamutMethod,
    highlights: HighlightMethod,
) -> [f64; 3] {
    let rgb = rgb.map(|value| if value.is_finite() { value } else { 0.0 });
    if rgb.iter().all(|value| (0.0..=1.0).contains(value)) {
        return rgb;
    }
    let rgb = match gamut {
        GamutMethod::Desaturate => desaturate_into_triangle(rgb, luminance),
        GamutMethod::Clip => rgb.map(|value| maximum(value, 0.0)),
    };
    let rgb = match highlights {
        HighlightMethod::Desaturate => desaturate_highlights(rgb, luminance),
        HighlightMethod::Scale => scale_highlights(rgb),
        HighlightMethod::Clip => rgb,
    };
    rgb.map(|value| minimum(maximum(value, 0.0), 1.0))
}

fn dot(rgb: [f64; 3], weights: [f64; 3]) -> f64 {
    rgb[0] * weights[0] + rgb[1] * weights[1] + rgb[2] * weights[2]
}

/// Toward the grey of equal luminance until no component is negative;
/// black where the luminance is not positive.
fn desaturate_into_triangle(rgb: [f64; 3], luminance: [f64; 3]) -> [f64; 3] {
    let grey = dot(rgb, luminance);
    let needed = rgb.map(|value| {
        if value < 0.0 {
            -value / (grey - value)
        } else {
            0.0
        }
    });
    let amount = largest(needed);
    rgb.map(|value| {
        let moved = if grey > 0.0 {
            value + amount * (grey - value)
        } else {
            0.0
        };
        maximum(moved, 0.0)
    })
}

/// Toward the grey of equal luminance until no component is above 1;
/// white where the luminance is 1 or more.
fn desaturate_highlights(rgb: [f64; 3], luminance: [f64; 3]) -> [f64; 3] {
    let grey = dot(rgb, luminance);
    let needed = rgb.map(|value| {
        if value > 1.0 {
            (value - 1.0) / (value - grey)
        } else {
            0.0
        }
    });
    let amount = largest(needed);
    rgb.map(|value| {
        let moved = if grey >= 1.0 {
            1.0
        } else {
            value + amount * (grey - value)
        };
        minimum(moved, 1.0)
    })
}

fn scale_highlights(rgb: [f64; 3]) -> [f64; 3] {
    let top = largest(rgb);
    if top > 1.0 {
        rgb.map(|value| value / maximum(top, 1.0))
    } else {
        rgb
    }
}

// numpy's maximum, minimum and max: NaN wins, so that the result is numpy's
// whatever comes in.
fn maximum(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

fn minimum(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.min(b)
    }
}

fn largest(values: [f64; 3]) -> f64 {
    maximum(maximum(values[0], values[1]), values[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRGB_Y: [f64; 3] = [0.2126, 0.7152, 0.0722];

    fn codes_for(thresholds: &[f64]) -> DeviceCodes {
        DeviceCodes {
            device_from_xyz: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            luminance: SRGB_Y,
            gamut: GamutMethod::Desaturate,
            highlights: HighlightMethod::Desaturate,
            channels: std::array::from_fn(|_| {
                CodeSearch::new(thresholds.to_vec()).expect("ascending")
            }),
        }
    }

    #[test]
    fn a_value_takes_the_code_of_the_thresholds_at_or_below_it() {
        // A linear curve of 2 bits: codes begin at 1/6, 1/2 and 5/6.
        let thresholds = [1.0 / 6.0, 0.5, 5.0 / 6.0];
        let device = codes_for(&thresholds);
        assert_eq!(device.codes([0.0, 1.0 / 6.0, 0.49]), [0, 1, 1]);
        assert_eq!(device.codes([0.5, 0.9, 1.0]), [2, 3, 3]);
    }

    #[test]
    fn the_search_counts_thresholds_however_close_they_lie() {
        // Thresholds far closer than the buckets, equal ones, and ones on
        // bucket borders: every value's code is the plain count.
        let mut random = crate::render::test_random::Random(7);
        let mut thresholds: Vec<f64> = (0..4000)
            .map(|index| match index % 5 {
                0 => (index / 5) as f64 / FEWEST_BUCKETS as f64,
                1 => 1e-7 * index as f64,
                _ => random.uniform().powi(3),
            })
            .collect();
        thresholds.sort_by(f64::total_cmp);
        thresholds[2000] = thresholds[1999];
        let search = CodeSearch::new(thresholds.clone()).expect("ascending");
        let eight_bit = CodeSearch::new(thresholds[..255].to_vec()).expect("ascending");
        assert!(CodeSearch::new(vec![0.5, 0.25]).is_none());
        let values = thresholds
            .iter()
            .flat_map(|&t| {
                // The floats either side (the thresholds are not negative).
                let bits = t.to_bits();
                [
                    t,
                    f64::from_bits(bits.saturating_sub(1)),
                    f64::from_bits(bits + 1),
                ]
            })
            .chain((0..10_000).map(|_| random.uniform()))
            .chain([0.0, 1.0, -1.0, 2.0, f64::INFINITY]);
        for value in values {
            let count = thresholds.iter().filter(|&&t| t <= value).count();
            assert_eq!(usize::from(search.code(value)), count, "at {value:e}");
            let count = thresholds[..255].iter().filter(|&&t| t <= value).count();
            assert_eq!(usize::from(eight_bit.code(value)), count, "at {value:e}");
        }
        assert_eq!(search.code(f64::NAN), 0);
    }

    #[test]
    fn colours_inside_are_kept_and_outside_come_to_the_edge() {
        let inside = [0.2, 0.5, 0.9];
        let mapped = map_gamut(
            inside,
            SRGB_Y,
            GamutMethod::Desaturate,
            HighlightMethod::Desaturate,
        );
        assert_eq!(mapped, inside);
        // Out of the triangle: mixed with grey, luminance kept, one
        // component brought exactly to zero.
        let outside = [-0.1, 0.5, 0.2];
        let mapped = map_gamut(
            outside,
            SRGB_Y,
            GamutMethod::Desaturate,
            HighlightMethod::Desaturate,
        );
        assert!(mapped.iter().all(|value| (0.0..=1.0).contains(value)));
        assert!(mapped[0].abs() < 1e-15);
        assert!((dot(mapped, SRGB_Y) - dot(outside, SRGB_Y)).abs() < 1e-15);
        // Brighter than white: white.
        let bright = map_gamut(
            [3.0, 2.0, 2.5],
            SRGB_Y,
            GamutMethod::Desaturate,
            HighlightMethod::Desaturate,
        );
        assert_eq!(bright, [1.0; 3]);
        let scaled = map_gamut(
            [2.0, 1.0, 0.5],
            SRGB_Y,
            GamutMethod::Clip,
            HighlightMethod::Scale,
        );
        assert_eq!(scaled, [1.0, 0.5, 0.25]);
        let clipped = map_gamut(
            [-1.0, 2.0, f64::NAN],
            SRGB_Y,
            GamutMethod::Clip,
            HighlightMethod::Clip,
        );
        assert_eq!(clipped, [0.0, 1.0, 0.0]);
    }
}

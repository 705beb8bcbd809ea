//! What a render is asked to do, and the one check of it: Python's
//! `portray.RenderSettings` is checked here too (`SettingsRequest`), so that
//! every rule and its message is written once.

use super::{RenderError, Shortcuts};

/// The largest number of spectral bands a render takes.
pub const MAX_BANDS: usize = 512;
/// The deepest ray tree a render takes (the report's limit is 10).
pub const MAX_DEPTH: u32 = 256;
/// The most levels of supersampling refinement: 4^6 sub-pixels a pixel.
pub const MAX_AA_DEPTH: u32 = 6;
/// The most worker threads a render starts.
pub const MAX_THREADS: usize = 1024;
/// The most rays per pixel for the distributed effects (2^20: far beyond
/// a converged reference, well within the sampler's 2^32 points).
pub const MAX_SPP: u32 = 1 << 20;
/// The rays per pixel for the distributed effects unless asked otherwise.
pub const DEFAULT_SPP: u32 = 64;
/// The most time slices a motion-blurred frame is cut into (each is a
/// compilation of the scene and a world of its own).
pub const MAX_TIME_SAMPLES: u32 = 1024;
/// The most shadow samples per sized light at each hit (light-sample
/// splitting).
pub const MAX_LIGHT_SAMPLES: u32 = 256;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AntiAliasing {
    /// Refine a square when a corner's X, Y or Z differs from the corners'
    /// mean by more than this (white has Y = 1).
    pub threshold: f64,
    /// Levels of refinement: 1 is the report's 3 x 3 grid.
    pub depth: u32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub antialiasing: Option<AntiAliasing>,
    pub max_depth: u32,
    pub depth_threshold: f64,
    /// Worker threads; 0 lets rayon choose.
    pub threads: usize,
    pub tile_size: u32,
    /// Only this part of the image (a distributed render's work unit);
    /// `None` for all of it. Every pixel comes out exactly as in the whole.
    pub region: Option<Region>,
    /// The work-saving shortcuts taken; all of them unless a benchmark
    /// turns some off to time them.
    pub shortcuts: Shortcuts,
    /// Rays per pixel for the distributed effects (a lens, sized lights,
    /// glossy surfaces): each pixel's count, or its most with `spp_error`.
    /// No effect on a scene that uses none of them.
    pub spp: u32,
    /// Adaptive sampling: a pixel stops once the standard error of its
    /// luminance, relative to its mean, is below this (at least 16 rays,
    /// checked every 16).
    pub spp_error: Option<f64>,
    /// Motion blur's time slices for a frame whose scene moves while the
    /// shutter is open (`time_slices.rs`); `None`: the samples per pixel,
    /// at most 64 (Python's `RenderSettings.time_slices`). Only the frame's
    /// compilation reads it: the renderer takes the slices it is given.
    pub time_samples: Option<u32>,
    /// Adaptive sampling by colour: a pixel stops once the standard error
    /// of its CIELAB colour (against the scene white, which the display
    /// shows as white) is below this many ΔE*ab, and its luminance's below
    /// `spp_error` when that is given too (at least 16 rays, checked every
    /// 16, at most `spp`).
    pub spp_lab_error: Option<f64>,
    /// Light-sample splitting: the points drawn on each sized light (and
    /// their shadow rays) at every surface a ray path meets, each worth
    /// `1 / light_samples` of the light; 1 (the default) is one a path.
    /// More of them smooth penumbrae at the cost of shadow rays only, so
    /// that a scene whose noise is in its soft shadows needs fewer rays
    /// per pixel.
    pub light_samples: u32,
}

/// A rectangle of pixels: left column, top row, width and height.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl RenderSettings {
    /// The part of the image rendered.
    pub fn region(&self) -> Region {
        self.region.unwrap_or(Region {
            x: 0,
            y: 0,
            width: self.width,
            height: self.height,
        })
    }
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 512,
            height: 512,
            antialiasing: Some(AntiAliasing {
                threshold: 0.04,
                depth: 1,
            }),
            max_depth: 10,
            depth_threshold: 1.0 / 512.0,
            threads: 0,
            tile_size: 32,
            region: None,
            shortcuts: Shortcuts::ALL,
            spp: DEFAULT_SPP,
            spp_error: None,
            time_samples: None,
            spp_lab_error: None,
            light_samples: 1,
        }
    }
}

/// Settings as a caller asks for them, before they are checked: whole
/// numbers signed and wide, so that a negative or oversized one is reported
/// as given. [`SettingsRequest::check`] makes them [`RenderSettings`].
#[derive(Clone, Debug, PartialEq)]
pub struct SettingsRequest {
    pub width: i64,
    pub height: i64,
    /// The number of spectral bands or samples.
    pub bands: usize,
    /// `None`: no supersampling.
    pub aa_threshold: Option<f64>,
    /// Checked even without supersampling, as it is part of the request.
    pub aa_depth: i64,
    pub max_depth: i64,
    pub depth_threshold: f64,
    pub threads: i64,
    pub tile_size: i64,
    /// `(x, y, width, height)`.
    pub region: Option<(i64, i64, i64, i64)>,
    /// Names of shortcuts not to take (`Shortcuts::NAMES`).
    pub without: Vec<String>,
    pub spp: i64,
    pub spp_error: Option<f64>,
    pub time_samples: Option<i64>,
    pub spp_lab_error: Option<f64>,
    pub light_samples: i64,
}

impl SettingsRequest {
    /// The settings asked for, or what is wrong with them (the messages
    /// are those of Python's `SettingsError`).
    pub fn check(&self) -> Result<RenderSettings, RenderError> {
        let invalid = |message: String| Err(RenderError::Invalid(message));
        let whole = |value: i64, most: u64| u32::try_from(value).ok().filter(|&v| v as u64 <= most);
        let (Some(width), Some(height)) = (
            whole(self.width, u32::MAX.into()).filter(|&v| v >= 1),
            whole(self.height, u32::MAX.into()).filter(|&v| v >= 1),
        ) else {
            return invalid(format!(
                "the image size must be at least 1 x 1, not {} x {}",
                self.width, self.height
            ));
        };
        if self.bands > MAX_BANDS {
            return invalid(format!("at most {MAX_BANDS} bands, not {}", self.bands));
        }
        if self.bands == 0 {
            return invalid("a render needs at least one band".into());
        }
        if let Some(threshold) = self.aa_threshold {
            if threshold.is_nan() || threshold < 0.0 {
                return invalid(format!(
                    "the anti-aliasing threshold must be >= 0, not {}",
                    python_float(threshold)
                ));
            }
        }
        let Some(aa_depth) = whole(self.aa_depth, MAX_AA_DEPTH.into()).filter(|&v| v >= 1) else {
            return invalid(format!(
                "the anti-aliasing depth must be 1 to {MAX_AA_DEPTH}, not {}",
                self.aa_depth
            ));
        };
        let Some(max_depth) = whole(self.max_depth, MAX_DEPTH.into()) else {
            return invalid(format!(
                "the depth limit must be 0 to {MAX_DEPTH}, not {}",
                self.max_depth
            ));
        };
        let Some(threads) = whole(self.threads, MAX_THREADS as u64) else {
            return invalid(format!(
                "the thread count must be 0 to {MAX_THREADS}, not {}",
                self.threads
            ));
        };
        let Some(tile_size) = whole(self.tile_size, u32::MAX.into()).filter(|&v| v >= 1) else {
            return invalid(format!(
                "the tile size must be >= 1, not {}",
                self.tile_size
            ));
        };
        let shortcuts = self.shortcuts()?;
        let Some(spp) = whole(self.spp, MAX_SPP.into()).filter(|&v| v >= 1) else {
            return invalid(format!(
                "the samples per pixel must be 1 to {MAX_SPP}, not {}",
                self.spp
            ));
        };
        if let Some(error) = self.spp_error {
            if !(error > 0.0 && error.is_finite()) {
                return invalid(format!(
                    "the adaptive sampling error must be a finite number above 0, not {}",
                    python_float(error)
                ));
            }
        }
        let time_samples = match self.time_samples {
            None => None,
            Some(count) => match whole(count, MAX_TIME_SAMPLES.into()).filter(|&v| v >= 1) {
                Some(count) => Some(count),
                None => {
                    return invalid(format!(
                        "the time samples must be 1 to {MAX_TIME_SAMPLES}, not {count}"
                    ))
                }
            },
        };
        if let Some(error) = self.spp_lab_error {
            if !(error > 0.0 && error.is_finite()) {
                return invalid(format!(
                    "the adaptive colour error must be a finite number above 0, not {}",
                    python_float(error)
                ));
            }
        }
        let Some(light_samples) =
            whole(self.light_samples, MAX_LIGHT_SAMPLES.into()).filter(|&v| v >= 1)
        else {
            return invalid(format!(
                "the light samples per sized light must be 1 to {MAX_LIGHT_SAMPLES}, not {}",
                self.light_samples
            ));
        };
        let region = match self.region {
            None => None,
            Some((x, y, region_width, region_height)) => {
                // Inside the image and not empty: 0 <= x < x + width <= image width.
                let span = |start: i64, length: i64, whole: u32| {
                    start >= 0
                        && length > 0
                        && start
                            .checked_add(length)
                            .is_some_and(|end| end <= whole.into())
                };
                if !(span(x, region_width, width) && span(y, region_height, height)) {
                    return invalid(format!(
                        "the region {region_width}x{region_height} at ({x}, {y}) is not inside \
                         the {width}x{height} image"
                    ));
                }
                // Each fits in u32, being inside the image.
                let [x, y, width, height] =
                    [x, y, region_width, region_height].map(|value| value as u32);
                Some(Region {
                    x,
                    y,
                    width,
                    height,
                })
            }
        };
        Ok(RenderSettings {
            width,
            height,
            antialiasing: self.aa_threshold.map(|threshold| AntiAliasing {
                threshold,
                depth: aa_depth,
            }),
            max_depth,
            depth_threshold: self.depth_threshold,
            threads: threads as usize,
            tile_size,
            region,
            shortcuts,
            spp,
            spp_error: self.spp_error,
            time_samples,
            spp_lab_error: self.spp_lab_error,
            light_samples,
        })
    }

    /// The shortcuts taken: all but those named in `without`.
    fn shortcuts(&self) -> Result<Shortcuts, RenderError> {
        // Named as Python's repr names a string, as the message is Python's
        // `SettingsError` too.
        if let Some(unknown) = self
            .without
            .iter()
            .find(|name| !Shortcuts::NAMES.contains(&name.as_str()))
        {
            return Err(RenderError::Invalid(format!(
                "no shortcut is called {}; the shortcuts are {}",
                python_str(unknown),
                Shortcuts::NAMES.join(", ")
            )));
        }
        Shortcuts::without(&self.without).map_err(RenderError::Invalid)
    }
}

impl RenderSettings {
    /// These settings as a request, for [`SettingsRequest::check`] (settings
    /// built in Rust are checked by the same rules). The shortcuts are not
    /// named again: a [`Shortcuts`] holds only known ones.
    pub fn request(&self, bands: usize) -> SettingsRequest {
        SettingsRequest {
            width: self.width.into(),
            height: self.height.into(),
            bands,
            aa_threshold: self.antialiasing.map(|aa| aa.threshold),
            aa_depth: self.antialiasing.map_or(1, |aa| aa.depth.into()),
            max_depth: self.max_depth.into(),
            depth_threshold: self.depth_threshold,
            threads: i64::try_from(self.threads).unwrap_or(i64::MAX),
            tile_size: self.tile_size.into(),
            region: self
                .region
                .map(|r| (r.x.into(), r.y.into(), r.width.into(), r.height.into())),
            without: Vec::new(),
            spp: self.spp.into(),
            spp_error: self.spp_error,
            time_samples: self.time_samples.map(i64::from),
            spp_lab_error: self.spp_lab_error,
            light_samples: self.light_samples.into(),
        }
    }
}

/// `value` as Python's `repr` writes a float: the shortest digits that read
/// back the same, in positional notation from 1e-4 up to 1e16 (with at
/// least one digit after the point) and in scientific notation outside.
fn python_float(value: f64) -> String {
    if value.is_nan() {
        return "nan".into();
    }
    if value.is_infinite() {
        return if value > 0.0 { "inf" } else { "-inf" }.into();
    }
    let scientific = format!("{value:e}");
    let (mantissa, exponent) = scientific
        .split_once('e')
        .expect("`{:e}` writes an exponent");
    let exponent: i32 = exponent.parse().expect("`{:e}` writes a whole exponent");
    if (-4..16).contains(&exponent) {
        let positional = format!("{value}");
        if positional.contains('.') {
            positional
        } else {
            positional + ".0"
        }
    } else {
        let sign = if exponent < 0 { '-' } else { '+' };
        format!("{mantissa}e{sign}{:02}", exponent.abs())
    }
}

/// `text` as Python's `repr` writes a string of printable characters: in
/// single quotes, or double quotes when it holds a single quote and no
/// double one; other characters escaped as Rust escapes them.
fn python_str(text: &str) -> String {
    let quote = if text.contains('\'') && !text.contains('"') {
        '"'
    } else {
        '\''
    };
    let mut quoted = String::from(quote);
    for character in text.chars() {
        match character {
            '\\' => quoted.push_str("\\\\"),
            c if c == quote => {
                quoted.push('\\');
                quoted.push(c);
            }
            c if c.is_control() => quoted.extend(c.escape_default()),
            c => quoted.push(c),
        }
    }
    quoted.push(quote);
    quoted
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_are_written_as_python_writes_them() {
        for (value, text) in [
            (-1.0, "-1.0"),
            (-0.5, "-0.5"),
            (f64::NAN, "nan"),
            (f64::NEG_INFINITY, "-inf"),
            (-1e-5, "-1e-05"),
            (-0.0001, "-0.0001"),
            (-1e16, "-1e+16"),
            (-1.5e300, "-1.5e+300"),
            (-123456789012345.6, "-123456789012345.6"),
            (-1e15, "-1000000000000000.0"),
        ] {
            assert_eq!(python_float(value), text);
        }
        assert_eq!(python_str("bvh"), "'bvh'");
        assert_eq!(python_str("it's"), "\"it's\"");
    }

    #[test]
    fn settings_built_in_rust_pass_the_same_check() {
        let settings = RenderSettings::default();
        assert_eq!(settings.request(6).check(), Ok(settings));
        let narrow = RenderSettings {
            width: 0,
            ..settings
        };
        assert_eq!(
            narrow.request(6).check().unwrap_err().to_string(),
            "the image size must be at least 1 x 1, not 0 x 512"
        );
    }

    #[test]
    fn a_negative_request_is_reported_as_given() {
        let request = RenderSettings::default().request(6);
        let threads = SettingsRequest {
            threads: -3,
            ..request.clone()
        };
        assert_eq!(
            threads.check().unwrap_err().to_string(),
            "the thread count must be 0 to 1024, not -3"
        );
        let region = SettingsRequest {
            region: Some((-1, 0, 4, 4)),
            ..request.clone()
        };
        assert_eq!(
            region.check().unwrap_err().to_string(),
            "the region 4x4 at (-1, 0) is not inside the 512x512 image"
        );
        let spp = SettingsRequest {
            spp: 0,
            ..request.clone()
        };
        assert_eq!(
            spp.check().unwrap_err().to_string(),
            "the samples per pixel must be 1 to 1048576, not 0"
        );
        for count in [0, -1, 1025] {
            let time = SettingsRequest {
                time_samples: Some(count),
                ..request.clone()
            };
            assert_eq!(
                time.check().unwrap_err().to_string(),
                format!("the time samples must be 1 to 1024, not {count}")
            );
        }
        for count in [0, -2, 257] {
            let splits = SettingsRequest {
                light_samples: count,
                ..request.clone()
            };
            assert_eq!(
                splits.check().unwrap_err().to_string(),
                format!("the light samples per sized light must be 1 to 256, not {count}")
            );
        }
        for error in [0.0, -0.5, f64::NAN, f64::INFINITY] {
            let adaptive = SettingsRequest {
                spp_error: Some(error),
                ..request.clone()
            };
            assert!(adaptive
                .check()
                .unwrap_err()
                .to_string()
                .starts_with("the adaptive sampling error must be a finite number above 0, not "));
            let by_colour = SettingsRequest {
                spp_lab_error: Some(error),
                ..request.clone()
            };
            assert!(by_colour
                .check()
                .unwrap_err()
                .to_string()
                .starts_with("the adaptive colour error must be a finite number above 0, not "));
        }
    }
}

//! Time in the scene language: the time a scene is evaluated at, the
//! keyframe spline, the functions of expressions in `t`, and the
//! `sequence` statement's frames, rate and shutter.
//!
//! A number anywhere in a scene may be `spline(t0: v0, t1: v1, ...)` or
//! `expr(...)`, a function of the time `t` in seconds; a point may be a
//! spline of whole points. The parser evaluates each at the time it is
//! given, so that a scene at one time resolves to the same [`Scene`]
//! (crate::scene::Scene) as a scene written with those numbers: the
//! renderer never sees time.

use std::sync::atomic::{AtomicBool, Ordering};

use lalrpop_util::ParseError;

pub use super::ast::Sequence;
use super::ast::Span;
use super::lexer::{LexError, LexErrorKind, Token};

/// The shutter angle, in degrees, when a `sequence` names none.
pub const DEFAULT_SHUTTER_DEGREES: f64 = 180.0;
/// The most frames a sequence may have.
pub const MAX_FRAMES: f64 = 1_000_000.0;

/// The time a parse evaluates time functions at, and whether it met any.
#[derive(Debug, Default)]
pub struct TimeContext {
    /// Seconds from the start of the sequence (frame 1 is at 0).
    pub seconds: f64,
    used: AtomicBool,
}

impl TimeContext {
    pub fn at(seconds: f64) -> TimeContext {
        TimeContext {
            seconds,
            used: AtomicBool::new(false),
        }
    }

    /// Records that a time function was read; parts of a file parse on
    /// several threads, hence the atomic.
    pub fn note_use(&self) {
        self.used.store(true, Ordering::Relaxed);
    }

    /// Whether any time function was read.
    pub fn used(&self) -> bool {
        self.used.load(Ordering::Relaxed)
    }
}

/// The Catmull–Rom spline through `keys` (times strictly increasing),
/// at `time`.
///
/// Each span between keys is the cubic Hermite curve whose tangent at a
/// key is the slope between its neighbours,
/// `m_i = (v_{i+1} - v_{i-1}) / (t_{i+1} - t_{i-1})`; for keys equally
/// spaced in time that is exactly the uniform Catmull–Rom spline,
/// `m_i = (P_{i+1} - P_{i-1}) / 2` per key interval. At the first and last
/// key the tangent is the slope of the end span (a phantom key mirrored
/// through the end one), and before the first key or after the last the
/// value holds at the end key's. One key is a constant.
pub fn catmull_rom(keys: &[(f64, f64)], time: f64) -> f64 {
    let Some(&(first_time, first_value)) = keys.first() else {
        return 0.0;
    };
    let &(last_time, last_value) = keys.last().unwrap_or(&(first_time, first_value));
    if keys.len() == 1 || time <= first_time {
        return first_value;
    }
    if time >= last_time {
        return last_value;
    }
    // The span [keys[index], keys[index + 1]] holds `time`.
    let index = keys
        .windows(2)
        .position(|pair| time < pair[1].0)
        .unwrap_or(keys.len() - 2);
    let tangent = |at: usize| -> f64 {
        let before = keys[at.saturating_sub(1)];
        let after = keys[(at + 1).min(keys.len() - 1)];
        (after.1 - before.1) / (after.0 - before.0)
    };
    let (start_time, start_value) = keys[index];
    let (end_time, end_value) = keys[index + 1];
    let width = end_time - start_time;
    let s = (time - start_time) / width;
    let s2 = s * s;
    let s3 = s2 * s;
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    h00 * start_value
        + h10 * width * tangent(index)
        + h01 * end_value
        + h11 * width * tangent(index + 1)
}

/// The spline of points through `keys`, coordinate by coordinate.
pub fn catmull_rom_point(keys: &[(f64, [f64; 3])], time: f64) -> [f64; 3] {
    std::array::from_fn(|axis| {
        let coordinate: Vec<(f64, f64)> =
            keys.iter().map(|(at, point)| (*at, point[axis])).collect();
        catmull_rom(&coordinate, time)
    })
}

/// The functions an expression may call, with how many arguments each takes.
pub const FUNCTIONS: [(&str, usize); 9] = [
    ("sin", 1),
    ("cos", 1),
    ("tan", 1),
    ("sqrt", 1),
    ("exp", 1),
    ("log", 1),
    ("abs", 1),
    ("min", 2),
    ("max", 2),
];

/// `name` applied to `arguments`, or `None` for an unknown name or the
/// wrong number of arguments. Angles are in radians; `log` is natural.
pub fn apply(name: &str, arguments: &[f64]) -> Option<f64> {
    let name = name.to_ascii_lowercase();
    let &(_, arity) = FUNCTIONS.iter().find(|(known, _)| *known == name)?;
    if arguments.len() != arity {
        return None;
    }
    let x = arguments[0];
    Some(match name.as_str() {
        "sin" => x.sin(),
        "cos" => x.cos(),
        "tan" => x.tan(),
        "sqrt" => x.sqrt(),
        "exp" => x.exp(),
        "log" => x.ln(),
        "abs" => x.abs(),
        "min" => x.min(arguments[1]),
        _ => x.max(arguments[1]),
    })
}

/// The parser's error for a problem of kind `kind` at `span`.
pub fn user<'source>(
    kind: LexErrorKind,
    span: Span,
) -> ParseError<usize, Token<'source>, LexError> {
    ParseError::User {
        error: LexError { kind, span },
    }
}

/// `value` if finite, else the error located at `span`.
pub fn finite<'source>(
    value: f64,
    span: Span,
) -> Result<(), ParseError<usize, Token<'source>, LexError>> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(user(LexErrorKind::NonFiniteValue, span))
    }
}

/// Whether key times increase strictly; the error is at the first that does not.
pub fn check_order<'source>(
    keys: impl Iterator<Item = (f64, Span)>,
) -> Result<(), ParseError<usize, Token<'source>, LexError>> {
    let mut previous: Option<f64> = None;
    for (at, span) in keys {
        if previous.is_some_and(|before| at <= before) {
            return Err(user(LexErrorKind::KeysOutOfOrder, span));
        }
        previous = Some(at);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The uniform Catmull–Rom polynomial of the fact sheet (§2.1):
    /// P(s) = C3 s³ + C2 s² + C1 s + C0 on [P1, P2].
    fn uniform(p: [f64; 4], s: f64) -> f64 {
        let c3 = -0.5 * p[0] + 1.5 * p[1] - 1.5 * p[2] + 0.5 * p[3];
        let c2 = p[0] - 2.5 * p[1] + 2.0 * p[2] - 0.5 * p[3];
        let c1 = 0.5 * (p[2] - p[0]);
        let c0 = p[1];
        ((c3 * s + c2) * s + c1) * s + c0
    }

    #[test]
    fn equally_spaced_keys_give_the_uniform_catmull_rom_polynomial() {
        let values = [1.0, 4.0, -2.0, 3.0, 0.5];
        let keys: Vec<(f64, f64)> = values
            .iter()
            .enumerate()
            .map(|(index, value)| (0.5 * index as f64, *value))
            .collect();
        for span in 1..3 {
            for step in 0..=10 {
                let s = f64::from(step) / 10.0;
                let expected = uniform(
                    [
                        values[span - 1],
                        values[span],
                        values[span + 1],
                        values[span + 2],
                    ],
                    s,
                );
                let got = catmull_rom(&keys, 0.5 * (span as f64 + s));
                assert!(
                    (got - expected).abs() < 1e-12,
                    "span {span} s {s}: {got} vs {expected}"
                );
            }
        }
    }

    #[test]
    fn the_spline_passes_through_its_keys_and_holds_beyond_them() {
        let keys = [(0.0, 2.0), (1.0, 5.0), (3.0, -1.0), (4.0, 0.0)];
        for (at, value) in keys {
            assert_eq!(catmull_rom(&keys, at), value);
        }
        assert_eq!(catmull_rom(&keys, -10.0), 2.0);
        assert_eq!(catmull_rom(&keys, 10.0), 0.0);
        assert_eq!(catmull_rom(&[(2.0, 7.0)], 0.0), 7.0);
        assert_eq!(catmull_rom(&[(2.0, 7.0)], 9.0), 7.0);
    }

    /// The end spans start with the slope of the span itself: a straight
    /// line of keys is reproduced exactly, ends included.
    #[test]
    fn keys_on_a_line_give_the_line() {
        let keys = [(0.0, 1.0), (1.0, 3.0), (2.5, 6.0), (3.0, 7.0)];
        for step in 0..=30 {
            let at = f64::from(step) / 10.0;
            assert!(
                (catmull_rom(&keys, at) - (1.0 + 2.0 * at)).abs() < 1e-12,
                "{at}"
            );
        }
    }

    /// The end tangent is the end span's slope: from the first key, the
    /// derivative (by a difference) is (v1 - v0) / (t1 - t0).
    #[test]
    fn the_end_tangent_is_the_end_spans_slope() {
        let keys = [(0.0, 0.0), (1.0, 2.0), (2.0, 0.0)];
        let h = 1e-6;
        let slope = (catmull_rom(&keys, h) - catmull_rom(&keys, 0.0)) / h;
        assert!((slope - 2.0).abs() < 1e-4, "{slope}");
        let middle = (catmull_rom(&keys, 1.0 + h) - catmull_rom(&keys, 1.0 - h)) / (2.0 * h);
        assert!(middle.abs() < 1e-6, "{middle}");
    }

    #[test]
    fn points_interpolate_coordinate_by_coordinate() {
        let keys = [
            (0.0, [0.0, 10.0, 5.0]),
            (1.0, [2.0, 10.0, 1.0]),
            (2.0, [4.0, 10.0, 0.0]),
        ];
        let point = catmull_rom_point(&keys, 0.5);
        assert_eq!(point[1], 10.0);
        assert_eq!(
            point[0],
            catmull_rom(&[(0.0, 0.0), (1.0, 2.0), (2.0, 4.0)], 0.5)
        );
    }

    #[test]
    fn functions_apply_by_name_and_arity() {
        assert_eq!(apply("sin", &[0.0]), Some(0.0));
        assert_eq!(apply("COS", &[0.0]), Some(1.0));
        assert_eq!(apply("max", &[1.0, 3.0]), Some(3.0));
        assert_eq!(apply("min", &[1.0]), None);
        assert_eq!(apply("sinh", &[1.0]), None);
        assert_eq!(apply("log", &[std::f64::consts::E]), Some(1.0));
    }

    #[test]
    fn frames_open_at_multiples_of_the_frame_period() {
        let sequence = Sequence {
            frames: 48,
            rate: 24.0,
            shutter_degrees: 180.0,
        };
        assert_eq!(sequence.frame_time(1), 0.0);
        assert_eq!(sequence.frame_time(25), 1.0);
        assert_eq!(sequence.exposure(), 1.0 / 48.0);
    }
}

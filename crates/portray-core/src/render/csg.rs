//! Spans of a ray inside a solid and their combination by Roth's method
//! (report 6.1): a merge of two t-ordered span lists that keeps track of
//! being inside each operand.

use smallvec::SmallVec;

use crate::scene::CsgOperator;

/// Which surface of a primitive a crossing is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Face {
    /// The quadric (sphere, cylinder side, cone side).
    Quadric,
    /// The cylinder or cone cap at local x = 0 or x = 1.
    CapLow,
    CapHigh,
    BlockLowX,
    BlockHighX,
    BlockLowY,
    BlockHighY,
    BlockLowZ,
    BlockHighZ,
    /// No surface: the end of the queried range.
    Open,
}

/// A point where the ray passes a surface of the solid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    pub t: f64,
    pub primitive: u32,
    pub face: Face,
    /// The outward normal of the solid is the primitive's inward one
    /// (a surface of the subtracted operand of a difference).
    pub flipped: bool,
}

impl Crossing {
    pub fn open(t: f64) -> Self {
        Crossing {
            t,
            primitive: u32::MAX,
            face: Face::Open,
            flipped: false,
        }
    }

    pub fn is_surface(&self) -> bool {
        self.face != Face::Open
    }
}

/// One stretch of the ray inside a solid, `enter.t < exit.t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    pub enter: Crossing,
    pub exit: Crossing,
}

pub type Spans = SmallVec<[Span; 3]>;

/// Keeps the parts of `spans` within `[t_min, t_max]`; cut ends become open.
pub fn clip(spans: &mut Spans, t_min: f64, t_max: f64) {
    spans.retain(|span| span.exit.t > t_min && span.enter.t < t_max);
    for span in spans.iter_mut() {
        *span = clip_inside(*span, t_min, t_max);
    }
}

/// The part of one span within `[t_min, t_max]`, if any, as [`clip`] has it.
#[inline]
pub fn clip_one(span: Span, t_min: f64, t_max: f64) -> Option<Span> {
    (span.exit.t > t_min && span.enter.t < t_max).then(|| clip_inside(span, t_min, t_max))
}

/// A span that overlaps `[t_min, t_max]` with its ends cut there made open.
#[inline]
fn clip_inside(mut span: Span, t_min: f64, t_max: f64) -> Span {
    if span.enter.t <= t_min {
        span.enter = Crossing::open(t_min);
    }
    if span.exit.t >= t_max {
        span.exit = Crossing::open(t_max);
    }
    span
}

/// Combines the spans of two operands. Boundaries at exactly the same t
/// are taken together, so that faces the operands share leave no seam.
pub fn combine(operator: CsgOperator, left: &Spans, right: &Spans) -> Spans {
    let inside = |in_left: bool, in_right: bool| match operator {
        CsgOperator::Union => in_left || in_right,
        CsgOperator::Intersection => in_left && in_right,
        CsgOperator::Difference => in_left && !in_right,
    };
    let boundary = |spans: &Spans, index: usize| {
        let span = &spans[index / 2];
        if index % 2 == 0 {
            span.enter
        } else {
            span.exit
        }
    };
    let flip_right = operator == CsgOperator::Difference;
    let (left_count, right_count) = (left.len() * 2, right.len() * 2);
    let (mut left_index, mut right_index) = (0, 0);
    let (mut in_left, mut in_right, mut in_result) = (false, false, false);
    let mut entered: Option<Crossing> = None;
    let mut result = Spans::new();
    while left_index < left_count || right_index < right_count {
        let t_left = if left_index < left_count {
            boundary(left, left_index).t
        } else {
            f64::INFINITY
        };
        let t_right = if right_index < right_count {
            boundary(right, right_index).t
        } else {
            f64::INFINITY
        };
        let t = t_left.min(t_right);
        // Every boundary at this t changes the state before the result is read.
        let mut crossing_here: Option<Crossing> = None;
        while left_index < left_count && boundary(left, left_index).t == t {
            in_left = !in_left;
            let crossing = boundary(left, left_index);
            crossing_here = Some(prefer_surface(crossing_here, crossing));
            left_index += 1;
        }
        while right_index < right_count && boundary(right, right_index).t == t {
            in_right = !in_right;
            let mut crossing = boundary(right, right_index);
            if flip_right {
                crossing.flipped = !crossing.flipped;
            }
            crossing_here = Some(prefer_surface(crossing_here, crossing));
            right_index += 1;
        }
        let now_inside = inside(in_left, in_right);
        if now_inside != in_result {
            let crossing = crossing_here.unwrap_or_else(|| Crossing::open(t));
            if now_inside {
                entered = Some(crossing);
            } else if let Some(enter) = entered.take() {
                result.push(Span {
                    enter,
                    exit: crossing,
                });
            }
            in_result = now_inside;
        }
    }
    result
}

fn prefer_surface(current: Option<Crossing>, candidate: Crossing) -> Crossing {
    match current {
        Some(existing) if existing.is_surface() || !candidate.is_surface() => existing,
        _ => candidate,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spans(intervals: &[(f64, f64)], primitive: u32) -> Spans {
        intervals
            .iter()
            .map(|&(a, b)| Span {
                enter: Crossing {
                    t: a,
                    primitive,
                    face: Face::Quadric,
                    flipped: false,
                },
                exit: Crossing {
                    t: b,
                    primitive,
                    face: Face::Quadric,
                    flipped: false,
                },
            })
            .collect()
    }

    fn ts(spans: &Spans) -> Vec<(f64, f64)> {
        spans
            .iter()
            .map(|span| (span.enter.t, span.exit.t))
            .collect()
    }

    #[test]
    fn truth_tables_of_the_operators() {
        let a = spans(&[(1.0, 4.0), (6.0, 8.0)], 0);
        let b = spans(&[(3.0, 7.0)], 1);
        assert_eq!(ts(&combine(CsgOperator::Union, &a, &b)), vec![(1.0, 8.0)]);
        assert_eq!(
            ts(&combine(CsgOperator::Intersection, &a, &b)),
            vec![(3.0, 4.0), (6.0, 7.0)]
        );
        assert_eq!(
            ts(&combine(CsgOperator::Difference, &a, &b)),
            vec![(1.0, 3.0), (7.0, 8.0)]
        );
        assert_eq!(
            ts(&combine(CsgOperator::Difference, &b, &a)),
            vec![(4.0, 6.0)]
        );
    }

    #[test]
    fn difference_flips_the_subtracted_surfaces() {
        let a = spans(&[(1.0, 4.0)], 0);
        let b = spans(&[(2.0, 3.0)], 1);
        let result = combine(CsgOperator::Difference, &a, &b);
        assert_eq!(ts(&result), vec![(1.0, 2.0), (3.0, 4.0)]);
        assert!(
            !result[0].enter.flipped && result[0].exit.flipped && result[0].exit.primitive == 1
        );
        assert!(result[1].enter.flipped && !result[1].exit.flipped);
    }

    #[test]
    fn shared_faces_leave_no_seam() {
        let a = spans(&[(0.0, 1.0)], 0);
        let b = spans(&[(1.0, 2.0)], 1);
        assert_eq!(ts(&combine(CsgOperator::Union, &a, &b)), vec![(0.0, 2.0)]);
        let same = spans(&[(0.0, 1.0)], 1);
        assert!(combine(CsgOperator::Difference, &a, &same).is_empty());
        assert_eq!(
            ts(&combine(CsgOperator::Intersection, &a, &same)),
            vec![(0.0, 1.0)]
        );
    }

    #[test]
    fn clipping_opens_the_cut_ends() {
        let mut cut = spans(&[(-1.0, 2.0), (3.0, 5.0), (6.0, 9.0)], 0);
        clip(&mut cut, 0.0, 7.0);
        assert_eq!(ts(&cut), vec![(0.0, 2.0), (3.0, 5.0), (6.0, 7.0)]);
        assert!(!cut[0].enter.is_surface() && cut[0].exit.is_surface());
        assert!(!cut[2].exit.is_surface());
    }
}

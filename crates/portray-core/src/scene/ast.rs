//! The syntax tree of one scene file, straight from the parser. Every node
//! keeps its byte span so later checks can point at the offending text.

use super::color::{HueName, SaturationName, ValueName};
use super::model::CsgOperator;

/// Byte offsets `[start, end)` in one source file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Number {
    pub value: f64,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointSyntax {
    pub coordinates: [Number; 3],
    pub span: Span,
}

impl PointSyntax {
    pub fn values(&self) -> [f64; 3] {
        self.coordinates.map(|number| number.value)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ColorSyntax {
    Hsv {
        components: [Number; 3],
        span: Span,
    },
    Named {
        value: Option<(ValueName, Span)>,
        saturation: Option<(SaturationName, Span)>,
        hue: (HueName, Span),
        span: Span,
    },
}

impl ColorSyntax {
    pub fn span(&self) -> Span {
        match self {
            ColorSyntax::Hsv { span, .. } | ColorSyntax::Named { span, .. } => *span,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKindSyntax {
    Point,
    Beam,
    Spot {
        concentration: Number,
        angle: Number,
    },
    /// `name(radius)`: the parser takes any class name there, and `name`
    /// is where it stands, for the resolver to refuse all but `sphere`.
    Sphere {
        name: Span,
        radius: Number,
    },
    Rectangle {
        width: Number,
        height: Number,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct LightSyntax {
    pub fill: bool,
    pub kind: LightKindSyntax,
    pub kind_span: Span,
    pub intensity: Number,
    pub color: ColorSyntax,
    pub position: PointSyntax,
    pub toward: Option<PointSyntax>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransSyntax {
    pub half_distance: Number,
    pub refractive_index: Number,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Attribute {
    Shininess {
        word: &'static str,
        span: Span,
    },
    Smoothness {
        word: &'static str,
        span: Span,
    },
    Pure {
        span: Span,
    },
    Glossy {
        span: Span,
    },
    ColorTrans {
        /// Boxed: rare, and unboxed it made `Attribute` the largest of the
        /// parser's symbols, which every step of the parse moves.
        trans: Option<Box<TransSyntax>>,
        color: ColorSyntax,
        span: Span,
    },
}

impl Attribute {
    pub fn span(&self) -> Span {
        match self {
            Attribute::Shininess { span, .. }
            | Attribute::Smoothness { span, .. }
            | Attribute::Pure { span }
            | Attribute::Glossy { span }
            | Attribute::ColorTrans { span, .. } => *span,
        }
    }

    /// The attribute kind, as the message about a repeated kind names it.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Attribute::Shininess { .. } => "shininess",
            Attribute::Smoothness { .. } => "smoothness",
            Attribute::Pure { .. } => "pure",
            Attribute::Glossy { .. } => "glossy",
            Attribute::ColorTrans { .. } => "colour and transparency",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Name {
    pub text: String,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    pub attributes: Vec<Attribute>,
    pub class: Name,
    pub at: PointSyntax,
    pub scale: Option<PointSyntax>,
    pub rotate: Option<PointSyntax>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Solid {
    Instance(Box<Instance>),
    Binary {
        operator: CsgOperator,
        left: Box<Solid>,
        right: Box<Solid>,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub enum Statement {
    Include {
        path: String,
        span: Span,
    },
    Background {
        color: ColorSyntax,
        span: Span,
    },
    Target {
        point: PointSyntax,
        span: Span,
    },
    Camera {
        point: PointSyntax,
        span: Span,
    },
    FocalLength {
        value: Number,
        span: Span,
    },
    Aperture {
        value: Number,
        span: Span,
    },
    Focus {
        point: PointSyntax,
        span: Span,
    },
    Ambient {
        intensity: Number,
        color: ColorSyntax,
        span: Span,
    },
    Light(Box<LightSyntax>),
    Fog {
        distance: Number,
        span: Span,
    },
    Object {
        solid: Solid,
        span: Span,
    },
    Class {
        name: Name,
        solid: Solid,
        span: Span,
    },
    /// `sequence frames F rate R [shutter S]`.
    Sequence {
        sequence: Sequence,
        span: Span,
    },
}

/// The `sequence` statement: how many frames, how many a second, and the
/// shutter angle in degrees (the exposure of a frame is
/// `shutter / 360 / rate` seconds, from the frame's time on).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sequence {
    pub frames: u32,
    pub rate: f64,
    pub shutter_degrees: f64,
}

impl Sequence {
    /// The time, in seconds, at which frame `frame` (from 1) opens.
    pub fn frame_time(&self, frame: u32) -> f64 {
        f64::from(frame.saturating_sub(1)) / self.rate
    }

    /// How long each frame's shutter is open, in seconds.
    pub fn exposure(&self) -> f64 {
        self.shutter_degrees / 360.0 / self.rate
    }
}

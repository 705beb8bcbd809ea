//! The checks of a `.csd` record, on values already decoded: the text
//! reader (`read.rs`) and the binary reader (`binary.rs`) decode their own
//! form, then both build the scene through these, so that each form is
//! held to the same ranges, limits, inverses and boxes (docs/csd-format.md,
//! "What the reader checks").

use std::fmt;
use std::path::{Path, PathBuf};

use crate::geometry::{Affine3, Bounds3, Vector3};
use crate::scene::limits::{
    placement_problem, representable, representable_box, representable_intensity,
    representable_lens, separated, short, INTENSITY_LIMIT, MAGNITUDE_LIMIT, SMALLEST_SEPARATION,
};
use crate::scene::model::{
    Ambient, Camera, Color, CsgNode, CsgOperator, Fog, Lens, Light, LightKind, Material, Primitive,
    Shape, Transparency,
};

/// Where in a `.csd` a problem is: a line of the text form, or a record
/// of the binary form (the table it is in and its index there, from 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Place {
    Line(usize),
    Record { table: &'static str, index: usize },
}

/// A malformed `.csd`: where and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CsdError {
    pub file: String,
    /// The line of a text `.csd`; 0 for a binary one, whose `record` says
    /// where instead.
    pub line: usize,
    /// The record of a binary `.csd` (its table and index), or `None`.
    pub record: Option<(&'static str, usize)>,
    pub message: String,
}

impl fmt::Display for CsdError {
    fn fmt(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.record {
            Some((table, index)) => write!(
                formatter,
                "{}: {table} {index}: {}",
                self.file, self.message
            ),
            None if self.line == 0 => write!(formatter, "{}: {}", self.file, self.message),
            None => write!(formatter, "{}:{}: {}", self.file, self.line, self.message),
        }
    }
}

impl std::error::Error for CsdError {}

/// The checks of one record, which errors name by its place.
#[derive(Clone, Copy)]
pub struct Checker<'a> {
    pub display: &'a str,
    pub place: Place,
}

impl Checker<'_> {
    pub fn error(&self, message: impl Into<String>) -> CsdError {
        let (line, record) = match self.place {
            Place::Line(line) => (line, None),
            Place::Record { table, index } => (0, Some((table, index))),
        };
        CsdError {
            file: self.display.to_string(),
            line,
            record,
            message: message.into(),
        }
    }

    /// A source or include path as written, made absolute from `directory`
    /// when relative.
    pub fn path(&self, written: &str, directory: Option<&Path>) -> Result<PathBuf, CsdError> {
        if written.is_empty() {
            return Err(self.error("expected a path after the line type"));
        }
        let path = PathBuf::from(written);
        Ok(match directory {
            Some(directory) if path.is_relative() => {
                crate::paths::lexically_normal(&directory.join(path))
            }
            _ => path,
        })
    }

    /// Refuses any value that is not finite.
    pub fn finite(&self, values: &[f64]) -> Result<(), CsdError> {
        if let Some(bad) = values.iter().find(|value| !value.is_finite()) {
            return Err(self.error(format!("found {bad}, expected a finite number")));
        }
        Ok(())
    }

    /// Refuses a number beyond what the tracer can represent.
    pub fn bounded(&self, values: &[f64]) -> Result<(), CsdError> {
        match values.iter().find(|value| !representable(**value)) {
            Some(bad) => Err(self.error(format!(
                "found {}, beyond the {MAGNITUDE_LIMIT:e} that the tracer can represent (its squares and products must fit in 64-bit floats); expected a number from -{MAGNITUDE_LIMIT:e} to {MAGNITUDE_LIMIT:e}",
                short(*bad)
            ))),
            None => Ok(()),
        }
    }

    /// `value` as the intensity of light of `color`, if its image values
    /// fit in float32.
    pub fn intensity(&self, value: f64, color: &Color, what: &str) -> Result<f64, CsdError> {
        let value = self.non_negative(value, what)?;
        // Colours of hand-edited files may exceed 1: the brighter governs.
        let brightest = value * color.red.max(color.green).max(color.blue).max(1.0);
        if representable_intensity(brightest) {
            Ok(value)
        } else {
            Err(self.error(format!(
                "the {what} {} times the colour's largest component (or 1) is {}, beyond the {INTENSITY_LIMIT:e} that the image's 32-bit floats hold; expected at most {INTENSITY_LIMIT:e}",
                short(value),
                short(brightest)
            )))
        }
    }

    pub fn positive(&self, value: f64, what: &str) -> Result<f64, CsdError> {
        if value > 0.0 {
            Ok(value)
        } else {
            Err(self.error(format!(
                "found {value} for the {what}, expected a number greater than 0"
            )))
        }
    }

    pub fn non_negative(&self, value: f64, what: &str) -> Result<f64, CsdError> {
        if value >= 0.0 {
            Ok(value)
        } else {
            Err(self.error(format!(
                "found {value} for the {what}, expected a number of at least 0"
            )))
        }
    }

    pub fn color(&self, values: &[f64]) -> Result<Color, CsdError> {
        for value in values {
            self.non_negative(*value, "colour component")?;
        }
        self.bounded(values)?;
        Ok(Color {
            red: values[0],
            green: values[1],
            blue: values[2],
        })
    }

    /// `C`: camera x y z, target x y z, focal length.
    pub fn camera(&self, values: &[f64; 7]) -> Result<Camera, CsdError> {
        self.finite(values)?;
        self.bounded(values)?;
        let position = Vector3::new(values[0], values[1], values[2]);
        let target = Vector3::new(values[3], values[4], values[5]);
        if position == target {
            return Err(self.error("the camera and the target are the same point"));
        }
        if !separated(position, target) {
            return Err(self.error(format!("the camera and the target differ by less than {SMALLEST_SEPARATION:e} on every axis, too little to give a direction")));
        }
        let focal_length = self.positive(values[6], "focal length")?;
        Ok(Camera {
            position,
            target,
            focal_length,
            lens: None,
        })
    }

    /// `K`: the thin lens of `camera`, f-number and focus x y z.
    pub fn lens(&self, camera: &Camera, values: &[f64; 4]) -> Result<Lens, CsdError> {
        self.finite(values)?;
        self.bounded(values)?;
        let f_number = self.positive(values[0], "f-number")?;
        if !representable_lens(camera.focal_length, f_number) {
            return Err(self.error(format!(
                "the f-number {} with the focal length {} gives a lens of radius {} (focal length / (2 N)), beyond the {MAGNITUDE_LIMIT:e} that the tracer can represent; expected an f-number of at least {}",
                short(f_number),
                short(camera.focal_length),
                short(camera.focal_length / (2.0 * f_number)),
                short(camera.focal_length / (2.0 * MAGNITUDE_LIMIT))
            )));
        }
        let focus = Vector3::new(values[1], values[2], values[3]);
        // The plane of focus is parallel to the image plane, at the
        // focus point's distance along the view axis.
        let axis = camera.target - camera.position;
        if (focus - camera.position).dot(axis) <= 0.0 {
            return Err(self.error("the focus point must lie in front of the camera"));
        }
        Ok(Lens { f_number, focus })
    }

    /// `A`: intensity, red green blue.
    pub fn ambient(&self, values: &[f64; 4]) -> Result<Ambient, CsdError> {
        self.finite(values)?;
        let color = self.color(&values[1..4])?;
        let intensity = self.intensity(values[0], &color, "ambient intensity")?;
        Ok(Ambient { intensity, color })
    }

    /// `B`: red green blue.
    pub fn background(&self, values: &[f64; 3]) -> Result<Color, CsdError> {
        self.finite(values)?;
        self.color(values)
    }

    /// `F`: the fog distance.
    pub fn fog(&self, distance: f64) -> Result<Fog, CsdError> {
        self.finite(&[distance])?;
        Ok(Fog {
            distance: self.positive(distance, "fog distance")?,
        })
    }

    /// `L`: a light of `kind` whose numbers after the fill flag are
    /// `values` (as many as `kind.numbers()`).
    pub fn light(&self, kind: LightWord, fill: bool, values: &[f64]) -> Result<Light, CsdError> {
        debug_assert_eq!(values.len(), kind.numbers());
        self.finite(values)?;
        // Colour, position and toward point: the intensity has its own
        // limit, a spot's concentration and angle need none, and sizes
        // have theirs.
        let placed = if kind == LightWord::Sphere { 7 } else { 10 };
        self.bounded(&values[1..values.len().min(placed)])?;
        let position = Vector3::new(values[4], values[5], values[6]);
        let toward = || {
            let toward = Vector3::new(values[7], values[8], values[9]);
            if toward == position {
                Err(self.error("the light points toward its own position"))
            } else if !separated(toward, position) {
                Err(self.error(format!("the light points toward a point less than {SMALLEST_SEPARATION:e} from its position on every axis, too near to give a direction")))
            } else {
                Ok(toward)
            }
        };
        let kind = match kind {
            LightWord::Point => LightKind::Point,
            LightWord::Beam => LightKind::Beam { toward: toward()? },
            LightWord::Sphere => LightKind::Sphere {
                radius: self.size(values[7], "sphere light's radius")?,
            },
            LightWord::Rectangle => LightKind::Rectangle {
                toward: toward()?,
                width: self.size(values[10], "rectangle light's width")?,
                height: self.size(values[11], "rectangle light's height")?,
            },
            LightWord::Spot => {
                let angle = values[11];
                if !(1.0..=89.0).contains(&angle) {
                    return Err(self.error(format!(
                        "found the spot angle {angle}, expected 1 to 89 degrees"
                    )));
                }
                LightKind::Spot {
                    toward: toward()?,
                    concentration: self.non_negative(values[10], "spot concentration")?,
                    angle_degrees: angle,
                }
            }
        };
        let color = self.color(&values[1..4])?;
        Ok(Light {
            kind,
            fill,
            intensity: self.intensity(values[0], &color, "light intensity")?,
            color,
            position,
        })
    }

    /// A length the tracer can represent: from the smallest separation to
    /// the magnitude limit.
    fn size(&self, value: f64, what: &str) -> Result<f64, CsdError> {
        let value = self.positive(value, what)?;
        self.bounded(&[value])?;
        if value < SMALLEST_SEPARATION {
            return Err(self.error(format!(
                "found {} for the {what}, below the {SMALLEST_SEPARATION:e} that the tracer can represent; expected a number from {SMALLEST_SEPARATION:e} to {MAGNITUDE_LIMIT:e}",
                short(value)
            )));
        }
        Ok(value)
    }

    /// `M`: `head` is KS KD m, `tail` the colour and, for a transparent
    /// material, the half-distance and refractive index.
    pub fn material(
        &self,
        transparent: bool,
        head: &[f64; 3],
        pure: bool,
        tail: &[f64],
        glossy: bool,
    ) -> Result<Material, CsdError> {
        debug_assert_eq!(tail.len(), if transparent { 5 } else { 3 });
        self.finite(head)?;
        self.bounded(head)?;
        self.finite(tail)?;
        // The colour and any refractive index (a half-distance needs no limit).
        self.bounded(&tail[..3])?;
        self.bounded(tail.get(4..).unwrap_or_default())?;
        let transparency = if transparent {
            if tail[4] < 1.0 {
                return Err(self.error(format!(
                    "found the refractive index {}, expected at least 1",
                    tail[4]
                )));
            }
            Some(Transparency {
                half_distance: self.positive(tail[3], "half-distance")?,
                refractive_index: tail[4],
            })
        } else {
            None
        };
        Ok(Material {
            specular: self.non_negative(head[0], "specular fraction")?,
            diffuse: self.non_negative(head[1], "diffuse fraction")?,
            roughness: self.positive(head[2], "roughness")?,
            pure,
            color: self.color(&tail[0..3])?,
            transparency,
            glossy,
        })
    }

    /// That a primitive's material number refers back to an `M` record.
    pub fn material_index(&self, material: usize, material_count: usize) -> Result<(), CsdError> {
        if material >= material_count {
            return Err(self.error(format!(
                "the primitive uses material {material}, but only {material_count} M line(s) come before it"
            )));
        }
        Ok(())
    }

    /// `P`: the two matrices (`values`, 24 numbers) and the box of a
    /// primitive of `shape` and `material`.
    pub fn primitive(
        &self,
        shape: Shape,
        material: usize,
        material_count: usize,
        values: &[f64; 24],
        bounds: &[f64; 6],
    ) -> Result<Primitive, CsdError> {
        self.material_index(material, material_count)?;
        self.finite(values)?;
        let mut forward = [0.0; 12];
        forward.copy_from_slice(&values[..12]);
        let mut backward = [0.0; 12];
        backward.copy_from_slice(&values[12..]);
        let world_from_object = Affine3::from_row_major(forward);
        let object_from_world = Affine3::from_row_major(backward);
        let bounds = self.bounds(bounds)?;
        let computed = shape.bounds(&world_from_object);
        if let Some(problem) =
            placement_problem(&world_from_object, Some(&object_from_world), &computed)
        {
            return Err(self.error(format!("the primitive's matrices: the placement {problem}")));
        }
        self.check_inverse(&world_from_object, &object_from_world)?;
        self.check_bounds(&bounds, &computed)?;
        Ok(Primitive {
            shape,
            material,
            world_from_object,
            object_from_world,
            bounds,
        })
    }

    /// The box of six numbers (`inf` allowed in an empty one).
    pub fn bounds(&self, values: &[f64; 6]) -> Result<Bounds3, CsdError> {
        let bounds = Bounds3::from_array(*values);
        if bounds.is_empty() {
            return Ok(Bounds3::EMPTY);
        }
        if values.iter().any(|value| !value.is_finite()) {
            return Err(self.error("a non-empty box must have finite bounds"));
        }
        if !representable_box(&bounds) {
            return Err(self.error(format!(
                "the box reaches {} from the origin, beyond the {MAGNITUDE_LIMIT:e} that the tracer can represent; expected every bound from -{MAGNITUDE_LIMIT:e} to {MAGNITUDE_LIMIT:e} (a box may be enlarged by hand up to that)",
                short(bounds.magnitude())
            )));
        }
        Ok(bounds)
    }

    /// The node of `operator` over `left` and `right` (each with its
    /// depth) with the box `bounds`, and its depth.
    pub fn branch(
        &self,
        operator: CsgOperator,
        bounds: &[f64; 6],
        (left, left_depth): (CsgNode, usize),
        (right, right_depth): (CsgNode, usize),
    ) -> Result<(CsgNode, usize), CsdError> {
        let bounds = self.bounds(bounds)?;
        let computed = operator.combine_bounds(&left.bounds(), &right.bounds());
        self.check_bounds(&bounds, &computed)?;
        let depth = 1 + left_depth.max(right_depth);
        if depth > crate::scene::resolve::MAX_CSG_DEPTH {
            return Err(self.error(format!(
                "this operator makes a CSG tree {depth} levels deep; expected at most {}, as the compiler allows",
                crate::scene::resolve::MAX_CSG_DEPTH
            )));
        }
        Ok((
            CsgNode::Branch {
                operator,
                left: Box::new(left),
                right: Box::new(right),
                bounds,
            },
            depth,
        ))
    }

    /// `O`: the object whose root is `root`, if `bounds` is its box.
    pub fn object(&self, bounds: &[f64; 6], root: &CsgNode) -> Result<(), CsdError> {
        let bounds = self.bounds(bounds)?;
        if bounds != root.bounds() {
            return Err(self.error("the object's box differs from the box of its root node"));
        }
        Ok(())
    }

    pub fn check_bounds(&self, stored: &Bounds3, computed: &Bounds3) -> Result<(), CsdError> {
        let tolerance = 1e-9 * (1.0 + computed.magnitude());
        if stored.contains(computed, tolerance) {
            Ok(())
        } else {
            Err(self.error(format!(
                "the box {:?} does not contain its geometry {:?}; expected a box at least that large",
                stored.to_array(),
                computed.to_array()
            )))
        }
    }

    fn check_inverse(&self, forward: &Affine3, backward: &Affine3) -> Result<(), CsdError> {
        let product = forward.then_after(backward);
        let scale = 1.0 + forward.offset().length();
        for row in 0..3 {
            for column in 0..4 {
                let expected = if row == column { 1.0 } else { 0.0 };
                let tolerance = if column == 3 { 1e-6 * scale } else { 1e-6 };
                if (product.rows[row][column] - expected).abs() > tolerance {
                    return Err(self.error(
                        "the second matrix is not the inverse of the first; expected the GCS-to-LCS inverse",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The light types of `L` records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightWord {
    Point,
    Beam,
    Spot,
    Sphere,
    Rectangle,
}

impl LightWord {
    pub fn name(self) -> &'static str {
        match self {
            LightWord::Point => "point",
            LightWord::Beam => "beam",
            LightWord::Spot => "spot",
            LightWord::Sphere => "sphere",
            LightWord::Rectangle => "rectangle",
        }
    }

    /// How many numbers follow the fill flag.
    pub fn numbers(self) -> usize {
        match self {
            LightWord::Point => 7,
            LightWord::Beam => 10,
            LightWord::Spot => 12,
            LightWord::Sphere => 8,
            LightWord::Rectangle => 12,
        }
    }
}

/// Why a `.csd` file could not be read.
#[derive(Debug)]
pub enum CsdFileError {
    /// Opening or reading it failed.
    Io(std::io::Error),
    /// Its `line` holds `byte`, which starts no UTF-8 character there.
    NotUtf8 { line: usize, byte: u8 },
    /// Its text is malformed.
    Csd(CsdError),
}

impl From<std::io::Error> for CsdFileError {
    fn from(error: std::io::Error) -> Self {
        CsdFileError::Io(error)
    }
}

impl From<CsdError> for CsdFileError {
    fn from(error: CsdError) -> Self {
        CsdFileError::Csd(error)
    }
}

use std::fmt;
use std::path::{Path, PathBuf};

use super::{FORMAT_VERSION, MAGIC};
use crate::geometry::{Affine3, Bounds3, Vector3};
use crate::scene::limits::{
    placement_problem, representable, representable_box, representable_intensity, separated, short,
    INTENSITY_LIMIT, MAGNITUDE_LIMIT, SMALLEST_SEPARATION,
};
use crate::scene::model::{
    Ambient, Camera, Color, CsgNode, CsgOperator, Fog, Light, LightKind, Material, Primitive,
    Scene, Shape, Transparency,
};
use crate::scene::resolve::MAX_CSG_DEPTH;

/// A malformed `.csd`: which line and what is wrong with it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CsdError {
    pub file: String,
    pub line: usize,
    pub message: String,
}

impl fmt::Display for CsdError {
    fn fmt(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(formatter, "{}:{}: {}", self.file, self.line, self.message)
    }
}

impl std::error::Error for CsdError {}

/// Reads `.csd` text. `directory` is the folder of the file, which relative
/// source paths start from; `display` names the file in messages.
///
/// The reader checks what a hand edit can break: field counts, numbers,
/// ranges, that each inverse matrix inverts its matrix, and that every
/// bounding box holds its geometry (a larger box is allowed).
pub fn read_csd(text: &str, display: &str, directory: Option<&Path>) -> Result<Scene, CsdError> {
    let mut reader = Reader {
        display,
        directory,
        line: 0,
    };
    reader.read(text)
}

struct Reader<'a> {
    display: &'a str,
    directory: Option<&'a Path>,
    line: usize,
}

impl Reader<'_> {
    fn error(&self, message: impl Into<String>) -> CsdError {
        CsdError {
            file: self.display.to_string(),
            line: self.line,
            message: message.into(),
        }
    }

    fn read(&mut self, text: &str) -> Result<Scene, CsdError> {
        let mut lines = text.split('\n').enumerate().peekable();
        let (_, first) = lines.next().unwrap_or((0, ""));
        self.line = 1;
        self.version(first)?;

        let mut camera: Option<Camera> = None;
        let mut ambient: Option<Ambient> = None;
        let mut background: Option<Color> = None;
        let mut fog: Option<Fog> = None;
        let mut source: Option<PathBuf> = None;
        let mut includes = Vec::new();
        let mut lights = Vec::new();
        let mut materials: Vec<Material> = Vec::new();
        let mut objects = Vec::new();
        // Each node with its depth: the tree's walks recurse that deep.
        let mut stack: Vec<(CsgNode, usize)> = Vec::new();

        // S and I lines come before all others, so that the freshness check
        // can stop reading at the first other line.
        let mut past_head = false;
        for (index, line) in lines {
            self.line = index + 1;
            let line = line.strip_suffix('\r').unwrap_or(line);
            if line.trim().is_empty() {
                continue;
            }
            let Some(kind) = line.chars().next() else {
                continue;
            };
            let rest = &line[kind.len_utf8()..];
            if matches!(kind, 'S' | 'I') && past_head {
                return Err(self.error(format!(
                    "an '{kind}' line after other lines; S and I lines come right after the V line"
                )));
            }
            if !matches!(kind, 'S' | 'I' | '#') {
                past_head = true;
            }
            match kind {
                '#' => {}
                'S' => {
                    once(self, source.is_some(), 'S')?;
                    source = Some(self.path(rest)?);
                }
                'I' => includes.push(self.path(rest)?),
                'C' => {
                    once(self, camera.is_some(), 'C')?;
                    let v = self.numbers(rest, 7, "camera x y z, target x y z, focal length")?;
                    self.bounded(&v)?;
                    let position = Vector3::new(v[0], v[1], v[2]);
                    let target = Vector3::new(v[3], v[4], v[5]);
                    if position == target {
                        return Err(self.error("the camera and the target are the same point"));
                    }
                    if !separated(position, target) {
                        return Err(self.error(format!("the camera and the target differ by less than {SMALLEST_SEPARATION:e} on every axis, too little to give a direction")));
                    }
                    camera = Some(Camera { position, target, focal_length: self.positive(v[6], "focal length")? });
                }
                'A' => {
                    once(self, ambient.is_some(), 'A')?;
                    let v = self.numbers(rest, 4, "intensity, red green blue")?;
                    let color = self.color(&v[1..4])?;
                    let intensity = self.intensity(v[0], &color, "ambient intensity")?;
                    ambient = Some(Ambient { intensity, color });
                }
                'B' => {
                    once(self, background.is_some(), 'B')?;
                    let v = self.numbers(rest, 3, "red green blue")?;
                    background = Some(self.color(&v)?);
                }
                'F' => {
                    once(self, fog.is_some(), 'F')?;
                    let v = self.numbers(rest, 1, "fog distance")?;
                    fog = Some(Fog { distance: self.positive(v[0], "fog distance")? });
                }
                'L' => lights.push(self.light(rest)?),
                'M' => materials.push(self.material(rest)?),
                'P' => stack.push((self.primitive(rest, materials.len())?, 1)),
                '+' | '&' | '-' => {
                    let operator = match kind {
                        '+' => CsgOperator::Union,
                        '&' => CsgOperator::Intersection,
                        _ => CsgOperator::Difference,
                    };
                    let bounds = self.bounds(rest)?;
                    let (Some((right, right_depth)), Some((left, left_depth))) = (stack.pop(), stack.pop()) else {
                        return Err(self.error(format!("the operator '{kind}' needs two operands before it, expected P or operator lines first")));
                    };
                    let computed = operator.combine_bounds(&left.bounds(), &right.bounds());
                    self.check_bounds(&bounds, &computed)?;
                    let depth = 1 + left_depth.max(right_depth);
                    if depth > MAX_CSG_DEPTH {
                        return Err(self.error(format!("this operator makes a CSG tree {depth} levels deep; expected at most {MAX_CSG_DEPTH}, as the compiler allows")));
                    }
                    stack.push((CsgNode::Branch { operator, left: Box::new(left), right: Box::new(right), bounds }, depth));
                }
                'O' => {
                    let bounds = self.bounds(rest)?;
                    if stack.len() != 1 {
                        return Err(self.error(format!(
                            "an object line needs exactly one finished CSG tree before it, found {}",
                            stack.len()
                        )));
                    }
                    let (root, _) = stack.pop().unwrap_or_else(|| unreachable!());
                    if bounds != root.bounds() {
                        return Err(self.error("the object's box differs from the box of its root node"));
                    }
                    objects.push(root);
                }
                other => {
                    return Err(self.error(format!(
                        "found a line of unknown type '{}', expected one of V # S I C A B F L M P + & - O",
                        other.escape_default()
                    )))
                }
            }
        }
        self.line += 1;
        if !stack.is_empty() {
            return Err(self.error(format!(
                "the file ends with {} CSG node(s) not closed by an O line",
                stack.len()
            )));
        }
        let missing = |what: &str| self.error(format!("the file has no {what} line"));
        Ok(Scene {
            camera: camera.ok_or_else(|| missing("C (camera)"))?,
            ambient: ambient.ok_or_else(|| missing("A (ambient)"))?,
            background: background.ok_or_else(|| missing("B (background)"))?,
            fog,
            lights,
            materials,
            objects,
            source,
            includes,
        })
    }

    fn version(&self, first: &str) -> Result<(), CsdError> {
        let fields: Vec<&str> = first.split_whitespace().collect();
        if fields.len() != 3 || fields[0] != "V" || fields[1] != MAGIC {
            return Err(self.error(format!(
                "not a compiled scene description: expected the first line 'V {MAGIC} {FORMAT_VERSION}'"
            )));
        }
        match fields[2].parse::<u32>() {
            Ok(FORMAT_VERSION) => Ok(()),
            Ok(version) => Err(self.error(format!(
                "format version {version}, but this portray reads version {FORMAT_VERSION}; recompile the scene"
            ))),
            Err(_) => Err(self.error(format!("found the version '{}', expected a whole number", fields[2]))),
        }
    }

    fn path(&self, rest: &str) -> Result<PathBuf, CsdError> {
        let written = rest.strip_prefix(' ').unwrap_or(rest);
        if written.is_empty() {
            return Err(self.error("expected a path after the line type"));
        }
        let path = PathBuf::from(written);
        Ok(match self.directory {
            Some(directory) if path.is_relative() => {
                crate::paths::lexically_normal(&directory.join(path))
            }
            _ => path,
        })
    }

    fn fields<'t>(&self, rest: &'t str) -> Vec<&'t str> {
        rest.split_whitespace().collect()
    }

    /// Numbers follow `[-]digits[.digits][(e|E)[+|-]digits]`, or `inf` and
    /// `-inf` (in boxes); nothing else that Rust or C would also read.
    fn number(&self, field: &str) -> Result<f64, CsdError> {
        if !is_number_syntax(field) {
            return Err(self.error(format!("found '{field}', expected a number")));
        }
        field
            .parse::<f64>()
            .map_err(|_| self.error(format!("found '{field}', expected a number")))
    }

    /// Exactly `count` numbers in number syntax (`inf` allowed).
    fn fields_as_numbers(
        &self,
        rest: &str,
        count: usize,
        meaning: &str,
    ) -> Result<Vec<f64>, CsdError> {
        let fields = self.fields(rest);
        if fields.len() != count {
            return Err(self.error(format!(
                "found {} fields, expected {count} ({meaning})",
                fields.len()
            )));
        }
        fields.iter().map(|field| self.number(field)).collect()
    }

    /// Exactly `count` finite numbers.
    fn numbers(&self, rest: &str, count: usize, meaning: &str) -> Result<Vec<f64>, CsdError> {
        let values = self.fields_as_numbers(rest, count, meaning)?;
        if let Some(bad) = values.iter().find(|value| !value.is_finite()) {
            return Err(self.error(format!("found {bad}, expected a finite number")));
        }
        Ok(values)
    }

    /// Refuses a number beyond what the tracer can represent.
    fn bounded(&self, values: &[f64]) -> Result<(), CsdError> {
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
    fn intensity(&self, value: f64, color: &Color, what: &str) -> Result<f64, CsdError> {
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

    fn positive(&self, value: f64, what: &str) -> Result<f64, CsdError> {
        if value > 0.0 {
            Ok(value)
        } else {
            Err(self.error(format!(
                "found {value} for the {what}, expected a number greater than 0"
            )))
        }
    }

    fn non_negative(&self, value: f64, what: &str) -> Result<f64, CsdError> {
        if value >= 0.0 {
            Ok(value)
        } else {
            Err(self.error(format!(
                "found {value} for the {what}, expected a number of at least 0"
            )))
        }
    }

    fn color(&self, values: &[f64]) -> Result<Color, CsdError> {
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

    fn flag(&self, field: &str) -> Result<bool, CsdError> {
        match field {
            "0" => Ok(false),
            "1" => Ok(true),
            other => Err(self.error(format!("found '{other}', expected 0 or 1"))),
        }
    }

    fn light(&self, rest: &str) -> Result<Light, CsdError> {
        let fields = self.fields(rest);
        let (kind, count) = match fields.first() {
            Some(&"point") => ("point", 9),
            Some(&"beam") => ("beam", 12),
            Some(&"spot") => ("spot", 14),
            other => {
                return Err(self.error(format!(
                    "found the light type '{}', expected point, beam or spot",
                    other.unwrap_or(&"")
                )))
            }
        };
        if fields.len() != count {
            return Err(self.error(format!(
                "a {kind} light has {count} fields after 'L', found {}",
                fields.len()
            )));
        }
        let fill = self.flag(fields[1])?;
        let values = self.numbers(&fields[2..].join(" "), count - 2, "light numbers")?;
        // Colour, position and toward point: the intensity has its own
        // limit, a spot's concentration and angle need none.
        self.bounded(&values[1..values.len().min(10)])?;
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
            "point" => LightKind::Point,
            "beam" => LightKind::Beam { toward: toward()? },
            _ => {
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

    fn material(&self, rest: &str) -> Result<Material, CsdError> {
        let fields = self.fields(rest);
        let transparent = match fields.first() {
            Some(&"opaque") => false,
            Some(&"transparent") => true,
            other => {
                return Err(self.error(format!(
                    "found the material type '{}', expected opaque or transparent",
                    other.unwrap_or(&"")
                )))
            }
        };
        let count = if transparent { 10 } else { 8 };
        if fields.len() != count {
            return Err(self.error(format!(
                "an {} material has {count} fields after 'M', found {}",
                fields[0],
                fields.len()
            )));
        }
        let head = self.numbers(&fields[1..4].join(" "), 3, "K_S, K_D, roughness")?;
        self.bounded(&head)?;
        let pure = self.flag(fields[4])?;
        let tail = self.numbers(&fields[5..].join(" "), count - 5, "colour and transparency")?;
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
        })
    }

    fn primitive(&self, rest: &str, material_count: usize) -> Result<CsgNode, CsdError> {
        let fields = self.fields(rest);
        if fields.len() != 32 {
            return Err(self.error(format!(
                "found {} fields, expected 32 (shape, material, 12 + 12 matrix entries, 6 box bounds)",
                fields.len()
            )));
        }
        let shape = Shape::from_name(fields[0]).ok_or_else(|| {
            self.error(format!(
                "found the shape '{}', expected sphere, cylinder, cone or block",
                fields[0]
            ))
        })?;
        let material: usize = fields[1].parse().map_err(|_| {
            self.error(format!("found '{}', expected a material number", fields[1]))
        })?;
        if material >= material_count {
            return Err(self.error(format!(
                "the primitive uses material {material}, but only {material_count} M line(s) come before it"
            )));
        }
        let values = self.numbers(&fields[2..26].join(" "), 24, "matrix entries")?;
        let mut forward = [0.0; 12];
        forward.copy_from_slice(&values[..12]);
        let mut backward = [0.0; 12];
        backward.copy_from_slice(&values[12..]);
        let world_from_object = Affine3::from_row_major(forward);
        let object_from_world = Affine3::from_row_major(backward);
        let bounds = self.bounds(&fields[26..].join(" "))?;
        let computed = shape.bounds(&world_from_object);
        if let Some(problem) =
            placement_problem(&world_from_object, Some(&object_from_world), &computed)
        {
            return Err(self.error(format!("the primitive's matrices: the placement {problem}")));
        }
        self.check_inverse(&world_from_object, &object_from_world)?;
        self.check_bounds(&bounds, &computed)?;
        Ok(CsgNode::Leaf(Primitive {
            shape,
            material,
            world_from_object,
            object_from_world,
            bounds,
        }))
    }

    fn bounds(&self, rest: &str) -> Result<Bounds3, CsdError> {
        let values = self.fields_as_numbers(rest, 6, "a box: min x y z, max x y z")?;
        let bounds = Bounds3::from_array([
            values[0], values[1], values[2], values[3], values[4], values[5],
        ]);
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

    fn check_bounds(&self, stored: &Bounds3, computed: &Bounds3) -> Result<(), CsdError> {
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

fn is_number_syntax(field: &str) -> bool {
    let unsigned = field.strip_prefix('-').unwrap_or(field);
    if unsigned == "inf" {
        return true;
    }
    let (mantissa, exponent) = match unsigned.find(['e', 'E']) {
        Some(at) => (&unsigned[..at], Some(&unsigned[at + 1..])),
        None => (unsigned, None),
    };
    let digits = |text: &str| !text.is_empty() && text.bytes().all(|byte| byte.is_ascii_digit());
    let mantissa_ok = match mantissa.split_once('.') {
        Some((whole, fraction)) => digits(whole) && digits(fraction),
        None => digits(mantissa),
    };
    let exponent_ok =
        exponent.is_none_or(|text| digits(text.strip_prefix(['+', '-']).unwrap_or(text)));
    mantissa_ok && exponent_ok
}

fn once(reader: &Reader<'_>, seen: bool, kind: char) -> Result<(), CsdError> {
    if seen {
        Err(reader.error(format!("a second '{kind}' line, expected at most one")))
    } else {
        Ok(())
    }
}

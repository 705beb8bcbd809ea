use std::fmt;
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use super::number::parse_number;
use super::{FORMAT_VERSION, MAGIC};
use crate::geometry::{Affine3, Bounds3, Vector3};
use crate::scene::limits::{
    placement_problem, representable, representable_box, representable_intensity,
    representable_lens, separated, short, INTENSITY_LIMIT, MAGNITUDE_LIMIT, SMALLEST_SEPARATION,
};
use crate::scene::model::{
    Ambient, Camera, Color, CsgNode, CsgOperator, Fog, Lens, Light, LightKind, Material, Primitive,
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
    let mut reader = Reader::new(display, directory);
    let mut lines = text.split('\n');
    reader.first(lines.next().unwrap_or(""))?;
    for line in lines {
        reader.next(line)?;
    }
    reader.finish()
}

/// Reads the `.csd` file at `path` line by line (a large scene's file is
/// hundreds of megabytes, which are never in memory at once), as
/// [`read_csd`] reads its text.
pub fn read_csd_file(
    path: &Path,
    display: &str,
    directory: Option<&Path>,
) -> Result<Scene, CsdFileError> {
    let mut file = BufReader::with_capacity(1 << 20, File::open(path)?);
    let mut reader = Reader::new(display, directory);
    let mut bytes = Vec::new();
    let mut number = 0;
    let mut failure: Option<CsdError> = None;
    loop {
        bytes.clear();
        let read = file.read_until(b'\n', &mut bytes)?;
        let last = bytes.last() != Some(&b'\n');
        if !last {
            bytes.pop();
        }
        number += 1;
        // Lines cannot share a character (a newline is no part of one), so
        // a line's first bad byte is the file's.
        let line = std::str::from_utf8(&bytes).map_err(|error| CsdFileError::NotUtf8 {
            line: number,
            byte: bytes[error.valid_up_to()],
        })?;
        // The text must be UTF-8 before its first problem counts, as when
        // it is read whole: past a problem, only the bytes are checked.
        if failure.is_none() {
            let result = if number == 1 {
                reader.first(line)
            } else {
                reader.next(line)
            };
            failure = result.err();
        }
        if last || read == 0 {
            break;
        }
    }
    match failure {
        Some(error) => Err(error.into()),
        None => Ok(reader.finish()?),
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

struct Reader<'a> {
    display: &'a str,
    directory: Option<&'a Path>,
    /// The number of the line being read: after the last, one past the
    /// pieces that splitting the text at newlines gives.
    line: usize,
    camera: Option<Camera>,
    ambient: Option<Ambient>,
    background: Option<Color>,
    fog: Option<Fog>,
    source: Option<PathBuf>,
    includes: Vec<PathBuf>,
    lights: Vec<Light>,
    materials: Vec<Material>,
    objects: Vec<CsgNode>,
    /// Each node with its depth: the tree's walks recurse that deep.
    stack: Vec<(CsgNode, usize)>,
    /// S and I lines come before all others, so that the freshness check
    /// can stop reading at the first other line.
    past_head: bool,
}

impl<'a> Reader<'a> {
    fn new(display: &'a str, directory: Option<&'a Path>) -> Self {
        Reader {
            display,
            directory,
            line: 0,
            camera: None,
            ambient: None,
            background: None,
            fog: None,
            source: None,
            includes: Vec::new(),
            lights: Vec::new(),
            materials: Vec::new(),
            objects: Vec::new(),
            stack: Vec::new(),
            past_head: false,
        }
    }

    fn error(&self, message: impl Into<String>) -> CsdError {
        CsdError {
            file: self.display.to_string(),
            line: self.line,
            message: message.into(),
        }
    }

    /// The first line: the version.
    fn first(&mut self, first: &str) -> Result<(), CsdError> {
        self.line = 1;
        self.version(first)
    }

    /// Any line after the first.
    fn next(&mut self, line: &str) -> Result<(), CsdError> {
        self.line += 1;
        let line = line.strip_suffix('\r').unwrap_or(line);
        if line.trim().is_empty() {
            return Ok(());
        }
        let Some(kind) = line.chars().next() else {
            return Ok(());
        };
        let rest = &line[kind.len_utf8()..];
        if matches!(kind, 'S' | 'I') && self.past_head {
            return Err(self.error(format!(
                "an '{kind}' line after other lines; S and I lines come right after the V line"
            )));
        }
        if !matches!(kind, 'S' | 'I' | '#') {
            self.past_head = true;
        }
        match kind {
            '#' => {}
            'S' => {
                once(self, self.source.is_some(), 'S')?;
                self.source = Some(self.path(rest)?);
            }
            'I' => {
                let include = self.path(rest)?;
                self.includes.push(include);
            }
            'C' => {
                once(self, self.camera.is_some(), 'C')?;
                let v = self.numbers::<7>(rest, "camera x y z, target x y z, focal length")?;
                self.bounded(&v)?;
                let position = Vector3::new(v[0], v[1], v[2]);
                let target = Vector3::new(v[3], v[4], v[5]);
                if position == target {
                    return Err(self.error("the camera and the target are the same point"));
                }
                if !separated(position, target) {
                    return Err(self.error(format!("the camera and the target differ by less than {SMALLEST_SEPARATION:e} on every axis, too little to give a direction")));
                }
                let focal_length = self.positive(v[6], "focal length")?;
                self.camera = Some(Camera {
                    position,
                    target,
                    focal_length,
                    lens: None,
                });
            }
            'K' => {
                let Some(camera) = self.camera else {
                    return Err(self.error(
                        "a 'K' line before the 'C' line; the lens comes after the camera it belongs to",
                    ));
                };
                if camera.lens.is_some() {
                    return Err(self.error("a second 'K' line, expected at most one"));
                }
                let v = self.numbers::<4>(rest, "f-number, focus x y z")?;
                self.bounded(&v)?;
                let f_number = self.positive(v[0], "f-number")?;
                if !representable_lens(camera.focal_length, f_number) {
                    return Err(self.error(format!(
                        "the f-number {} with the focal length {} gives a lens of radius {} (focal length / (2 N)), beyond the {MAGNITUDE_LIMIT:e} that the tracer can represent; expected an f-number of at least {}",
                        short(f_number),
                        short(camera.focal_length),
                        short(camera.focal_length / (2.0 * f_number)),
                        short(camera.focal_length / (2.0 * MAGNITUDE_LIMIT))
                    )));
                }
                let focus = Vector3::new(v[1], v[2], v[3]);
                // The plane of focus is parallel to the image plane, at the
                // focus point's distance along the view axis.
                let axis = camera.target - camera.position;
                if (focus - camera.position).dot(axis) <= 0.0 {
                    return Err(self.error("the focus point must lie in front of the camera"));
                }
                self.camera = Some(Camera {
                    lens: Some(Lens { f_number, focus }),
                    ..camera
                });
            }
            'A' => {
                once(self, self.ambient.is_some(), 'A')?;
                let v = self.numbers::<4>(rest, "intensity, red green blue")?;
                let color = self.color(&v[1..4])?;
                let intensity = self.intensity(v[0], &color, "ambient intensity")?;
                self.ambient = Some(Ambient { intensity, color });
            }
            'B' => {
                once(self, self.background.is_some(), 'B')?;
                let v = self.numbers::<3>(rest, "red green blue")?;
                self.background = Some(self.color(&v)?);
            }
            'F' => {
                once(self, self.fog.is_some(), 'F')?;
                let v = self.numbers::<1>(rest, "fog distance")?;
                self.fog = Some(Fog {
                    distance: self.positive(v[0], "fog distance")?,
                });
            }
            'L' => {
                let light = self.light(rest)?;
                self.lights.push(light);
            }
            'M' => {
                let material = self.material(rest)?;
                self.materials.push(material);
            }
            'P' => {
                let primitive = self.primitive(rest, self.materials.len())?;
                self.stack.push((primitive, 1));
            }
            '+' | '&' | '-' => {
                let operator = match kind {
                    '+' => CsgOperator::Union,
                    '&' => CsgOperator::Intersection,
                    _ => CsgOperator::Difference,
                };
                let bounds = self.bounds(rest)?;
                let (Some((right, right_depth)), Some((left, left_depth))) =
                    (self.stack.pop(), self.stack.pop())
                else {
                    return Err(self.error(format!("the operator '{kind}' needs two operands before it, expected P or operator lines first")));
                };
                let computed = operator.combine_bounds(&left.bounds(), &right.bounds());
                self.check_bounds(&bounds, &computed)?;
                let depth = 1 + left_depth.max(right_depth);
                if depth > MAX_CSG_DEPTH {
                    return Err(self.error(format!("this operator makes a CSG tree {depth} levels deep; expected at most {MAX_CSG_DEPTH}, as the compiler allows")));
                }
                self.stack.push((
                    CsgNode::Branch {
                        operator,
                        left: Box::new(left),
                        right: Box::new(right),
                        bounds,
                    },
                    depth,
                ));
            }
            'O' => {
                let bounds = self.bounds(rest)?;
                if self.stack.len() != 1 {
                    return Err(self.error(format!(
                        "an object line needs exactly one finished CSG tree before it, found {}",
                        self.stack.len()
                    )));
                }
                let (root, _) = self.stack.pop().unwrap_or_else(|| unreachable!());
                if bounds != root.bounds() {
                    return Err(
                        self.error("the object's box differs from the box of its root node")
                    );
                }
                self.objects.push(root);
            }
            other => {
                return Err(self.error(format!(
                "found a line of unknown type '{}', expected one of V # S I C K A B F L M P + & - O",
                other.escape_default()
            )))
            }
        }
        Ok(())
    }

    /// The scene, after the last line.
    fn finish(mut self) -> Result<Scene, CsdError> {
        self.line += 1;
        if !self.stack.is_empty() {
            return Err(self.error(format!(
                "the file ends with {} CSG node(s) not closed by an O line",
                self.stack.len()
            )));
        }
        let missing = |what: &str| self.error(format!("the file has no {what} line"));
        Ok(Scene {
            camera: self.camera.ok_or_else(|| missing("C (camera)"))?,
            ambient: self.ambient.ok_or_else(|| missing("A (ambient)"))?,
            background: self.background.ok_or_else(|| missing("B (background)"))?,
            fog: self.fog,
            lights: self.lights,
            materials: self.materials,
            objects: self.objects,
            source: self.source,
            includes: self.includes,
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

    /// Exactly `N` fields in `rest`.
    fn exactly<'t, const N: usize>(
        &self,
        rest: &'t str,
        meaning: &str,
    ) -> Result<[&'t str; N], CsdError> {
        let (fields, count) = split_fields::<N>(rest);
        if count != N {
            return Err(self.error(format!("found {count} fields, expected {N} ({meaning})")));
        }
        Ok(fields)
    }

    /// Numbers follow `[-]digits[.digits][(e|E)[+|-]digits]`, or `inf` and
    /// `-inf` (in boxes); nothing else that Rust or C would also read.
    fn number(&self, field: &str) -> Result<f64, CsdError> {
        parse_number(field).ok_or_else(|| self.error(format!("found '{field}', expected a number")))
    }

    /// Each field as a number in number syntax (`inf` allowed), into
    /// `values` (as long as `fields`).
    fn read_numbers(&self, fields: &[&str], values: &mut [f64]) -> Result<(), CsdError> {
        for (value, field) in values.iter_mut().zip(fields) {
            *value = self.number(field)?;
        }
        Ok(())
    }

    /// As `read_numbers`, then refuses any that is not finite.
    fn read_finite(&self, fields: &[&str], values: &mut [f64]) -> Result<(), CsdError> {
        self.read_numbers(fields, values)?;
        if let Some(bad) = values.iter().find(|value| !value.is_finite()) {
            return Err(self.error(format!("found {bad}, expected a finite number")));
        }
        Ok(())
    }

    /// Exactly `N` finite numbers.
    fn numbers<const N: usize>(&self, rest: &str, meaning: &str) -> Result<[f64; N], CsdError> {
        let fields = self.exactly::<N>(rest, meaning)?;
        let mut values = [0.0; N];
        self.read_finite(&fields, &mut values)?;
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
        // An empty line gives "" as its first field, as the message shows.
        let (fields, found) = split_fields::<14>(rest);
        let (kind, count) = match fields[0] {
            "point" => ("point", 9),
            "beam" => ("beam", 12),
            "spot" => ("spot", 14),
            "sphere" => ("sphere", 10),
            "rectangle" => ("rectangle", 14),
            other => {
                return Err(self.error(format!(
                    "found the light type '{other}', expected point, beam or spot, or a light with a size: sphere or rectangle"
                )))
            }
        };
        if found != count {
            return Err(self.error(format!(
                "a {kind} light has {count} fields after 'L', found {found}"
            )));
        }
        let fill = self.flag(fields[1])?;
        let mut values = [0.0; 12];
        let values = &mut values[..count - 2];
        self.read_finite(&fields[2..count], values)?;
        let values = &*values;
        // Colour, position and toward point: the intensity has its own
        // limit, a spot's concentration and angle need none, and sizes
        // have theirs.
        let placed = if kind == "sphere" { 7 } else { 10 };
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
            "point" => LightKind::Point,
            "beam" => LightKind::Beam { toward: toward()? },
            "sphere" => LightKind::Sphere {
                radius: self.size(values[7], "sphere light's radius")?,
            },
            "rectangle" => LightKind::Rectangle {
                toward: toward()?,
                width: self.size(values[10], "rectangle light's width")?,
                height: self.size(values[11], "rectangle light's height")?,
            },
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

    fn material(&self, rest: &str) -> Result<Material, CsdError> {
        let (fields, found) = split_fields::<11>(rest);
        let transparent = match fields[0] {
            "opaque" => false,
            "transparent" => true,
            other => {
                return Err(self.error(format!(
                    "found the material type '{other}', expected opaque or transparent"
                )))
            }
        };
        let count = if transparent { 10 } else { 8 };
        // The GLOSSY flag may follow (the writer writes it only when 1).
        if found != count && found != count + 1 {
            return Err(self.error(format!(
                "an {} material has {count} fields after 'M' ({} with the GLOSSY flag), found {found}",
                fields[0],
                count + 1
            )));
        }
        let glossy = found > count && self.flag(fields[count])?;
        let mut head = [0.0; 3];
        self.read_finite(&fields[1..4], &mut head)?;
        self.bounded(&head)?;
        let pure = self.flag(fields[4])?;
        let mut tail = [0.0; 5];
        let tail = &mut tail[..count - 5];
        self.read_finite(&fields[5..count], tail)?;
        let tail = &*tail;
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

    fn primitive(&self, rest: &str, material_count: usize) -> Result<CsgNode, CsdError> {
        let (fields, count) = split_fields::<32>(rest);
        if count != 32 {
            return Err(self.error(format!(
                "found {count} fields, expected 32 (shape, material, 12 + 12 matrix entries, 6 box bounds)"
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
        let mut values = [0.0; 24];
        self.read_finite(&fields[2..26], &mut values)?;
        let mut forward = [0.0; 12];
        forward.copy_from_slice(&values[..12]);
        let mut backward = [0.0; 12];
        backward.copy_from_slice(&values[12..]);
        let world_from_object = Affine3::from_row_major(forward);
        let object_from_world = Affine3::from_row_major(backward);
        let bounds = self.box_of(&fields[26..])?;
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
        let fields = self.exactly::<6>(rest, "a box: min x y z, max x y z")?;
        self.box_of(&fields)
    }

    /// The box of six fields.
    fn box_of(&self, fields: &[&str]) -> Result<Bounds3, CsdError> {
        let mut values = [0.0; 6];
        self.read_numbers(fields, &mut values)?;
        let bounds = Bounds3::from_array(values);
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

/// The first `N` fields of `rest`, split where `str::split_whitespace`
/// splits (unused places hold ""), and how many fields there are in all.
/// Byte by byte while the text is ASCII, whose whitespace is space and tab
/// to carriage return; by characters (Unicode whitespace) otherwise.
fn split_fields<const N: usize>(rest: &str) -> ([&str; N], usize) {
    let mut fields = [""; N];
    let mut count = 0;
    let bytes = rest.as_bytes();
    let space = |byte: u8| byte == b' ' || (b'\t'..=b'\r').contains(&byte);
    let mut at = 0;
    loop {
        while at < bytes.len() && space(bytes[at]) {
            at += 1;
        }
        if at == bytes.len() {
            return (fields, count);
        }
        let start = at;
        while let Some(&byte) = bytes.get(at) {
            // Printable ASCII, nearly every byte, is one comparison each.
            if byte > b' ' && byte.is_ascii() {
                at += 1;
            } else if !byte.is_ascii() {
                return split_unicode(rest);
            } else if space(byte) {
                break;
            } else {
                // A control character that is no whitespace: in the field.
                at += 1;
            }
        }
        if let Some(field) = fields.get_mut(count) {
            *field = &rest[start..at];
        }
        count += 1;
    }
}

fn split_unicode<const N: usize>(rest: &str) -> ([&str; N], usize) {
    let mut fields = [""; N];
    let mut count = 0;
    for field in rest.split_whitespace() {
        if let Some(place) = fields.get_mut(count) {
            *place = field;
        }
        count += 1;
    }
    (fields, count)
}

fn once(reader: &Reader<'_>, seen: bool, kind: char) -> Result<(), CsdError> {
    if seen {
        Err(reader.error(format!("a second '{kind}' line, expected at most one")))
    } else {
        Ok(())
    }
}

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};

use super::binary::{is_binary, read_binary_csd_file, BINARY_MAGIC};
use super::check::{Checker, CsdError, CsdFileError, LightWord, Place};
use super::number::parse_number;
use super::{FORMAT_VERSION, MAGIC};
use crate::scene::model::{
    Ambient, Camera, Color, CsgNode, CsgOperator, Fog, Light, Material, Scene, Shape,
};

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

/// Reads the `.csd` file at `path`, of either form, told apart by its
/// first bytes: the binary form (`binary.rs`) in a few large reads, the
/// text line by line as [`read_csd`] reads it (a large scene's file is
/// hundreds of megabytes, which are never in memory at once).
pub fn read_csd_file(
    path: &Path,
    display: &str,
    directory: Option<&Path>,
) -> Result<Scene, CsdFileError> {
    let file = File::open(path)?;
    let mut first = [0u8; 16];
    let mut filled = 0;
    while filled < first.len() {
        match file.read_at(&mut first[filled..], filled as u64) {
            Ok(0) => break,
            Ok(read) => filled += read,
            Err(error) if error.kind() == std::io::ErrorKind::Interrupted => {}
            Err(error) => return Err(error.into()),
        }
    }
    // A text never starts with 0x89, which starts no UTF-8 character: a
    // file that does is binary, or a damaged binary one.
    if is_binary(&first[..filled]) || first[..filled].first() == Some(&BINARY_MAGIC[0]) {
        return read_binary_csd_file(&file, display, directory);
    }
    let mut file = BufReader::with_capacity(1 << 20, file);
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

    /// The checks of the line being read.
    fn check(&self) -> Checker<'a> {
        Checker {
            display: self.display,
            place: Place::Line(self.line),
        }
    }

    fn error(&self, message: impl Into<String>) -> CsdError {
        self.check().error(message)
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
                self.camera = Some(self.check().camera(&v)?);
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
                let lens = self.check().lens(&camera, &v)?;
                self.camera = Some(Camera {
                    lens: Some(lens),
                    ..camera
                });
            }
            'A' => {
                once(self, self.ambient.is_some(), 'A')?;
                let v = self.numbers::<4>(rest, "intensity, red green blue")?;
                self.ambient = Some(self.check().ambient(&v)?);
            }
            'B' => {
                once(self, self.background.is_some(), 'B')?;
                let v = self.numbers::<3>(rest, "red green blue")?;
                self.background = Some(self.check().background(&v)?);
            }
            'F' => {
                once(self, self.fog.is_some(), 'F')?;
                let v = self.numbers::<1>(rest, "fog distance")?;
                self.fog = Some(self.check().fog(v[0])?);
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
                let (Some(right), Some(left)) = (self.stack.pop(), self.stack.pop()) else {
                    return Err(self.error(format!("the operator '{kind}' needs two operands before it, expected P or operator lines first")));
                };
                let node = self.check().branch(operator, &bounds, left, right)?;
                self.stack.push(node);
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
                self.check().object(&bounds, &root)?;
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
        self.check().path(written, self.directory)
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
        self.check().finite(values)
    }

    /// Exactly `N` finite numbers.
    fn numbers<const N: usize>(&self, rest: &str, meaning: &str) -> Result<[f64; N], CsdError> {
        let fields = self.exactly::<N>(rest, meaning)?;
        let mut values = [0.0; N];
        self.read_finite(&fields, &mut values)?;
        Ok(values)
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
        let kind = match fields[0] {
            "point" => LightWord::Point,
            "beam" => LightWord::Beam,
            "spot" => LightWord::Spot,
            "sphere" => LightWord::Sphere,
            "rectangle" => LightWord::Rectangle,
            other => {
                return Err(self.error(format!(
                    "found the light type '{other}', expected point, beam or spot, or a light with a size: sphere or rectangle"
                )))
            }
        };
        let count = kind.numbers() + 2;
        if found != count {
            return Err(self.error(format!(
                "a {} light has {count} fields after 'L', found {found}",
                kind.name()
            )));
        }
        let fill = self.flag(fields[1])?;
        let mut values = [0.0; 12];
        let values = &mut values[..count - 2];
        self.read_finite(&fields[2..count], values)?;
        self.check().light(kind, fill, values)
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
        self.check().bounded(&head)?;
        let pure = self.flag(fields[4])?;
        let mut tail = [0.0; 5];
        let tail = &mut tail[..count - 5];
        self.read_finite(&fields[5..count], tail)?;
        self.check()
            .material(transparent, &head, pure, tail, glossy)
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
        let check = self.check();
        check.material_index(material, material_count)?;
        let mut values = [0.0; 24];
        self.read_finite(&fields[2..26], &mut values)?;
        let mut bounds = [0.0; 6];
        self.read_numbers(&fields[26..], &mut bounds)?;
        check
            .primitive(shape, material, material_count, &values, &bounds)
            .map(CsgNode::Leaf)
    }

    /// A box line's six numbers, checked as a box.
    fn bounds(&self, rest: &str) -> Result<[f64; 6], CsdError> {
        let fields = self.exactly::<6>(rest, "a box: min x y z, max x y z")?;
        let mut values = [0.0; 6];
        self.read_numbers(&fields, &mut values)?;
        self.check().bounds(&values)?;
        Ok(values)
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

//! The binary form of the `.csd` (docs/csd-format.md, "The binary form"):
//! the same records as the text, as little-endian doubles in flat tables,
//! so that a million primitives load at the speed of the disk. Every value
//! goes through the checks the text reader makes (`check.rs`).

use std::fs::File;
use std::io::{self, Write};
use std::os::unix::fs::FileExt;
use std::path::Path;

use rayon::prelude::*;

use super::check::{Checker, CsdError, CsdFileError, LightWord, Place};
use super::FORMAT_VERSION;
use crate::geometry::Bounds3;
use crate::paths::written_path;
use crate::scene::model::{CsgNode, CsgOperator, LightKind, Primitive, Scene, Shape};
use crate::scene::resolve::MAX_CSG_DEPTH;

/// The first 16 bytes of a binary `.csd`: a byte that is not ASCII (so
/// that no text file starts so), the name, and the line ends and end-of-file
/// character that a transfer in text mode would change (as PNG's).
pub const BINARY_MAGIC: [u8; 16] = *b"\x89portray-csd\r\n\x1a\n";

/// The header's size: magic, version, flags and the six counts.
const HEADER_BYTES: usize = 64;
/// Camera (7), lens (present + 4), ambient (4), background (3), fog
/// (present + 1): 21 eight-byte words.
const GLOBAL_BYTES: usize = 21 * 8;
const LIGHT_BYTES: usize = 8 + 12 * 8;
const MATERIAL_BYTES: usize = 8 + 8 * 8;
const PRIMITIVE_BYTES: usize = 8 + 30 * 8;
const BOX_BYTES: usize = 6 * 8;

/// Node codes of the CSG table (ASCII, the text's line types).
const LEAF: u8 = b'P';
const OBJECT: u8 = b'O';

/// Primitives read and decoded together: a few megabytes, which stay in
/// the processor's caches between reading and decoding, however large the
/// file.
const PRIMITIVES_A_ROUND: usize = 16_384;
/// Objects decoded by one task.
const OBJECTS_A_TASK: usize = 512;

/// The checksum's two odd constants (the golden ratio's and a mixer's).
const INDEX_MULTIPLIER: u64 = 0x9E37_79B9_7F4A_7C15;
const WORD_MULTIPLIER: u64 = 0xD6E8_FEB8_6659_FD93;

/// The checksum of `bytes` (a multiple of 8 long) that start at the
/// file's eight-byte word `first_word`: the sum, wrapping at 2^64, over
/// each word `w` at word index `i` of `(w XOR i·A)·B`. Any one changed
/// word changes the sum; parts of the file add up in any order.
fn checksum(first_word: u64, bytes: &[u8]) -> u64 {
    bytes
        .chunks_exact(8)
        .zip(first_word..)
        .fold(0u64, |sum, (word, index)| {
            let word = u64::from_le_bytes(word.try_into().unwrap_or_default());
            sum.wrapping_add(
                (word ^ index.wrapping_mul(INDEX_MULTIPLIER)).wrapping_mul(WORD_MULTIPLIER),
            )
        })
}

/// As [`checksum`], on every thread for a large `bytes`.
fn parallel_checksum(first_word: u64, bytes: &[u8]) -> u64 {
    const CHUNK: usize = 1 << 16;
    if bytes.len() <= CHUNK {
        return checksum(first_word, bytes);
    }
    bytes
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(index, chunk)| checksum(first_word + (index * CHUNK / 8) as u64, chunk))
        .reduce(|| 0, u64::wrapping_add)
}

fn shape_code(shape: Shape) -> u32 {
    match shape {
        Shape::Sphere => 0,
        Shape::Cylinder => 1,
        Shape::Cone => 2,
        Shape::Block => 3,
    }
}

fn operator_code(operator: CsgOperator) -> u8 {
    operator.symbol() as u8
}

/// The counts of a scene's tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Counts {
    path_bytes: u64,
    lights: u64,
    materials: u64,
    nodes: u64,
    primitives: u64,
    boxes: u64,
}

/// Where each section starts, and the file's size (the checksum's word
/// at its end included), for `counts`; `None` past 2^64.
#[derive(Clone, Copy, Debug)]
struct Layout {
    paths: u64,
    globals: u64,
    lights: u64,
    materials: u64,
    nodes: u64,
    primitives: u64,
    boxes: u64,
    checksum: u64,
    size: u64,
}

fn padded(length: u64) -> Option<u64> {
    length.checked_add(7).map(|length| length / 8 * 8)
}

impl Counts {
    fn layout(&self) -> Option<Layout> {
        let paths = HEADER_BYTES as u64;
        let globals = paths.checked_add(padded(self.path_bytes)?)?;
        let lights = globals.checked_add(GLOBAL_BYTES as u64)?;
        let materials = lights.checked_add(self.lights.checked_mul(LIGHT_BYTES as u64)?)?;
        let nodes = materials.checked_add(self.materials.checked_mul(MATERIAL_BYTES as u64)?)?;
        let primitives = nodes.checked_add(padded(self.nodes)?)?;
        let boxes = primitives.checked_add(self.primitives.checked_mul(PRIMITIVE_BYTES as u64)?)?;
        let checksum = boxes.checked_add(self.boxes.checked_mul(BOX_BYTES as u64)?)?;
        Some(Layout {
            paths,
            globals,
            lights,
            materials,
            nodes,
            primitives,
            boxes,
            checksum,
            size: checksum.checked_add(8)?,
        })
    }
}

/// Appends little-endian doubles, zero as +0 (adding +0 turns -0 into
/// +0 and changes nothing else): the text writes `0` for zero of either
/// sign, which reads back as +0.
fn push_f64s(out: &mut Vec<u8>, values: &[f64]) {
    for value in values {
        out.extend_from_slice(&(value + 0.0).to_le_bytes());
    }
}

fn push_u32s(out: &mut Vec<u8>, values: &[u32]) {
    for value in values {
        out.extend_from_slice(&value.to_le_bytes());
    }
}

fn push_u64s(out: &mut Vec<u8>, values: &[u64]) {
    for value in values {
        out.extend_from_slice(&value.to_le_bytes());
    }
}

fn pad(out: &mut Vec<u8>) {
    while out.len() % 8 != 0 {
        out.push(0);
    }
}

fn push_node_codes(out: &mut Vec<u8>, node: &CsgNode) {
    match node {
        CsgNode::Leaf(_) => out.push(LEAF),
        CsgNode::Branch {
            operator,
            left,
            right,
            ..
        } => {
            push_node_codes(out, left);
            push_node_codes(out, right);
            out.push(operator_code(*operator));
        }
    }
}

fn push_primitives(out: &mut Vec<u8>, node: &CsgNode) {
    match node {
        CsgNode::Leaf(primitive) => {
            // Material numbers above u32 would need 4 billion materials,
            // each a line of its own: a file of hundreds of gigabytes.
            let material = u32::try_from(primitive.material).unwrap_or(u32::MAX);
            push_u32s(out, &[shape_code(primitive.shape), material]);
            push_f64s(out, &primitive.world_from_object.to_row_major());
            push_f64s(out, &primitive.object_from_world.to_row_major());
            push_f64s(out, &primitive.bounds.to_array());
        }
        CsgNode::Branch { left, right, .. } => {
            push_primitives(out, left);
            push_primitives(out, right);
        }
    }
}

/// The boxes of operators in postfix order (a leaf's box is in its
/// primitive record).
fn push_boxes(out: &mut Vec<u8>, node: &CsgNode) {
    if let CsgNode::Branch {
        left,
        right,
        bounds,
        ..
    } = node
    {
        push_boxes(out, left);
        push_boxes(out, right);
        push_f64s(out, &bounds.to_array());
    }
}

/// Writes `scene` as a binary `.csd` to `writer` and gives the number of
/// bytes written. Paths of the sources are written relative to
/// `directory`, the folder the `.csd` will live in, as in the text.
///
/// # Errors
/// What `writer` fails with; what was written before stays written.
pub fn write_binary_csd_to<W: Write>(
    scene: &Scene,
    directory: Option<&Path>,
    writer: &mut W,
) -> io::Result<u64> {
    let mut paths: Vec<u8> = Vec::new();
    let sources = scene
        .source
        .iter()
        .map(|source| (0u32, source))
        .chain(scene.includes.iter().map(|include| (1u32, include)));
    for (kind, path) in sources {
        let text = written_path(directory, path);
        let length = u32::try_from(text.len()).map_err(|_| {
            io::Error::new(io::ErrorKind::InvalidInput, "a source path over 4 GB long")
        })?;
        push_u32s(&mut paths, &[kind, length]);
        paths.extend_from_slice(text.as_bytes());
        pad(&mut paths);
    }
    let primitives = scene.primitive_count() as u64;
    // Each object is its leaves, one operator fewer and its O.
    let nodes = 2 * primitives;
    let counts = Counts {
        path_bytes: paths.len() as u64,
        lights: scene.lights.len() as u64,
        materials: scene.materials.len() as u64,
        nodes,
        primitives,
        boxes: nodes - primitives,
    };
    let Some(layout) = counts.layout() else {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "the scene is too large for a .csd",
        ));
    };

    let mut out: Vec<u8> = Vec::with_capacity(4096);
    out.extend_from_slice(&BINARY_MAGIC);
    push_u32s(&mut out, &[FORMAT_VERSION, 0]);
    push_u64s(&mut out, &[counts.path_bytes]);
    push_u32s(&mut out, &[counts.lights as u32, counts.materials as u32]);
    push_u64s(&mut out, &[counts.nodes, counts.primitives, counts.boxes]);
    debug_assert_eq!(out.len(), HEADER_BYTES);
    out.extend_from_slice(&paths);

    let camera = &scene.camera;
    push_f64s(&mut out, &camera.position.to_array());
    push_f64s(&mut out, &camera.target.to_array());
    push_f64s(&mut out, &[camera.focal_length]);
    match camera.lens {
        Some(lens) => {
            push_u64s(&mut out, &[1]);
            push_f64s(&mut out, &[lens.f_number]);
            push_f64s(&mut out, &lens.focus.to_array());
        }
        None => push_u64s(&mut out, &[0, 0, 0, 0, 0]),
    }
    push_f64s(&mut out, &[scene.ambient.intensity]);
    push_f64s(&mut out, &scene.ambient.color.to_array());
    push_f64s(&mut out, &scene.background.to_array());
    match scene.fog {
        Some(fog) => {
            push_u64s(&mut out, &[1]);
            push_f64s(&mut out, &[fog.distance]);
        }
        None => push_u64s(&mut out, &[0, 0]),
    }

    for light in &scene.lights {
        let mut values = [0.0; 12];
        values[0] = light.intensity;
        values[1..4].copy_from_slice(&light.color.to_array());
        values[4..7].copy_from_slice(&light.position.to_array());
        let kind = match light.kind {
            LightKind::Point => 0,
            LightKind::Beam { toward } => {
                values[7..10].copy_from_slice(&toward.to_array());
                1
            }
            LightKind::Spot {
                toward,
                concentration,
                angle_degrees,
            } => {
                values[7..10].copy_from_slice(&toward.to_array());
                values[10] = concentration;
                values[11] = angle_degrees;
                2
            }
            LightKind::Sphere { radius } => {
                values[7] = radius;
                3
            }
            LightKind::Rectangle {
                toward,
                width,
                height,
            } => {
                values[7..10].copy_from_slice(&toward.to_array());
                values[10] = width;
                values[11] = height;
                4
            }
        };
        push_u32s(&mut out, &[kind, u32::from(light.fill)]);
        push_f64s(&mut out, &values);
    }

    for material in &scene.materials {
        let (kind, transparency) = match material.transparency {
            Some(transparency) => (
                1,
                [transparency.half_distance, transparency.refractive_index],
            ),
            None => (0, [0.0; 2]),
        };
        let flags = u32::from(material.pure) | u32::from(material.glossy) << 1;
        push_u32s(&mut out, &[kind, flags]);
        push_f64s(
            &mut out,
            &[material.specular, material.diffuse, material.roughness],
        );
        push_f64s(&mut out, &material.color.to_array());
        push_f64s(&mut out, &transparency);
    }
    debug_assert_eq!(out.len() as u64, layout.nodes);

    let mut sum = checksum(0, &out);
    writer.write_all(&out)?;
    let mut written = out.len() as u64;
    let mut emit = |bytes: &[u8], writer: &mut W| -> io::Result<()> {
        sum = sum.wrapping_add(parallel_checksum(written / 8, bytes));
        writer.write_all(bytes)?;
        written += bytes.len() as u64;
        Ok(())
    };

    // The node codes, then the primitives, then the operators' boxes,
    // each table in rounds formatted on every thread, in order.
    let round = OBJECTS_A_TASK * 64;
    type Push = fn(&mut Vec<u8>, &CsgNode);
    let tables: [(Push, usize); 3] = [
        (push_node_codes, 2),
        (push_primitives, PRIMITIVE_BYTES),
        (push_boxes, BOX_BYTES),
    ];
    for (index, (push, size)) in tables.into_iter().enumerate() {
        let mut pending: Vec<u8> = Vec::new();
        for objects in scene.objects.chunks(round) {
            let parts: Vec<Vec<u8>> = objects
                .par_chunks(OBJECTS_A_TASK)
                .map(|objects| {
                    let mut part = Vec::with_capacity(objects.len() * size);
                    for object in objects {
                        push(&mut part, object);
                        if index == 0 {
                            part.push(OBJECT);
                        } else if index == 2 {
                            push_f64s(&mut part, &object.bounds().to_array());
                        }
                    }
                    part
                })
                .collect();
            if index != 0 {
                // Records of whole words: each part goes out as it is.
                for part in &parts {
                    emit(part, writer)?;
                }
                continue;
            }
            // Words stay whole: the checksum works on eight-byte words
            // at their place in the file.
            for part in parts {
                pending.extend_from_slice(&part);
            }
            let whole = pending.len() / 8 * 8;
            emit(&pending[..whole], writer)?;
            pending.drain(..whole);
        }
        pad(&mut pending);
        emit(&pending, writer)?;
    }
    debug_assert_eq!(written, layout.checksum);
    writer.write_all(&sum.to_le_bytes())?;
    written += 8;
    writer.flush()?;
    Ok(written)
}

/// The binary `.csd` of `scene` in memory (tests and small scenes).
pub fn write_binary_csd(scene: &Scene, directory: Option<&Path>) -> Vec<u8> {
    let mut out = Vec::new();
    // Writing to a `Vec` cannot fail, nor can a scene in memory be too large.
    let _ = write_binary_csd_to(scene, directory, &mut out);
    out
}

/// Where the reader takes bytes from: a file (read where asked, never
/// whole) or bytes in memory.
trait Source: Sync {
    fn size(&self) -> io::Result<u64>;
    fn read_at(&self, offset: u64, buffer: &mut [u8]) -> io::Result<()>;
}

impl Source for File {
    fn size(&self) -> io::Result<u64> {
        Ok(self.metadata()?.len())
    }

    fn read_at(&self, offset: u64, buffer: &mut [u8]) -> io::Result<()> {
        self.read_exact_at(buffer, offset)
    }
}

impl Source for [u8] {
    fn size(&self) -> io::Result<u64> {
        Ok(self.len() as u64)
    }

    fn read_at(&self, offset: u64, buffer: &mut [u8]) -> io::Result<()> {
        let start = usize::try_from(offset).unwrap_or(usize::MAX);
        match self.get(start..).and_then(|rest| rest.get(..buffer.len())) {
            Some(bytes) => {
                buffer.copy_from_slice(bytes);
                Ok(())
            }
            None => Err(io::ErrorKind::UnexpectedEof.into()),
        }
    }
}

/// Reads a binary `.csd` from memory; as [`read_binary_csd_file`].
pub fn read_binary_csd(
    bytes: &[u8],
    display: &str,
    directory: Option<&Path>,
) -> Result<Scene, CsdError> {
    match read_from(bytes, display, directory) {
        Ok(scene) => Ok(scene),
        Err(CsdFileError::Csd(error)) => Err(error),
        // The size was checked against the counts: memory cannot run short.
        Err(other) => Err(Checker {
            display,
            place: Place::Line(0),
        }
        .error(format!("cannot be read: {other:?}"))),
    }
}

/// Reads the binary `.csd` file `file`; `directory` is its folder, which
/// relative source paths start from, and `display` names it in messages.
pub fn read_binary_csd_file(
    file: &File,
    display: &str,
    directory: Option<&Path>,
) -> Result<Scene, CsdFileError> {
    read_from(file, display, directory)
}

fn word(bytes: &[u8], index: usize) -> u64 {
    let mut word = [0; 8];
    word.copy_from_slice(&bytes[index * 8..index * 8 + 8]);
    u64::from_le_bytes(word)
}

/// The double at word `index`, -0 read as +0, as the text's `0` reads.
fn number(bytes: &[u8], index: usize) -> f64 {
    f64::from_bits(word(bytes, index)) + 0.0
}

fn numbers<const N: usize>(bytes: &[u8], first: usize) -> [f64; N] {
    std::array::from_fn(|index| number(bytes, first + index))
}

fn half_words(bytes: &[u8]) -> (u32, u32) {
    let low = word(bytes, 0);
    (low as u32, (low >> 32) as u32)
}

/// One object's place in the tables: its first node code, primitive and
/// operator box.
#[derive(Clone, Copy, Debug)]
struct Span {
    node: usize,
    primitive: usize,
    operator: usize,
}

struct Decoder<'a> {
    display: &'a str,
    material_count: usize,
}

impl Decoder<'_> {
    fn at(&self, table: &'static str, index: usize) -> Checker<'_> {
        Checker {
            display: self.display,
            place: Place::Record { table, index },
        }
    }

    /// The primitive `index` from its record.
    fn primitive(&self, index: usize, record: &[u8]) -> Result<Primitive, CsdError> {
        let check = self.at("primitive", index);
        let (shape, material) = half_words(record);
        let shape = *Shape::ALL.get(shape as usize).ok_or_else(|| {
            check.error(format!(
                "found the shape code {shape}, expected 0 to 3 (sphere, cylinder, cone, block)"
            ))
        })?;
        let values = numbers::<24>(record, 1);
        let bounds = numbers::<6>(record, 25);
        check.primitive(
            shape,
            material as usize,
            self.material_count,
            &values,
            &bounds,
        )
    }

    /// The object at `span`: its codes (up to and with its `O`), its
    /// primitives' records and its operators' boxes.
    fn object(
        &self,
        span: Span,
        codes: &[u8],
        primitives: &[u8],
        boxes: &[u8],
    ) -> Result<CsgNode, CsdError> {
        // Most objects are one primitive: no stack for those.
        if codes == [LEAF, OBJECT] {
            let leaf =
                CsgNode::Leaf(self.primitive(span.primitive, &primitives[..PRIMITIVE_BYTES])?);
            self.at("node", span.node + 1)
                .object(&numbers::<6>(boxes, 0), &leaf)?;
            return Ok(leaf);
        }
        let mut stack: Vec<(CsgNode, usize)> = Vec::new();
        let (mut primitive, mut operator) = (0, 0);
        for (offset, &code) in codes.iter().enumerate() {
            let node = span.node + offset;
            let check = self.at("node", node);
            match code {
                LEAF => {
                    let record = &primitives[primitive * PRIMITIVE_BYTES..][..PRIMITIVE_BYTES];
                    let leaf = self.primitive(span.primitive + primitive, record)?;
                    stack.push((CsgNode::Leaf(leaf), 1));
                    primitive += 1;
                }
                OBJECT => {
                    let bounds = numbers::<6>(&boxes[operator * BOX_BYTES..], 0);
                    let (root, _) = stack.pop().unwrap_or_else(|| unreachable!());
                    check.object(&bounds, &root)?;
                    return Ok(root);
                }
                code => {
                    let operator_kind = operator_of(code).unwrap_or_else(|| unreachable!());
                    let bounds = numbers::<6>(&boxes[operator * BOX_BYTES..], 0);
                    operator += 1;
                    let right = stack.pop().unwrap_or_else(|| unreachable!());
                    let left = stack.pop().unwrap_or_else(|| unreachable!());
                    stack.push(check.branch(operator_kind, &bounds, left, right)?);
                }
            }
        }
        unreachable!("a span ends with its O code")
    }
}

fn operator_of(code: u8) -> Option<CsgOperator> {
    match code {
        b'+' => Some(CsgOperator::Union),
        b'&' => Some(CsgOperator::Intersection),
        b'-' => Some(CsgOperator::Difference),
        _ => None,
    }
}

fn read_from<S: Source + ?Sized>(
    source: &S,
    display: &str,
    directory: Option<&Path>,
) -> Result<Scene, CsdFileError> {
    let at = |table: &'static str, index: usize| Checker {
        display,
        place: Place::Record { table, index },
    };
    let header_check = at("header", 0);
    let size = source.size()?;
    let mut header = [0u8; HEADER_BYTES];
    if size < HEADER_BYTES as u64 {
        return Err(header_check
            .error(format!(
                "the file is {size} bytes, shorter than a binary header ({HEADER_BYTES} bytes): truncated"
            ))
            .into());
    }
    source.read_at(0, &mut header)?;
    if header[..16] != BINARY_MAGIC {
        return Err(header_check
            .error("not a binary compiled scene description: expected its first 16 bytes")
            .into());
    }
    let (version, flags) = half_words(&header[16..]);
    if version != FORMAT_VERSION {
        return Err(header_check
            .error(format!(
                "format version {version}, but this portray reads version {FORMAT_VERSION}; recompile the scene"
            ))
            .into());
    }
    if flags != 0 {
        return Err(header_check
            .error(format!("found the flags {flags}, expected 0"))
            .into());
    }
    let (lights, materials) = half_words(&header[32..]);
    let counts = Counts {
        path_bytes: word(&header, 3),
        lights: u64::from(lights),
        materials: u64::from(materials),
        nodes: word(&header, 5),
        primitives: word(&header, 6),
        boxes: word(&header, 7),
    };
    let layout = match counts.layout() {
        Some(layout) if layout.size == size => layout,
        _ => {
            return Err(header_check
                .error(format!(
                    "the file is {size} bytes, but its header's counts ({} path bytes, {} lights, {} materials, {} nodes, {} primitives, {} boxes) need {}: truncated or damaged",
                    counts.path_bytes,
                    counts.lights,
                    counts.materials,
                    counts.nodes,
                    counts.primitives,
                    counts.boxes,
                    counts.layout().map_or_else(|| "more than 2^64".to_string(), |layout| layout.size.to_string())
                ))
                .into())
        }
    };
    // From here on every count is bounded by the file's size.
    let mut stored = [0u8; 8];
    source.read_at(layout.checksum, &mut stored)?;
    let stored = u64::from_le_bytes(stored);
    let mut head = vec![0u8; (layout.nodes - HEADER_BYTES as u64) as usize];
    source.read_at(HEADER_BYTES as u64, &mut head)?;
    let mut codes = vec![0u8; (layout.primitives - layout.nodes) as usize];
    source.read_at(layout.nodes, &mut codes)?;
    let head_sum = checksum(0, &header)
        .wrapping_add(checksum(HEADER_BYTES as u64 / 8, &head))
        .wrapping_add(checksum(layout.nodes / 8, &codes));

    // A problem found in a damaged file is named as damage, not as what
    // the damage happens to break.
    let refuse = |error: CsdError| -> CsdFileError {
        match damaged_between(source, 0, layout.checksum) {
            Ok(sum) if sum != stored => damage(display, sum, stored).into(),
            Ok(_) => error.into(),
            Err(failure) => failure.into(),
        }
    };

    let scene_head = match read_head(&head, &layout, &counts, display, directory) {
        Ok(head) => head,
        Err(error) => return Err(refuse(error)),
    };
    let object_count = match structure(&codes, &counts, display) {
        Ok(count) => count,
        Err(error) => return Err(refuse(error)),
    };

    codes.truncate(counts.nodes as usize);

    let decoder = Decoder {
        display,
        material_count: scene_head.materials.len(),
    };
    let mut objects: Vec<CsgNode> = Vec::with_capacity(object_count);
    let mut sum = head_sum;
    // Each round's bytes are read while the round before is decoded.
    let mut round = Round::default();
    round.plan(&codes, (0, 0, 0));
    round.read(source, &layout)?;
    let mut next = Round::default();
    loop {
        let more = round.end.0 < codes.len();
        if more {
            next.plan(&codes, round.end);
        }
        let (read, (round_sum, failure)) = std::thread::scope(|scope| {
            let reader = more.then(|| scope.spawn(|| next.read(source, &layout)));
            let decoded = round.decode(&decoder, &codes, &layout, &mut objects);
            let read = reader.map(|reader| {
                reader
                    .join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            });
            (read, decoded)
        });
        sum = sum.wrapping_add(round_sum);
        if let Some(error) = failure {
            return Err(refuse(error));
        }
        match read {
            Some(result) => result?,
            None => break,
        }
        std::mem::swap(&mut round, &mut next);
    }
    if sum != stored {
        return Err(damage(display, sum, stored).into());
    }
    Ok(Scene {
        objects,
        ..scene_head
    })
}

/// Whole objects read and decoded together, until they hold enough
/// primitives: their spans, and their primitives' and boxes' bytes.
#[derive(Default)]
struct Round {
    spans: Vec<Span>,
    /// The node code after each object's `O`.
    ends: Vec<usize>,
    /// The node, primitive and box the round starts at, and those after it.
    start: (usize, usize, usize),
    end: (usize, usize, usize),
    primitive_bytes: Vec<u8>,
    box_bytes: Vec<u8>,
}

impl Round {
    /// The objects from `start` (node, primitive, box), in `codes` whose
    /// structure has been checked.
    fn plan(&mut self, codes: &[u8], start: (usize, usize, usize)) {
        self.spans.clear();
        self.ends.clear();
        self.start = start;
        let (mut node, mut primitive, mut operator) = start;
        while node < codes.len() && primitive - start.1 < PRIMITIVES_A_ROUND {
            self.spans.push(Span {
                node,
                primitive,
                operator,
            });
            loop {
                let code = codes[node];
                node += 1;
                match code {
                    LEAF => primitive += 1,
                    OBJECT => {
                        operator += 1;
                        break;
                    }
                    _ => operator += 1,
                }
            }
            self.ends.push(node);
        }
        self.end = (node, primitive, operator);
    }

    fn primitive_offset(&self, layout: &Layout) -> u64 {
        layout.primitives + (self.start.1 * PRIMITIVE_BYTES) as u64
    }

    fn box_offset(&self, layout: &Layout) -> u64 {
        layout.boxes + (self.start.2 * BOX_BYTES) as u64
    }

    fn read<S: Source + ?Sized>(&mut self, source: &S, layout: &Layout) -> io::Result<()> {
        let primitives = self.end.1 - self.start.1;
        self.primitive_bytes.resize(primitives * PRIMITIVE_BYTES, 0);
        source.read_at(self.primitive_offset(layout), &mut self.primitive_bytes)?;
        let boxes = self.end.2 - self.start.2;
        self.box_bytes.resize(boxes * BOX_BYTES, 0);
        source.read_at(self.box_offset(layout), &mut self.box_bytes)
    }

    /// Decodes and checks the round's objects onto `objects` on every
    /// thread; the checksum of its bytes, and the first problem.
    fn decode(
        &self,
        decoder: &Decoder<'_>,
        codes: &[u8],
        layout: &Layout,
        objects: &mut Vec<CsgNode>,
    ) -> (u64, Option<CsdError>) {
        let round_sum = || {
            parallel_checksum(self.primitive_offset(layout) / 8, &self.primitive_bytes)
                .wrapping_add(parallel_checksum(
                    self.box_offset(layout) / 8,
                    &self.box_bytes,
                ))
        };
        let decode = |index: usize| {
            let span = self.spans[index];
            decoder.object(
                span,
                &codes[span.node..self.ends[index]],
                &self.primitive_bytes[(span.primitive - self.start.1) * PRIMITIVE_BYTES..],
                &self.box_bytes[(span.operator - self.start.2) * BOX_BYTES..],
            )
        };
        rayon::join(round_sum, || {
            let failure = std::sync::Mutex::new(None::<(usize, CsdError)>);
            objects.par_extend(
                (0..self.spans.len())
                    .into_par_iter()
                    .with_min_len(OBJECTS_A_TASK)
                    .map(|index| match decode(index) {
                        Ok(object) => object,
                        Err(error) => {
                            let mut first = failure.lock().unwrap_or_else(|e| e.into_inner());
                            if first.as_ref().is_none_or(|(at, _)| index < *at) {
                                *first = Some((index, error));
                            }
                            // Dropped with the rest once the error is returned.
                            CsgNode::Leaf(stand_in_for_failed_record())
                        }
                    }),
            );
            failure
                .into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .map(|(_, error)| error)
        })
    }
}

fn damage(display: &str, sum: u64, stored: u64) -> CsdError {
    Checker {
        display,
        place: Place::Record {
            table: "header",
            index: 0,
        },
    }
    .error(format!(
        "the checksum of the file's bytes is {sum:#018x}, but the file says {stored:#018x}: the file is damaged; recompile the scene"
    ))
}

/// The checksum of the bytes from `start` to `end`.
fn damaged_between<S: Source + ?Sized>(source: &S, start: u64, end: u64) -> io::Result<u64> {
    let mut sum = 0u64;
    let mut buffer = vec![0u8; 1 << 22];
    let mut offset = start;
    while offset < end {
        let length = (end - offset).min(buffer.len() as u64) as usize;
        source.read_at(offset, &mut buffer[..length])?;
        sum = sum.wrapping_add(parallel_checksum(offset / 8, &buffer[..length]));
        offset += length as u64;
    }
    Ok(sum)
}

/// What a record that failed to decode yields in the parallel decode, so
/// that the other records keep their places; the whole load then fails
/// with the first record's error, and this value is never read.
fn stand_in_for_failed_record() -> Primitive {
    Primitive {
        shape: Shape::Sphere,
        material: 0,
        world_from_object: crate::geometry::Affine3::IDENTITY,
        object_from_world: crate::geometry::Affine3::IDENTITY,
        bounds: Bounds3::EMPTY,
    }
}

/// Checks the CSG table's stack discipline and depths, and that its codes
/// use exactly the primitives and boxes the header counts; the number of
/// objects.
fn structure(codes: &[u8], counts: &Counts, display: &str) -> Result<usize, CsdError> {
    let at = |index: usize| Checker {
        display,
        place: Place::Record {
            table: "node",
            index,
        },
    };
    let nodes = counts.nodes as usize;
    let mut depths: Vec<usize> = Vec::new();
    let (mut primitives, mut boxes, mut objects) = (0u64, 0u64, 0usize);
    for (index, &code) in codes[..nodes].iter().enumerate() {
        match code {
            LEAF => {
                primitives += 1;
                depths.push(1);
            }
            OBJECT => {
                boxes += 1;
                if depths.len() != 1 {
                    return Err(at(index).error(format!(
                        "an object needs exactly one finished CSG tree before it, found {}",
                        depths.len()
                    )));
                }
                depths.clear();
                objects += 1;
            }
            code => {
                let Some(operator) = operator_of(code) else {
                    return Err(at(index).error(format!(
                        "found the node code {code:#04x}, expected one of P + & - O"
                    )));
                };
                boxes += 1;
                let (Some(right), Some(left)) = (depths.pop(), depths.pop()) else {
                    return Err(at(index).error(format!(
                        "the operator '{}' needs two operands before it",
                        operator.symbol()
                    )));
                };
                let depth = 1 + left.max(right);
                if depth > MAX_CSG_DEPTH {
                    return Err(at(index).error(format!("this operator makes a CSG tree {depth} levels deep; expected at most {MAX_CSG_DEPTH}, as the compiler allows")));
                }
                depths.push(depth);
            }
        }
    }
    if !depths.is_empty() {
        return Err(at(nodes).error(format!(
            "the table ends with {} CSG node(s) not closed by an O code",
            depths.len()
        )));
    }
    if codes[nodes..].iter().any(|&byte| byte != 0) {
        return Err(at(nodes).error("the padding after the last node code is not zero"));
    }
    if primitives != counts.primitives || boxes != counts.boxes {
        return Err(at(nodes).error(format!(
            "the nodes use {primitives} primitives and {boxes} boxes, but the header counts {} and {}",
            counts.primitives, counts.boxes
        )));
    }
    Ok(objects)
}

/// The scene without its objects, from the bytes between the header and
/// the node codes.
fn read_head(
    head: &[u8],
    layout: &Layout,
    counts: &Counts,
    display: &str,
    directory: Option<&Path>,
) -> Result<Scene, CsdError> {
    let at = |table: &'static str, index: usize| Checker {
        display,
        place: Place::Record { table, index },
    };
    let base = HEADER_BYTES;
    let section = |from: u64, to: u64| &head[from as usize - base..to as usize - base];

    // Paths.
    let mut paths = section(layout.paths, layout.paths + counts.path_bytes);
    let mut source = None;
    let mut includes = Vec::new();
    let mut index = 0;
    while !paths.is_empty() {
        let check = at("path", index);
        if paths.len() < 8 {
            return Err(check.error("a path entry is cut short"));
        }
        let (kind, length) = half_words(paths);
        let length = length as usize;
        let Some(text) = paths.get(8..8 + length) else {
            return Err(check.error(format!(
                "a path of {length} bytes runs past the end of the paths"
            )));
        };
        let text =
            std::str::from_utf8(text).map_err(|_| check.error("the path is not UTF-8 text"))?;
        let entry = padded(8 + length as u64).unwrap_or(u64::MAX) as usize;
        let Some(padding) = paths.get(8 + length..entry) else {
            return Err(check.error("a path's padding runs past the end of the paths"));
        };
        if padding.iter().any(|&byte| byte != 0) {
            return Err(check.error("the padding after a path is not zero"));
        }
        match kind {
            0 if source.is_some() => {
                return Err(check.error("a second source path, expected at most one"))
            }
            0 if !includes.is_empty() => {
                return Err(check.error("the source path after include paths, expected it first"))
            }
            0 => source = Some(check.path(text, directory)?),
            1 => includes.push(check.path(text, directory)?),
            other => {
                return Err(check.error(format!(
                    "found the path kind {other}, expected 0 (source) or 1 (include)"
                )))
            }
        }
        paths = &paths[entry..];
        index += 1;
    }
    let padding = section(layout.paths + counts.path_bytes, layout.globals);
    if padding.iter().any(|&byte| byte != 0) {
        return Err(at("path", index).error("the padding after the paths is not zero"));
    }

    // The camera, the lens, the ambient light, the background and fog.
    let globals = section(layout.globals, layout.lights);
    let mut camera = at("camera", 0).camera(&numbers::<7>(globals, 0))?;
    let lens = numbers::<4>(globals, 8);
    match word(globals, 7) {
        0 if lens.iter().all(|value| value.to_bits() == 0) => {}
        1 => camera.lens = Some(at("lens", 0).lens(&camera, &lens)?),
        flag => {
            return Err(at("lens", 0).error(format!(
                "found the lens flag {flag} and its numbers, expected 0 (a pinhole, with zeros) or 1 (a thin lens)"
            )))
        }
    }
    let ambient = at("ambient", 0).ambient(&numbers::<4>(globals, 12))?;
    let background = at("background", 0).background(&numbers::<3>(globals, 16))?;
    let fog = match word(globals, 19) {
        0 if word(globals, 20) == 0 => None,
        1 => Some(at("fog", 0).fog(number(globals, 20))?),
        flag => {
            return Err(at("fog", 0).error(format!(
                "found the fog flag {flag} and distance {}, expected 0 (no fog, distance 0) or 1",
                number(globals, 20)
            )))
        }
    };

    // Lights.
    let records = section(layout.lights, layout.materials);
    let mut lights = Vec::with_capacity(counts.lights as usize);
    for (index, record) in records.chunks_exact(LIGHT_BYTES).enumerate() {
        let check = at("light", index);
        let (kind, fill) = half_words(record);
        let kind = match kind {
            0 => LightWord::Point,
            1 => LightWord::Beam,
            2 => LightWord::Spot,
            3 => LightWord::Sphere,
            4 => LightWord::Rectangle,
            other => {
                return Err(check.error(format!(
                    "found the light type {other}, expected 0 (point), 1 (beam), 2 (spot), 3 (sphere) or 4 (rectangle)"
                )))
            }
        };
        let fill = flag(&check, fill)?;
        let values = numbers::<12>(record, 1);
        let used = kind.numbers();
        if values[used..].iter().any(|value| value.to_bits() != 0) {
            return Err(check.error(format!(
                "a {} light uses {used} numbers; expected the rest zero",
                kind.name()
            )));
        }
        lights.push(check.light(kind, fill, &values[..used])?);
    }

    // Materials.
    let records = section(layout.materials, layout.nodes);
    let mut materials = Vec::with_capacity(counts.materials as usize);
    for (index, record) in records.chunks_exact(MATERIAL_BYTES).enumerate() {
        let check = at("material", index);
        let (kind, flags) = half_words(record);
        let transparent = match kind {
            0 => false,
            1 => true,
            other => {
                return Err(check.error(format!(
                    "found the material type {other}, expected 0 (opaque) or 1 (transparent)"
                )))
            }
        };
        if flags > 3 {
            return Err(check.error(format!(
                "found the material flags {flags}, expected bit 0 (pure) and bit 1 (glossy) only"
            )));
        }
        let (pure, glossy) = (flags & 1 == 1, flags & 2 == 2);
        let values = numbers::<8>(record, 1);
        let used = if transparent { 8 } else { 6 };
        if values[used..].iter().any(|value| value.to_bits() != 0) {
            return Err(check.error(
                "an opaque material has no half-distance or refractive index; expected zeros",
            ));
        }
        let head = [values[0], values[1], values[2]];
        materials.push(check.material(transparent, &head, pure, &values[3..used], glossy)?);
    }

    Ok(Scene {
        camera,
        ambient,
        background,
        fog,
        lights,
        materials,
        objects: Vec::new(),
        source,
        includes,
    })
}

fn flag(check: &Checker<'_>, value: u32) -> Result<bool, CsdError> {
    match value {
        0 => Ok(false),
        1 => Ok(true),
        other => Err(check.error(format!("found the flag {other}, expected 0 or 1"))),
    }
}

/// Whether `bytes` (a file's first bytes) start a binary `.csd`.
pub fn is_binary(bytes: &[u8]) -> bool {
    bytes.starts_with(&BINARY_MAGIC)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checksums_add_up_in_parts() {
        let bytes: Vec<u8> = (0..1u32 << 18).map(|index| (index * 7 + 3) as u8).collect();
        let whole = checksum(5, &bytes);
        assert_eq!(parallel_checksum(5, &bytes), whole);
        let (left, right) = bytes.split_at(8 * 1000);
        assert_eq!(checksum(5, left).wrapping_add(checksum(1005, right)), whole);
        let mut changed = bytes.clone();
        changed[12345] ^= 1;
        assert_ne!(checksum(5, &changed), whole);
    }

    #[test]
    fn a_layout_past_2_to_the_64_is_none() {
        let counts = Counts {
            path_bytes: 0,
            lights: 0,
            materials: 0,
            nodes: 2,
            primitives: u64::MAX / 100,
            boxes: 1,
        };
        assert!(counts.layout().is_none());
    }
}

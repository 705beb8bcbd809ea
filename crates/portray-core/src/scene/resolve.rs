//! Semantic analysis: statements of a file and its includes become a
//! resolved `Scene`. Classes are expanded, attributes resolved with their
//! defaults, transforms composed and inverted, bounds computed.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::ast::{
    Attribute, ColorSyntax, Instance, LightKindSyntax, LightSyntax, Number, PointSyntax, Solid,
    Span, Statement,
};
use super::color::{diffuse_of_specular, hsv_to_rgb, roughness_of_word, specular_of_word, HueName};
use super::error::{SceneError, SourceLocation};
use super::limits::{
    placement_problem, representable, representable_intensity, representable_lens,
    representable_size, separated, short, INTENSITY_LIMIT, MAGNITUDE_LIMIT, SMALLEST_SEPARATION,
};
use super::model::{
    Ambient, Camera, Color, CsgNode, CsgOperator, Fog, Lens, Light, LightKind, Material, Primitive,
    Scene, Shape, Transparency, SMOOTHEST_ROUGHNESS,
};
use super::parse::{parse_statements_into, StatementSink};
use super::source::{ReadProblem, SourceFile};
use super::time::{Sequence, TimeContext};
use crate::geometry::{Affine3, Vector3};

/// Includes may nest four deep below the main file (report 5.3.1).
pub const MAX_INCLUDE_DEPTH: usize = 4;
/// Class names compare on their first ten characters (report 5.1.1).
pub const SIGNIFICANT_NAME_CHARACTERS: usize = 10;

pub const DEFAULT_CAMERA: [f64; 3] = [0.0, 0.0, 5000.0];
pub const DEFAULT_TARGET: [f64; 3] = [0.0, 0.0, 0.0];
pub const DEFAULT_FOCAL_LENGTH: f64 = 50.0;
pub const DEFAULT_AMBIENT_INTENSITY: f64 = 0.30;

/// Compiles the scene file at `path`; `display` is how messages name it.
/// Time functions are evaluated at 0 s, the time of frame 1.
pub fn compile_file(path: &Path, display: &str) -> Result<Scene, SceneError> {
    compile_file_at(path, display, 0.0).map(|compiled| compiled.scene)
}

/// Compiles scene text held in memory; includes resolve from `directory`.
/// Time functions are evaluated at 0 s, the time of frame 1.
pub fn compile_text(text: &str, display: &str, directory: &Path) -> Result<Scene, SceneError> {
    compile_text_at(text, display, directory, 0.0).map(|compiled| compiled.scene)
}

/// A scene resolved at one time, with what it says of time.
#[derive(Clone, Debug)]
pub struct Compiled {
    /// The scene, its time functions evaluated at the time asked for.
    pub scene: Scene,
    /// The `sequence` statement's frames, rate and shutter, if it has one.
    pub sequence: Option<Sequence>,
    /// Whether any number or point of it is a function of time.
    pub animated: bool,
}

/// [`compile_file`] at `seconds` from the start of the sequence.
pub fn compile_file_at(path: &Path, display: &str, seconds: f64) -> Result<Compiled, SceneError> {
    let source = SourceFile::read(path, display)
        .map_err(|problem| read_error(display, &problem, "scene file"))?;
    let mut resolver = Resolver {
        main_source: source.canonical.clone(),
        time: std::sync::Arc::new(TimeContext::at(seconds)),
        ..Resolver::default()
    };
    resolver.resolve_file(&source, &mut Vec::new())?;
    resolver.finish_compiled(&source)
}

/// [`compile_text`] at `seconds` from the start of the sequence.
pub fn compile_text_at(
    text: &str,
    display: &str,
    directory: &Path,
    seconds: f64,
) -> Result<Compiled, SceneError> {
    let source = SourceFile::from_text(display, directory, text.to_string());
    let mut resolver = Resolver {
        time: std::sync::Arc::new(TimeContext::at(seconds)),
        ..Resolver::default()
    };
    resolver.resolve_file(&source, &mut Vec::new())?;
    resolver.finish_compiled(&source)
}

/// Compiles frame `frame` (from 1) of the scene file at `path`: at the
/// frame's time under `sequence`, or under the scene's own `sequence`
/// statement when `sequence` is `None` (a scene without one is a single
/// frame at 24 frames a second). An error is the one compiling at that
/// time gives, its message naming the frame and time.
pub fn compile_file_frame(
    path: &Path,
    display: &str,
    frame: u32,
    sequence: Option<Sequence>,
) -> Result<Compiled, SceneError> {
    let first = compile_file_at(path, display, 0.0)?;
    let sequence = sequence.or(first.sequence).unwrap_or(SINGLE_FRAME);
    if frame < 1 || frame > sequence.frames {
        return Err(SceneError::new(
            SourceLocation {
                file: display.to_string(),
                line: 0,
                column: 0,
            },
            format!(
                "found frame {frame}, expected a frame from 1 to {} (the sequence's length)",
                sequence.frames
            ),
        ));
    }
    if frame == 1 || !first.animated {
        return Ok(first);
    }
    let seconds = sequence.frame_time(frame);
    compile_file_at(path, display, seconds).map_err(|error| at_frame(error, frame, seconds))
}

/// Compiles every frame of the scene file at `path` (under `sequence`,
/// or the scene's own), so that a value out of range at any frame is
/// found before rendering; gives frame 1's compilation.
pub fn check_file_frames(
    path: &Path,
    display: &str,
    sequence: Option<Sequence>,
) -> Result<Compiled, SceneError> {
    let first = compile_file_at(path, display, 0.0)?;
    let sequence = sequence.or(first.sequence).unwrap_or(SINGLE_FRAME);
    if first.animated {
        for frame in 2..=sequence.frames {
            let seconds = sequence.frame_time(frame);
            compile_file_at(path, display, seconds)
                .map_err(|error| at_frame(error, frame, seconds))?;
        }
    }
    Ok(first)
}

/// The sequence of a scene with no `sequence` statement: one frame.
pub const SINGLE_FRAME: Sequence = Sequence {
    frames: 1,
    rate: 24.0,
    shutter_degrees: super::time::DEFAULT_SHUTTER_DEGREES,
};

/// `error`, its message saying at which frame it arose.
fn at_frame(error: SceneError, frame: u32, seconds: f64) -> SceneError {
    SceneError {
        message: format!(
            "{} (at frame {frame}, t = {} s)",
            error.message,
            short(seconds)
        ),
        ..error
    }
}

/// The error for a file that cannot be read: located at the bad byte when
/// the file is not text, at the file as a whole (line 0) otherwise.
fn read_error(display: &str, problem: &ReadProblem, what: &str) -> SceneError {
    match problem {
        ReadProblem::Io(error) => SceneError::new(
            SourceLocation { file: display.to_string(), line: 0, column: 0 },
            format!("cannot read the {what}: {}", io_reason(error)),
        ),
        ReadProblem::NotAFile(reason) => SceneError::new(
            SourceLocation { file: display.to_string(), line: 0, column: 0 },
            format!("cannot read the {what}: {reason}"),
        ),
        ReadProblem::NotText { line, column, byte } => SceneError::new(
            SourceLocation { file: display.to_string(), line: *line, column: *column },
            format!(
                "found the byte 0x{byte:02X}, which is not UTF-8 text; expected a scene description \
                 in plain text (is this a binary file?)"
            ),
        ),
    }
}

fn io_reason(error: &std::io::Error) -> String {
    match error.kind() {
        std::io::ErrorKind::NotFound => "no such file".into(),
        std::io::ErrorKind::PermissionDenied => "permission denied".into(),
        std::io::ErrorKind::IsADirectory => "it is a directory".into(),
        _ => error.to_string(),
    }
}

/// Attributes as far as they are known; unset ones come from an enclosing
/// instance or, at the end, from the defaults.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct PartialMaterial {
    specular: Option<f64>,
    roughness: Option<f64>,
    pure: Option<bool>,
    glossy: Option<bool>,
    surface: Option<(Color, Option<Transparency>)>,
}

impl PartialMaterial {
    /// `self` (an instance's attributes) overrides `inner` (the class's).
    fn over(&self, inner: &PartialMaterial) -> PartialMaterial {
        PartialMaterial {
            specular: self.specular.or(inner.specular),
            roughness: self.roughness.or(inner.roughness),
            pure: self.pure.or(inner.pure),
            glossy: self.glossy.or(inner.glossy),
            surface: self.surface.or(inner.surface),
        }
    }

    /// Built-in primitives are smoothest, dullest, composite, opaque,
    /// white and not glossy.
    fn complete(&self) -> Material {
        let specular = self.specular.unwrap_or(0.0);
        let (color, transparency) = self.surface.unwrap_or((Color::WHITE, None));
        let roughness = self.roughness.unwrap_or(SMOOTHEST_ROUGHNESS);
        let material = Material {
            specular,
            diffuse: diffuse_of_specular(specular),
            roughness,
            pure: self.pure.unwrap_or(false),
            color,
            transparency,
            glossy: false,
        };
        // The smoothest take the mirror path whether glossy or not: the
        // flag is cleared so that the .csd says what is computed.
        Material {
            glossy: self.glossy.unwrap_or(false) && !material.is_mirror(),
            ..material
        }
    }
}

/// A class body: a CSG tree whose leaves are placed in the class's LCS.
#[derive(Clone, Debug)]
enum Template {
    Leaf {
        shape: Shape,
        material: PartialMaterial,
        transform: Affine3,
    },
    Branch {
        operator: CsgOperator,
        left: Box<Template>,
        right: Box<Template>,
        depth: usize,
        leaves: usize,
    },
}

/// CSG trees may be this deep (parentheses and class nesting together).
pub const MAX_CSG_DEPTH: usize = 256;
/// A scene may hold this many primitives after classes are expanded.
pub const MAX_PRIMITIVES: usize = 10_000_000;
/// One object or class may hold this many; the check comes before a class
/// is copied, so a doubling chain of classes stops before memory runs out.
pub const MAX_SOLID_PRIMITIVES: usize = 2_000_000;

impl Template {
    fn depth(&self) -> usize {
        match self {
            Template::Leaf { .. } => 1,
            Template::Branch { depth, .. } => *depth,
        }
    }

    fn leaves(&self) -> usize {
        match self {
            Template::Leaf { .. } => 1,
            Template::Branch { leaves, .. } => *leaves,
        }
    }

    fn branch(operator: CsgOperator, left: Template, right: Template) -> Template {
        let depth = 1 + left.depth().max(right.depth());
        let leaves = left.leaves().saturating_add(right.leaves());
        Template::Branch {
            operator,
            left: Box::new(left),
            right: Box::new(right),
            depth,
            leaves,
        }
    }

    /// The first leaf whose placement is beyond the tracer's limits, as
    /// [`placement_problem`] words it.
    fn placement_problem(&self) -> Option<String> {
        match self {
            Template::Leaf {
                shape, transform, ..
            } => placement_problem(
                transform,
                transform.inverse().as_ref(),
                &shape.bounds(transform),
            ),
            Template::Branch { left, right, .. } => left
                .placement_problem()
                .or_else(|| right.placement_problem()),
        }
    }

    fn instanced(&self, transform: &Affine3, material: &PartialMaterial) -> Template {
        match self {
            Template::Leaf {
                shape,
                material: inner,
                transform: local,
            } => Template::Leaf {
                shape: *shape,
                material: material.over(inner),
                transform: transform.then_after(local),
            },
            Template::Branch {
                operator,
                left,
                right,
                depth,
                leaves,
            } => Template::Branch {
                operator: *operator,
                left: Box::new(left.instanced(transform, material)),
                right: Box::new(right.instanced(transform, material)),
                depth: *depth,
                leaves: *leaves,
            },
        }
    }
}

struct ClassDefinition {
    name: String,
    location: SourceLocation,
    body: Template,
}

/// A singleton statement's value and where it was given.
type Given<T> = Option<(T, SourceLocation)>;

#[derive(Default)]
struct Resolver {
    main_source: Option<PathBuf>,
    classes: HashMap<String, ClassDefinition>,
    camera: Given<Vector3>,
    target: Given<Vector3>,
    focal_length: Given<f64>,
    aperture: Given<f64>,
    focus: Given<Vector3>,
    ambient: Given<Ambient>,
    background: Given<Color>,
    fog: Given<Fog>,
    lights: Vec<Light>,
    materials: Vec<Material>,
    material_index: HashMap<[u64; 10], usize>,
    objects: Vec<CsgNode>,
    primitive_count: usize,
    includes: Vec<PathBuf>,
    /// The time functions are evaluated at; shared with the parser.
    time: std::sync::Arc<TimeContext>,
    sequence: Given<Sequence>,
}

/// One open file of the include chain: the file and the include statement
/// that opened the next one.
struct OpenFile {
    canonical: Option<PathBuf>,
    display: String,
}

/// Resolves each statement as the parser reads it, so that a large scene's
/// syntax tree is never held whole, while every message stays the one the
/// order "parse the whole file, then resolve it statement by statement"
/// gives: a syntax error anywhere in the file comes before any other error
/// in it (a resolving error is kept until the parse ends), and from the
/// first `include` on the statements are held, so that the included file
/// is read only once this one has parsed.
struct ResolvingSink<'a> {
    resolver: &'a mut Resolver,
    source: &'a SourceFile,
    state: SinkState,
}

enum SinkState {
    Resolving,
    /// The statements from the first `include` on, to resolve after the parse.
    Held(Vec<Statement>),
    /// The first error resolving gave; the rest of the file is only parsed.
    Failed(SceneError),
}

impl StatementSink for ResolvingSink<'_> {
    fn accept(&mut self, statement: Statement) {
        match &mut self.state {
            SinkState::Resolving => {
                if matches!(statement, Statement::Include { .. }) {
                    self.state = SinkState::Held(vec![statement]);
                } else if let Err(error) = self.resolver.statement(self.source, statement) {
                    self.state = SinkState::Failed(error);
                }
            }
            SinkState::Held(statements) => statements.push(statement),
            SinkState::Failed(_) => {}
        }
    }
}

impl Resolver {
    fn resolve_file(
        &mut self,
        source: &SourceFile,
        chain: &mut Vec<(OpenFile, SourceLocation)>,
    ) -> Result<(), SceneError> {
        let time = std::sync::Arc::clone(&self.time);
        let mut sink = ResolvingSink {
            resolver: self,
            source,
            state: SinkState::Resolving,
        };
        parse_statements_into(source, &mut sink, &time)
            .map_err(|error| with_chain(error, chain))?;
        let statements = match sink.state {
            SinkState::Resolving => return Ok(()),
            SinkState::Failed(error) => return Err(with_chain(error, chain)),
            SinkState::Held(statements) => statements,
        };
        for statement in statements {
            if let Statement::Include { path, span } = &statement {
                self.include(source, path, *span, chain)?;
            } else {
                self.statement(source, statement)
                    .map_err(|error| with_chain(error, chain))?;
            }
        }
        Ok(())
    }

    fn include(
        &mut self,
        source: &SourceFile,
        path: &str,
        span: Span,
        chain: &mut Vec<(OpenFile, SourceLocation)>,
    ) -> Result<(), SceneError> {
        let here = source.location_of(span);
        let fail = |message: String, chain: &Vec<(OpenFile, SourceLocation)>| {
            with_chain(SceneError::new(here.clone(), message), chain)
        };
        if let Some(bad) = path.chars().find(|character| character.is_control()) {
            return Err(fail(
                format!("the include file name contains U+{:04X}, a control character; expected a file name without control characters", bad as u32),
                chain,
            ));
        }
        if path.is_empty() {
            return Err(fail(
                "found an empty include file name, expected a file name".into(),
                chain,
            ));
        }
        let relative = Path::new(path);
        let full = source.directory.join(relative);
        let display = display_path(source, relative);
        let mut names: Vec<String> = chain.iter().map(|(file, _)| file.display.clone()).collect();
        names.push(source.display.clone());
        names.push(display.clone());
        if chain.len() + 1 > MAX_INCLUDE_DEPTH {
            return Err(fail(
                format!(
                    "includes nest too deep: at most {MAX_INCLUDE_DEPTH} levels below the main file, \
                     and this would be level {} ({})",
                    chain.len() + 1,
                    names.join(" -> ")
                ),
                chain,
            ));
        }
        let canonical = std::fs::canonicalize(&full).ok();
        let open_files = chain
            .iter()
            .map(|(file, _)| &file.canonical)
            .chain(std::iter::once(&source.canonical));
        if canonical.is_some() && open_files.into_iter().any(|open| *open == canonical) {
            return Err(fail(
                format!("include cycle: {}", names.join(" -> ")),
                chain,
            ));
        }
        let included = SourceFile::read(&full, &display).map_err(|problem| match problem {
            ReadProblem::Io(error) => fail(
                format!(
                    "cannot read the include file \"{path}\" (looked for {}): {}",
                    full.display(),
                    io_reason(&error)
                ),
                chain,
            ),
            not_text => {
                let mut error = read_error(&display, &not_text, "include file");
                error.included_from = std::iter::once(here.clone())
                    .chain(chain.iter().rev().map(|(_, location)| location.clone()))
                    .collect();
                error
            }
        })?;
        if let Some(canonical) = &included.canonical {
            if !self.includes.contains(canonical) && Some(canonical) != self.main_source.as_ref() {
                self.includes.push(canonical.clone());
            }
        }
        chain.push((
            OpenFile {
                canonical: source.canonical.clone(),
                display: source.display.clone(),
            },
            here,
        ));
        let result = self.resolve_file(&included, chain);
        chain.pop();
        result
    }

    fn statement(&mut self, source: &SourceFile, statement: Statement) -> Result<(), SceneError> {
        match statement {
            Statement::Include { .. } => Ok(()),
            Statement::Background { color, span } => {
                let color = self.color(source, &color, false)?;
                set_once(
                    &mut self.background,
                    color,
                    source.location_of(span),
                    "background",
                )
            }
            Statement::Target { point, span } => {
                let target = bounded_point(source, &point, "the target")?;
                set_once(&mut self.target, target, source.location_of(span), "target")
            }
            Statement::Camera { point, span } => {
                let camera = bounded_point(source, &point, "the camera")?;
                set_once(&mut self.camera, camera, source.location_of(span), "camera")
            }
            Statement::FocalLength { value, span } => {
                positive(source, value, "the focal length")?;
                bounded(source, value, "the focal length")?;
                set_once(
                    &mut self.focal_length,
                    value.value,
                    source.location_of(span),
                    "focal length",
                )
            }
            Statement::Aperture { value, span } => {
                positive(source, value, "the aperture's f-number")?;
                bounded(source, value, "the aperture's f-number")?;
                set_once(
                    &mut self.aperture,
                    value.value,
                    source.location_of(span),
                    "aperture",
                )
            }
            Statement::Focus { point, span } => {
                let focus = bounded_point(source, &point, "the focus point")?;
                set_once(&mut self.focus, focus, source.location_of(span), "focus")
            }
            Statement::Ambient {
                intensity,
                color,
                span,
            } => {
                let ambient = Ambient {
                    intensity: bounded_intensity(source, intensity, "the ambient intensity")?,
                    color: self.color(source, &color, false)?,
                };
                set_once(
                    &mut self.ambient,
                    ambient,
                    source.location_of(span),
                    "ambient",
                )
            }
            Statement::Light(light) => {
                let light = self.light(source, &light)?;
                self.lights.push(light);
                Ok(())
            }
            Statement::Fog { distance, span } => {
                positive(source, distance, "the fog distance")?;
                set_once(
                    &mut self.fog,
                    Fog {
                        distance: distance.value,
                    },
                    source.location_of(span),
                    "fog",
                )
            }
            Statement::Object { solid, span } => {
                let template = self.solid(source, &solid)?;
                let total = self.primitive_count.saturating_add(template.leaves());
                if total > MAX_PRIMITIVES {
                    return Err(SceneError::new(
                        source.location_of(span),
                        format!("with this object the scene would hold {total} primitives; expected at most {MAX_PRIMITIVES}"),
                    ));
                }
                self.primitive_count = total;
                let object = self.realise(&template).ok_or_else(|| {
                    SceneError::new(
                        source.location_of(span),
                        "a primitive of this object has a transform that is singular or too large \
                         for 64-bit floats; expected scale factors and positions that keep it finite",
                    )
                })?;
                self.objects.push(object);
                Ok(())
            }
            Statement::Sequence { sequence, span } => set_once(
                &mut self.sequence,
                sequence,
                source.location_of(span),
                "sequence",
            ),
            Statement::Class { name, solid, .. } => {
                let location = source.location_of(name.span);
                let key = class_key(&name.text);
                if let Some(shape) = Shape::from_name(&key) {
                    return Err(SceneError::new(
                        location,
                        format!("found the class name '{}', which is the built-in primitive '{}'; expected a new class name", name.text, shape.name()),
                    ));
                }
                if let Some(previous) = self.classes.get(&key) {
                    return Err(SceneError::new(
                        location,
                        format!(
                            "class '{}' is already defined at {} as '{}' (class names compare on their first {SIGNIFICANT_NAME_CHARACTERS} characters, ignoring case); expected a new class name",
                            name.text, previous.location, previous.name
                        ),
                    ));
                }
                let body = self.solid(source, &solid)?;
                self.classes.insert(
                    key,
                    ClassDefinition {
                        name: name.text,
                        location,
                        body,
                    },
                );
                Ok(())
            }
        }
    }

    fn light(&self, source: &SourceFile, light: &LightSyntax) -> Result<Light, SceneError> {
        // The value of a light's colour is forced to 1 (report 5.3.7), which
        // would turn black into white: refuse it rather than surprise.
        if let ColorSyntax::Named {
            hue: (HueName::Black, span),
            ..
        } = &light.color
        {
            return Err(SceneError::new(
                source.location_of(*span),
                "found the light colour 'black', but a light's colour has its value forced to 1 and black would become white; expected another colour (use intensity 0 for a dark light)",
            ));
        }
        let color = self.color(source, &light.color, true)?;
        let intensity = bounded_intensity(source, light.intensity, "a light's intensity")?;
        let position = bounded_point(source, &light.position, "a light's position")?;
        let toward = |kind_name: &str| -> Result<Vector3, SceneError> {
            let toward = light.toward.ok_or_else(|| {
                SceneError::new(
                    source.location(light.span.end),
                    format!("a {kind_name} light needs a direction: expected 'toward (x, y, z)' after its 'at' point"),
                )
            })?;
            let point = bounded_point(source, &toward, "the point a light shines toward")?;
            if point == position {
                return Err(SceneError::new(
                    source.location_of(toward.span),
                    format!("the {kind_name} light points toward its own position; expected a 'toward' point different from 'at'"),
                ));
            }
            if !separated(point, position) {
                return Err(SceneError::new(
                    source.location_of(toward.span),
                    format!("the {kind_name} light points toward a point less than {SMALLEST_SEPARATION:e} from its position on every axis, too near to give a direction; expected a 'toward' point farther from 'at'"),
                ));
            }
            Ok(point)
        };
        let no_toward = |kind_name: &str| {
            match light.toward {
            Some(toward) => Err(SceneError::new(
                source.location_of(toward.span),
                format!("a {kind_name} light shines in all directions and takes no 'toward'; expected the end of the light statement"),
            )),
            None => Ok(()),
        }
        };
        let kind = match light.kind {
            LightKindSyntax::Point => {
                no_toward("point")?;
                LightKind::Point
            }
            LightKindSyntax::Sphere { name, radius } => {
                let word = source.slice(name);
                if !word.eq_ignore_ascii_case("sphere") {
                    let suggestion =
                        if super::parse::edit_distance(&word.to_ascii_lowercase(), "sphere") <= 2 {
                            "; did you mean 'sphere'?"
                        } else {
                            ""
                        };
                    return Err(SceneError::new(
                        source.location_of(name),
                        format!("found the light type '{word}', expected point, beam, spot(concentration, angle), sphere(radius) or rectangle(width, height){suggestion}"),
                    ));
                }
                no_toward("sphere")?;
                LightKind::Sphere {
                    radius: size(source, radius, "a sphere light's radius")?,
                }
            }
            LightKindSyntax::Rectangle { width, height } => LightKind::Rectangle {
                width: size(source, width, "a rectangle light's width")?,
                height: size(source, height, "a rectangle light's height")?,
                toward: toward("rectangle")?,
            },
            LightKindSyntax::Beam => LightKind::Beam {
                toward: toward("beam")?,
            },
            LightKindSyntax::Spot {
                concentration,
                angle,
            } => {
                if !(1.0..=89.0).contains(&angle.value) {
                    return Err(SceneError::new(
                        source.location_of(angle.span),
                        format!(
                            "found the spot angle {}, expected an angle from 1 to 89 degrees",
                            angle.value
                        ),
                    ));
                }
                LightKind::Spot {
                    toward: toward("spot")?,
                    concentration: concentration.value,
                    angle_degrees: angle.value,
                }
            }
        };
        Ok(Light {
            kind,
            fill: light.fill,
            intensity,
            color,
            position,
        })
    }

    fn color(
        &self,
        source: &SourceFile,
        color: &ColorSyntax,
        force_value_one: bool,
    ) -> Result<Color, SceneError> {
        let [hue, saturation, value] = match color {
            ColorSyntax::Hsv { components, .. } => {
                for (component, name) in components.iter().zip(["hue", "saturation", "value"]) {
                    if component.value > 1.0 {
                        return Err(SceneError::new(
                            source.location_of(component.span),
                            format!(
                                "found the {name} {}, expected a number from 0 to 1",
                                component.value
                            ),
                        ));
                    }
                }
                components.map(|component| component.value)
            }
            ColorSyntax::Named {
                value,
                saturation,
                hue: (hue, hue_span),
                ..
            } => {
                let hue_word = hue.word();
                if matches!(hue, HueName::Black | HueName::White) {
                    let modifier = value
                        .map(|(_, span)| span)
                        .or(saturation.map(|(_, span)| span));
                    if let Some(span) = modifier {
                        return Err(SceneError::new(
                            source.location_of(span),
                            format!("found '{}' before '{hue_word}', but {hue_word} takes no value or saturation name; expected '{hue_word}' alone", source.slice(span)),
                        ));
                    }
                }
                if *hue == HueName::Gray {
                    if let Some((_, span)) = saturation {
                        return Err(SceneError::new(
                            source.location_of(*span),
                            format!("found the saturation name '{}' before 'gray', but gray has no saturation; expected a value name or 'gray' alone", source.slice(*span)),
                        ));
                    }
                }
                let _ = hue_span;
                hue.hsv(
                    value.map(|(name, _)| name),
                    saturation.map(|(name, _)| name),
                )
            }
        };
        let value = if force_value_one { 1.0 } else { value };
        Ok(hsv_to_rgb(hue, saturation, value))
    }

    fn solid(&self, source: &SourceFile, solid: &Solid) -> Result<Template, SceneError> {
        match solid {
            Solid::Instance(instance) => self.instance(source, instance),
            Solid::Binary {
                operator,
                left,
                right,
            } => {
                let location = || source.location_of(first_instance_span(left));
                // Count before copying any class: a doubling chain of classes
                // must fail here, not after filling the memory.
                let estimated = self
                    .count_leaves(left)
                    .saturating_add(self.count_leaves(right));
                if estimated > MAX_SOLID_PRIMITIVES {
                    return Err(SceneError::new(
                        location(),
                        format!("this CSG expression expands to {estimated} primitives; expected at most {MAX_SOLID_PRIMITIVES} in one object or class"),
                    ));
                }
                let template = Template::branch(
                    *operator,
                    self.solid(source, left)?,
                    self.solid(source, right)?,
                );
                if template.depth() > MAX_CSG_DEPTH {
                    return Err(SceneError::new(
                        location(),
                        format!("this CSG expression, with its classes expanded, is {} levels deep; expected at most {MAX_CSG_DEPTH}", template.depth()),
                    ));
                }
                if template.leaves() > MAX_SOLID_PRIMITIVES {
                    return Err(SceneError::new(
                        location(),
                        format!("this CSG expression expands to {} primitives; expected at most {MAX_SOLID_PRIMITIVES} in one object or class", template.leaves()),
                    ));
                }
                Ok(template)
            }
        }
    }

    /// The primitives `solid` will expand to (unknown classes count 1; they
    /// are reported when the solid is built).
    fn count_leaves(&self, solid: &Solid) -> usize {
        match solid {
            Solid::Instance(instance) => self
                .classes
                .get(&class_key(&instance.class.text))
                .map_or(1, |class| class.body.leaves()),
            Solid::Binary { left, right, .. } => self
                .count_leaves(left)
                .saturating_add(self.count_leaves(right)),
        }
    }

    fn instance(&self, source: &SourceFile, instance: &Instance) -> Result<Template, SceneError> {
        let material = self.attributes(source, &instance.attributes)?;
        let scale = match &instance.scale {
            Some(scale) => {
                for number in &scale.coordinates {
                    positive(source, *number, "a scale factor")?;
                }
                bounded_point(source, scale, "a scale factor")?
            }
            None => Vector3::new(1.0, 1.0, 1.0),
        };
        // Angles need no limit: each is reduced to [0, 360) first.
        let rotate = instance
            .rotate
            .as_ref()
            .map_or(Vector3::ZERO, |rotate: &PointSyntax| {
                Vector3::from_array(rotate.values())
            });
        let at = bounded_point(source, &instance.at, "a position")?;
        let transform = Affine3::instance(at, scale, rotate);
        // Where a placement beyond the limits is reported: its scale, which
        // is what usually takes it there.
        let placement_error = |problem: String| {
            let span = instance.scale.map_or(instance.at.span, |scale| scale.span);
            SceneError::new(
                source.location_of(span),
                format!("this placement {problem}"),
            )
        };
        let key = class_key(&instance.class.text);
        if let Some(shape) = Shape::from_name(&key) {
            let leaf = Template::Leaf {
                shape,
                material,
                transform,
            };
            return match leaf.placement_problem() {
                Some(problem) => Err(placement_error(problem)),
                None => Ok(leaf),
            };
        }
        match self.classes.get(&key) {
            Some(class) => {
                let placed = class.body.instanced(&transform, &material);
                match placed.placement_problem() {
                    Some(problem) => Err(placement_error(format!(
                        "of class '{}' {problem}",
                        class.name
                    ))),
                    None => Ok(placed),
                }
            }
            None => {
                let mut known: Vec<&str> = Shape::ALL.iter().map(|shape| shape.name()).collect();
                known.extend(self.classes.values().map(|class| class.name.as_str()));
                let suggestion = known
                    .iter()
                    .map(|name| (super::parse::edit_distance(&key, &class_key(name)), *name))
                    .filter(|&(distance, _)| distance <= 2)
                    .min_by_key(|&(distance, _)| distance)
                    .map(|(_, name)| format!("; did you mean '{name}'?"))
                    .unwrap_or_default();
                Err(SceneError::new(
                    source.location_of(instance.class.span),
                    format!(
                        "found the unknown class '{}', expected a built-in primitive (sphere, cylinder, cone, block) or a class defined earlier{suggestion}",
                        instance.class.text
                    ),
                ))
            }
        }
    }

    fn attributes(
        &self,
        source: &SourceFile,
        attributes: &[Attribute],
    ) -> Result<PartialMaterial, SceneError> {
        let mut material = PartialMaterial::default();
        let mut seen: Vec<&Attribute> = Vec::new();
        for attribute in attributes {
            if let Some(first) = seen
                .iter()
                .find(|earlier| earlier.kind_name() == attribute.kind_name())
            {
                let (line, column) = source.line_column(first.span().start);
                return Err(SceneError::new(
                    source.location_of(attribute.span()),
                    format!(
                        "found a second {} attribute '{}' (the first, '{}', is at line {line}, column {column}); expected each kind of attribute at most once",
                        attribute.kind_name(),
                        source.slice(attribute.span()),
                        source.slice(first.span())
                    ),
                ));
            }
            seen.push(attribute);
            match attribute {
                Attribute::Shininess { word, .. } => material.specular = specular_of_word(word),
                Attribute::Smoothness { word, .. } => material.roughness = roughness_of_word(word),
                Attribute::Pure { .. } => material.pure = Some(true),
                Attribute::Glossy { .. } => material.glossy = Some(true),
                Attribute::ColorTrans { trans, color, .. } => {
                    let transparency = match trans {
                        Some(trans) => {
                            positive(source, trans.half_distance, "the half-distance of 'trans'")?;
                            bounded(source, trans.refractive_index, "a refractive index")?;
                            if trans.refractive_index.value < 1.0 {
                                return Err(SceneError::new(
                                    source.location_of(trans.refractive_index.span),
                                    format!("found the refractive index {}, expected an index of at least 1", trans.refractive_index.value),
                                ));
                            }
                            Some(Transparency {
                                half_distance: trans.half_distance.value,
                                refractive_index: trans.refractive_index.value,
                            })
                        }
                        None => None,
                    };
                    material.surface = Some((self.color(source, color, false)?, transparency));
                }
            }
        }
        Ok(material)
    }

    /// Turns a placed template into primitives with materials and bounds;
    /// `None` if a transform cannot be inverted in f64.
    fn realise(&mut self, template: &Template) -> Option<CsgNode> {
        match template {
            Template::Leaf {
                shape,
                material,
                transform,
            } => {
                let object_from_world = transform.inverse()?;
                let bounds = shape.bounds(transform);
                if !transform.is_finite() || !bounds.min.is_finite() || !bounds.max.is_finite() {
                    return None;
                }
                let material = self.material_id(material.complete());
                Some(CsgNode::Leaf(Primitive {
                    shape: *shape,
                    material,
                    world_from_object: *transform,
                    object_from_world,
                    bounds,
                }))
            }
            Template::Branch {
                operator,
                left,
                right,
                ..
            } => {
                let left = self.realise(left)?;
                let right = self.realise(right)?;
                let bounds = operator.combine_bounds(&left.bounds(), &right.bounds());
                Some(CsgNode::Branch {
                    operator: *operator,
                    left: Box::new(left),
                    right: Box::new(right),
                    bounds,
                })
            }
        }
    }

    fn material_id(&mut self, material: Material) -> usize {
        let (half_distance, index) = material
            .transparency
            .map_or((-1.0, -1.0), |t| (t.half_distance, t.refractive_index));
        let key = [
            material.specular.to_bits(),
            material.diffuse.to_bits(),
            material.roughness.to_bits(),
            u64::from(material.pure),
            material.color.red.to_bits(),
            material.color.green.to_bits(),
            material.color.blue.to_bits(),
            half_distance.to_bits(),
            index.to_bits(),
            u64::from(material.glossy),
        ];
        *self.material_index.entry(key).or_insert_with(|| {
            self.materials.push(material);
            self.materials.len() - 1
        })
    }

    fn finish_compiled(mut self, main: &SourceFile) -> Result<Compiled, SceneError> {
        let sequence = self.sequence.take().map(|(sequence, _)| sequence);
        let animated = self.time.used();
        let scene = self.finish(main)?;
        Ok(Compiled {
            scene,
            sequence,
            animated,
        })
    }

    fn finish(self, main: &SourceFile) -> Result<Scene, SceneError> {
        let camera = self
            .camera
            .as_ref()
            .map_or(Vector3::from_array(DEFAULT_CAMERA), |(point, _)| *point);
        let target = self
            .target
            .as_ref()
            .map_or(Vector3::from_array(DEFAULT_TARGET), |(point, _)| *point);
        if !separated(camera, target) {
            // Blame the statement that made them (nearly) equal: the later one given.
            let location = match (&self.camera, &self.target) {
                (Some((_, a)), Some((_, b))) => later(a, b).clone(),
                (Some((_, location)), None) | (None, Some((_, location))) => location.clone(),
                (None, None) => main.location(0),
            };
            let message = if camera == target {
                let [x, y, z] = camera.to_array().map(short);
                format!(
                    "the camera and the target are both at ({x}, {y}, {z}), so the camera has no direction; expected a target different from the camera"
                )
            } else {
                let [a, b, c, d, e, f] =
                    [camera.x, camera.y, camera.z, target.x, target.y, target.z].map(short);
                format!(
                    "the camera at ({a}, {b}, {c}) and the target at ({d}, {e}, {f}) differ by less than {SMALLEST_SEPARATION:e} on every axis, too little to give the camera a direction; expected them farther apart"
                )
            };
            return Err(SceneError::new(location, message));
        }
        let focal_length = self
            .focal_length
            .as_ref()
            .map_or(DEFAULT_FOCAL_LENGTH, |(value, _)| *value);
        let lens = lens(camera, target, focal_length, &self.aperture, &self.focus)?;
        Ok(Scene {
            camera: Camera {
                position: camera,
                target,
                focal_length,
                lens,
            },
            ambient: self.ambient.map_or(
                Ambient {
                    intensity: DEFAULT_AMBIENT_INTENSITY,
                    color: Color::WHITE,
                },
                |(ambient, _)| ambient,
            ),
            background: self.background.map_or(Color::BLACK, |(color, _)| color),
            fog: self.fog.map(|(fog, _)| fog),
            lights: self.lights,
            materials: self.materials,
            objects: self.objects,
            source: main.canonical.clone(),
            includes: self.includes,
        })
    }
}

/// The thin lens of `aperture N` and `focus at point` (the target when not
/// given), checked against the camera.
fn lens(
    camera: Vector3,
    target: Vector3,
    focal_length: f64,
    aperture: &Given<f64>,
    focus: &Given<Vector3>,
) -> Result<Option<Lens>, SceneError> {
    let Some((f_number, aperture_location)) = aperture else {
        return match focus {
            Some((_, location)) => Err(SceneError::new(
                location.clone(),
                "found a focus statement but no aperture: focus needs an aperture (a pinhole camera is sharp at every distance); expected an 'aperture N' statement, or no focus",
            )),
            None => Ok(None),
        };
    };
    if !representable_lens(focal_length, *f_number) {
        return Err(SceneError::new(
            aperture_location.clone(),
            format!(
                "the aperture {} with the focal length {} gives a lens of radius {} (focal length / (2 N)), beyond the {MAGNITUDE_LIMIT:e} that the tracer can represent; expected an f-number of at least {}",
                short(*f_number),
                short(focal_length),
                short(focal_length / (2.0 * f_number)),
                short(focal_length / (2.0 * MAGNITUDE_LIMIT))
            ),
        ));
    }
    let (point, location) = focus
        .as_ref()
        .map_or((target, aperture_location), |(point, location)| {
            (*point, location)
        });
    // The plane of focus is parallel to the image plane, at the point's
    // distance along the view axis, which must be positive.
    if (point - camera).dot(target - camera) <= 0.0 {
        let [x, y, z] = point.to_array().map(short);
        return Err(SceneError::new(
            location.clone(),
            format!("the focus point ({x}, {y}, {z}) is level with or behind the camera, but the focus point must lie in front of the camera; expected a point farther along the view toward the target"),
        ));
    }
    Ok(Some(Lens {
        f_number: *f_number,
        focus: point,
    }))
}

/// Of two locations, the one later in reading order, approximately: the
/// same file compares by position, otherwise the second given wins.
fn later<'a>(a: &'a SourceLocation, b: &'a SourceLocation) -> &'a SourceLocation {
    if a.file == b.file && (a.line, a.column) > (b.line, b.column) {
        a
    } else {
        b
    }
}

fn set_once<T>(
    slot: &mut Given<T>,
    value: T,
    location: SourceLocation,
    statement: &str,
) -> Result<(), SceneError> {
    if let Some((_, first)) = slot {
        return Err(SceneError::new(
            location,
            format!("found a second {statement} statement (the first is at {first}); expected at most one per scene"),
        ));
    }
    *slot = Some((value, location));
    Ok(())
}

/// `number`'s value, if the tracer can represent it.
fn bounded(source: &SourceFile, number: Number, what: &str) -> Result<f64, SceneError> {
    accepted(
        source,
        number,
        what,
        representable(number.value),
        format_args!("beyond the {MAGNITUDE_LIMIT:e} that the tracer can represent (its squares and products must fit in 64-bit floats); expected a number from -{MAGNITUDE_LIMIT:e} to {MAGNITUDE_LIMIT:e}"),
    )
}

/// `point`'s coordinates, if the tracer can represent each.
fn bounded_point(
    source: &SourceFile,
    point: &PointSyntax,
    what: &str,
) -> Result<Vector3, SceneError> {
    for number in &point.coordinates {
        bounded(source, *number, what)?;
    }
    Ok(Vector3::from_array(point.values()))
}

/// `number`'s value as an intensity, if its image values fit in float32.
fn bounded_intensity(source: &SourceFile, number: Number, what: &str) -> Result<f64, SceneError> {
    accepted(
        source,
        number,
        what,
        representable_intensity(number.value),
        format_args!("beyond the {INTENSITY_LIMIT:e} that the image's 32-bit floats hold (an intensity is the image value of a white surface facing the light at unit distance); expected an intensity of at most {INTENSITY_LIMIT:e}"),
    )
}

/// `number`'s value as a light's size, if the tracer can represent it.
fn size(source: &SourceFile, number: Number, what: &str) -> Result<f64, SceneError> {
    positive(source, number, what)?;
    accepted(
        source,
        number,
        what,
        representable_size(number.value),
        format_args!("outside the sizes the tracer can represent; expected a size from {SMALLEST_SEPARATION:e} to {MAGNITUDE_LIMIT:e}"),
    )
}

/// `number`'s value, if it is greater than 0.
fn positive(source: &SourceFile, number: Number, what: &str) -> Result<f64, SceneError> {
    accepted(
        source,
        number,
        what,
        number.value > 0.0,
        format_args!("expected a number greater than 0"),
    )
}

/// `number`'s value if `acceptable`, else an error that quotes the number
/// as written, says what it is for and then `why` not.
fn accepted(
    source: &SourceFile,
    number: Number,
    what: &str,
    acceptable: bool,
    why: std::fmt::Arguments,
) -> Result<f64, SceneError> {
    if acceptable {
        Ok(number.value)
    } else {
        Err(SceneError::new(
            source.location_of(number.span),
            format!("found {} for {what}, {why}", source.slice(number.span)),
        ))
    }
}

/// The key a class name is compared by: lower case, first ten characters.
pub fn class_key(name: &str) -> String {
    name.to_ascii_lowercase()
        .chars()
        .take(SIGNIFICANT_NAME_CHARACTERS)
        .collect()
}

fn first_instance_span(solid: &Solid) -> Span {
    match solid {
        Solid::Instance(instance) => instance.span,
        Solid::Binary { left, .. } => first_instance_span(left),
    }
}

fn display_path(source: &SourceFile, relative: &Path) -> String {
    if relative.is_absolute() {
        return relative.display().to_string();
    }
    let parent = Path::new(&source.display).parent().unwrap_or(Path::new(""));
    crate::paths::lexically_normal(&parent.join(relative))
        .display()
        .to_string()
}

fn with_chain(mut error: SceneError, chain: &[(OpenFile, SourceLocation)]) -> SceneError {
    if error.included_from.is_empty() {
        error.included_from = chain
            .iter()
            .rev()
            .map(|(_, location)| location.clone())
            .collect();
    }
    error
}

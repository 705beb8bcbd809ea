//! The resolved scene: what the compiler produces and the `.csd` holds.
//! Classes are expanded, every material is complete and every primitive
//! carries its transforms and bounds.

use std::path::PathBuf;

use crate::geometry::{Affine3, Bounds3, Vector3};

/// A linear RGB colour with Rec.709 primaries (conventions, "Colours").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Color {
    pub red: f64,
    pub green: f64,
    pub blue: f64,
}

impl Color {
    pub const WHITE: Color = Color {
        red: 1.0,
        green: 1.0,
        blue: 1.0,
    };
    pub const BLACK: Color = Color {
        red: 0.0,
        green: 0.0,
        blue: 0.0,
    };

    pub fn to_array(self) -> [f64; 3] {
        [self.red, self.green, self.blue]
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: Vector3,
    pub target: Vector3,
    /// Millimetres of a 35 mm camera whose image's longer side spans 36 mm.
    pub focal_length: f64,
    /// A thin lens (`aperture`, `focus`); `None` is a pinhole.
    pub lens: Option<Lens>,
}

/// A thin lens: depth of field (`aperture N`, `focus at point`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lens {
    /// The f-number N > 0: the lens's diameter is `focal_length / N` scene
    /// units (a scene unit taken as a millimetre, as the focal length is).
    pub f_number: f64,
    /// A point on the plane of sharp focus, which is parallel to the image
    /// plane; the compiler puts the target here when `focus` is not given.
    pub focus: Vector3,
}

impl Lens {
    /// The lens's radius in scene units, `focal_length / (2 N)`.
    pub fn radius(&self, focal_length: f64) -> f64 {
        focal_length / (2.0 * self.f_number)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ambient {
    pub intensity: f64,
    pub color: Color,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fog {
    /// The distance through air that halves a ray's contrast.
    pub distance: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    Point,
    Beam {
        toward: Vector3,
    },
    Spot {
        toward: Vector3,
        concentration: f64,
        angle_degrees: f64,
    },
    /// A uniformly emitting sphere centred at the light's position: from
    /// outside, a point light of the same intensity at its centre, partly
    /// hidden (penumbrae); a point inside it gets none of its light.
    Sphere {
        radius: f64,
    },
    /// A one-sided Lambertian rectangle centred at the light's position,
    /// its normal toward `toward`: radiant intensity `I cos θ`, radiance
    /// `I / (width height)`. Its width runs along the horizontal
    /// perpendicular to the normal (GCS +X when the normal is along Y),
    /// its height along normal × width.
    Rectangle {
        toward: Vector3,
        width: f64,
        height: f64,
    },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    /// Fill lights cast no shadows.
    pub fill: bool,
    pub intensity: f64,
    pub color: Color,
    pub position: Vector3,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transparency {
    /// GCS distance that halves light travelling inside the body.
    pub half_distance: f64,
    pub refractive_index: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// K_S, the specular fraction.
    pub specular: f64,
    /// K_D, the diffuse fraction (also scales the ambient term).
    pub diffuse: f64,
    /// Beckmann slope parameter m.
    pub roughness: f64,
    /// Pure materials colour their highlights.
    pub pure: bool,
    pub color: Color,
    pub transparency: Option<Transparency>,
    /// `glossy`: a surface that is not the smoothest reflects (and, if
    /// transparent, refracts) into its Beckmann lobe, importance-sampled,
    /// instead of taking no reflected ray. The compiler clears it for the
    /// smoothest, whose mirror path it would not change.
    pub glossy: bool,
}

/// The roughness of `smoothest`, the only smoothness whose surfaces mirror
/// (the conventions file): a material property, which the scene
/// language's surface words name.
pub const SMOOTHEST_ROUGHNESS: f64 = 0.05;

impl Material {
    /// Whether the surface also gets a traced mirror reflection (`smoothest`).
    pub fn is_mirror(&self) -> bool {
        self.roughness <= SMOOTHEST_ROUGHNESS
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Shape {
    Sphere,
    Cylinder,
    Cone,
    Block,
}

impl Shape {
    pub const ALL: [Shape; 4] = [Shape::Sphere, Shape::Cylinder, Shape::Cone, Shape::Block];

    pub fn name(self) -> &'static str {
        match self {
            Shape::Sphere => "sphere",
            Shape::Cylinder => "cylinder",
            Shape::Cone => "cone",
            Shape::Block => "block",
        }
    }

    pub fn from_name(name: &str) -> Option<Shape> {
        Shape::ALL.into_iter().find(|shape| shape.name() == name)
    }

    /// The tight world box of this shape placed by `world_from_object`.
    pub fn bounds(self, world_from_object: &Affine3) -> Bounds3 {
        let origin = world_from_object.offset();
        let axis = |index| world_from_object.axis(index);
        match self {
            Shape::Sphere => {
                let (x, y, z) = (axis(0), axis(1), axis(2));
                let half = Vector3::new(
                    Vector3::new(x.x, y.x, z.x).length(),
                    Vector3::new(x.y, y.y, z.y).length(),
                    Vector3::new(x.z, y.z, z.z).length(),
                );
                Bounds3::new(origin - half, origin + half)
            }
            Shape::Cylinder => Bounds3::of_disc(origin, axis(1), axis(2)).union(&Bounds3::of_disc(
                origin + axis(0),
                axis(1),
                axis(2),
            )),
            Shape::Cone => Bounds3::from_point(origin).union(&Bounds3::of_disc(
                origin + axis(0),
                axis(1),
                axis(2),
            )),
            Shape::Block => Bounds3::of_transformed_cube(world_from_object),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    pub shape: Shape,
    /// Index into `Scene::materials`.
    pub material: usize,
    pub world_from_object: Affine3,
    pub object_from_world: Affine3,
    pub bounds: Bounds3,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CsgOperator {
    Union,
    Intersection,
    Difference,
}

impl CsgOperator {
    pub fn symbol(self) -> char {
        match self {
            CsgOperator::Union => '+',
            CsgOperator::Intersection => '&',
            CsgOperator::Difference => '-',
        }
    }

    /// The box of the combination given the children's boxes.
    pub fn combine_bounds(self, left: &Bounds3, right: &Bounds3) -> Bounds3 {
        match self {
            CsgOperator::Union => left.union(right),
            CsgOperator::Intersection => left.intersection(right),
            CsgOperator::Difference => *left,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum CsgNode {
    Leaf(Primitive),
    Branch {
        operator: CsgOperator,
        left: Box<CsgNode>,
        right: Box<CsgNode>,
        bounds: Bounds3,
    },
}

impl CsgNode {
    pub fn bounds(&self) -> Bounds3 {
        match self {
            CsgNode::Leaf(primitive) => primitive.bounds,
            CsgNode::Branch { bounds, .. } => *bounds,
        }
    }

    /// The box the compiler gives this node, worked out again from its
    /// primitives' placements: a hand-edited `.csd` may store larger ones.
    pub fn tight_bounds(&self) -> Bounds3 {
        match self {
            CsgNode::Leaf(primitive) => primitive.shape.bounds(&primitive.world_from_object),
            CsgNode::Branch {
                operator,
                left,
                right,
                ..
            } => operator.combine_bounds(&left.tight_bounds(), &right.tight_bounds()),
        }
    }

    pub fn leaf_count(&self) -> usize {
        match self {
            CsgNode::Leaf(_) => 1,
            CsgNode::Branch { left, right, .. } => left.leaf_count() + right.leaf_count(),
        }
    }

    /// The expression with shapes for leaves, e.g. `(cone + cylinder)`.
    pub fn structure(&self) -> String {
        match self {
            CsgNode::Leaf(primitive) => primitive.shape.name().to_string(),
            CsgNode::Branch {
                operator,
                left,
                right,
                ..
            } => {
                format!(
                    "({} {} {})",
                    left.structure(),
                    operator.symbol(),
                    right.structure()
                )
            }
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    pub ambient: Ambient,
    pub background: Color,
    pub fog: Option<Fog>,
    pub lights: Vec<Light>,
    pub materials: Vec<Material>,
    pub objects: Vec<CsgNode>,
    /// The main scene file, if the scene came from one.
    pub source: Option<PathBuf>,
    /// Every file included, directly or not, in the order first read.
    pub includes: Vec<PathBuf>,
}

impl Scene {
    pub fn primitive_count(&self) -> usize {
        self.objects.iter().map(CsgNode::leaf_count).sum()
    }
}

impl Scene {
    /// The same scene under a similarity `p -> translation + rotation(scale p)`,
    /// camera and lights with it: lengths (fog, half-distances) scale by
    /// `scale`, and point and spot intensities, given at distance 1, by
    /// `scale^2`, so that the image stays the same; a lens's focus point
    /// moves with the scene and its f-number divides by `scale` (its
    /// diameter, `focal_length / N` scene units, is a length), and sized
    /// lights' radii, widths and heights scale as lengths. (A rotation that
    /// tilts GCS +Y turns the camera's up and a rectangle light's width
    /// axis, which both follow +Y, differently from the scene.) `None` if
    /// a transform stops being invertible in f64.
    pub fn transformed(
        &self,
        scale: f64,
        rotation_degrees: Vector3,
        translation: Vector3,
    ) -> Option<Scene> {
        let map = Affine3::instance(
            translation,
            Vector3::new(scale, scale, scale),
            rotation_degrees,
        );
        let point = |p: Vector3| map.apply_point(p);
        fn node(tree: &CsgNode, map: &Affine3) -> Option<CsgNode> {
            Some(match tree {
                CsgNode::Leaf(primitive) => {
                    let world_from_object = map.then_after(&primitive.world_from_object);
                    let object_from_world = world_from_object.inverse()?;
                    CsgNode::Leaf(Primitive {
                        shape: primitive.shape,
                        material: primitive.material,
                        world_from_object,
                        object_from_world,
                        bounds: primitive.shape.bounds(&world_from_object),
                    })
                }
                CsgNode::Branch {
                    operator,
                    left,
                    right,
                    ..
                } => {
                    let left = node(left, map)?;
                    let right = node(right, map)?;
                    let bounds = operator.combine_bounds(&left.bounds(), &right.bounds());
                    CsgNode::Branch {
                        operator: *operator,
                        left: Box::new(left),
                        right: Box::new(right),
                        bounds,
                    }
                }
            })
        }
        let objects = self
            .objects
            .iter()
            .map(|tree| node(tree, &map))
            .collect::<Option<Vec<_>>>()?;
        let lights = self
            .lights
            .iter()
            .map(|light| {
                let (kind, intensity) = match light.kind {
                    LightKind::Point => (LightKind::Point, light.intensity * scale * scale),
                    LightKind::Beam { toward } => (
                        LightKind::Beam {
                            toward: point(toward),
                        },
                        light.intensity,
                    ),
                    LightKind::Spot {
                        toward,
                        concentration,
                        angle_degrees,
                    } => (
                        LightKind::Spot {
                            toward: point(toward),
                            concentration,
                            angle_degrees,
                        },
                        light.intensity * scale * scale,
                    ),
                    // Sized lights fall off as point lights do; their
                    // sizes are lengths.
                    LightKind::Sphere { radius } => (
                        LightKind::Sphere {
                            radius: radius * scale,
                        },
                        light.intensity * scale * scale,
                    ),
                    LightKind::Rectangle {
                        toward,
                        width,
                        height,
                    } => (
                        LightKind::Rectangle {
                            toward: point(toward),
                            width: width * scale,
                            height: height * scale,
                        },
                        light.intensity * scale * scale,
                    ),
                };
                Light {
                    kind,
                    intensity,
                    position: point(light.position),
                    ..*light
                }
            })
            .collect();
        let materials = self
            .materials
            .iter()
            .map(|material| Material {
                transparency: material.transparency.map(|t| Transparency {
                    half_distance: t.half_distance * scale,
                    ..t
                }),
                ..*material
            })
            .collect();
        Some(Scene {
            camera: Camera {
                position: point(self.camera.position),
                target: point(self.camera.target),
                // The lens's diameter is focal_length / N scene units: the
                // f-number scales inversely so that the blur stays the same.
                lens: self.camera.lens.map(|lens| Lens {
                    f_number: lens.f_number / scale,
                    focus: point(lens.focus),
                }),
                ..self.camera
            },
            fog: self.fog.map(|fog| Fog {
                distance: fog.distance * scale,
            }),
            lights,
            materials,
            objects,
            ..self.clone()
        })
    }
}

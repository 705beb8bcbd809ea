//! Materials, lights and global light in the form the integrator uses:
//! spectra per band and the derived constants.

use super::direct::LightTable;
use super::optics::index_of_normal_reflectance;
use super::sized_lights::Rectangle;
use super::spectrum::Spectrum;
use crate::geometry::Vector3;
use crate::scene::{LightKind, Material, Scene};

/// The spectral inputs of a render, made in Python from the scene's
/// colours: one row of band values per material and per light.
#[derive(Clone, Debug)]
pub struct SpectralInput {
    /// Band-integrated CIE 1931 matching functions, rows X, Y, Z, scaled so
    /// that a flat spectrum of 1 has Y = 1.
    pub xyz_weights: [Vec<f64>; 3],
    pub materials: Vec<Vec<f64>>,
    pub lights: Vec<Vec<f64>>,
    pub ambient: Vec<f64>,
    pub background: Vec<f64>,
}

impl SpectralInput {
    pub fn bands(&self) -> usize {
        self.xyz_weights[1].len()
    }
}

pub struct RenderMaterial<const N: usize> {
    pub specular: f64,
    pub diffuse: f64,
    pub roughness: f64,
    pub pure: bool,
    pub mirror: bool,
    /// Reflects (and, transparent, refracts) into its Beckmann lobe: a
    /// glossy surface that is not the smoothest.
    pub glossy: bool,
    pub color: Spectrum<N>,
    /// Cook and Torrance's effective index, per band, of the specular
    /// reflectance at normal incidence of an opaque surface: `K_S` times
    /// the colour for pure materials, else `K_S`.
    pub effective_index: Spectrum<N>,
    pub transparency: Option<Transparent>,
}

pub struct Transparent {
    pub refractive_index: f64,
    /// Attenuation per unit length, `ln 2 / half_distance`: light inside the
    /// body halves every half-distance. The body's colour filters light
    /// once as it passes into the body.
    pub absorption: f64,
}

impl<const N: usize> RenderMaterial<N> {
    pub fn new(material: &Material, color: Spectrum<N>, bands: usize) -> Self {
        let normal_reflectance = if material.pure {
            color * material.specular
        } else {
            Spectrum::from_slice(&vec![material.specular; bands])
        };
        let transparency = material.transparency.map(|transparency| Transparent {
            refractive_index: transparency.refractive_index,
            absorption: std::f64::consts::LN_2 / transparency.half_distance,
        });
        RenderMaterial {
            specular: material.specular,
            diffuse: material.diffuse,
            roughness: material.roughness,
            pure: material.pure,
            mirror: material.is_mirror(),
            glossy: material.glossy && !material.is_mirror(),
            color,
            effective_index: normal_reflectance.map(index_of_normal_reflectance),
            transparency,
        }
    }
}

pub enum LightShape {
    /// Radiates from `position`, falling off with the inverse square.
    Point,
    /// Parallel light travelling along `axis`.
    Beam,
    /// A point light limited to a cone about `axis`.
    Spot {
        cos_cutoff: f64,
        concentration: Concentration,
    },
    /// A uniformly emitting sphere about `position`.
    Sphere { radius: f64 },
    /// A one-sided Lambertian rectangle.
    Rectangle(Rectangle),
}

/// A spot's cosine power: whole powers (the usual kind) by multiplication,
/// several times cheaper than `powf`.
#[derive(Clone, Copy, Debug)]
pub enum Concentration {
    Whole(i32),
    Fractional(f64),
}

impl Concentration {
    pub fn new(exponent: f64) -> Self {
        if exponent.fract() == 0.0 && exponent.abs() <= 1024.0 {
            Concentration::Whole(exponent as i32)
        } else {
            Concentration::Fractional(exponent)
        }
    }

    /// `cos_axis` to this power.
    #[inline]
    pub fn of(self, cos_axis: f64) -> f64 {
        match self {
            Concentration::Whole(power) => cos_axis.powi(power),
            Concentration::Fractional(power) => cos_axis.powf(power),
        }
    }
}

pub struct RenderLight<const N: usize> {
    pub shape: LightShape,
    pub fill: bool,
    pub position: Vector3,
    /// Unit direction the light points (beams, spots).
    pub axis: Vector3,
    /// Intensity times the colour's spectrum.
    pub emission: Spectrum<N>,
    /// For a sphere or rectangle light, its place among them (which of the
    /// sampler's dimensions draw its points); `None` for the others.
    pub sized: Option<u32>,
}

pub struct Lighting<const N: usize> {
    pub materials: Vec<RenderMaterial<N>>,
    pub lights: Vec<RenderLight<N>>,
    /// The lights' positions and axes side by side, for [`LightGeometry`].
    ///
    /// [`LightGeometry`]: super::direct::LightGeometry
    pub table: LightTable,
    /// Ambient intensity times its colour.
    pub ambient: Spectrum<N>,
    pub background: Spectrum<N>,
    pub fog_distance: Option<f64>,
    pub xyz_weights: [Spectrum<N>; 3],
    /// How many lights have a size (spheres and rectangles).
    pub sized_lights: u32,
}

impl<const N: usize> Lighting<N> {
    pub fn new(scene: &Scene, input: &SpectralInput) -> Self {
        let bands = input.bands();
        let spectrum = |values: &[f64]| Spectrum::<N>::from_slice(values);
        let materials = scene
            .materials
            .iter()
            .zip(&input.materials)
            .map(|(material, values)| RenderMaterial::new(material, spectrum(values), bands))
            .collect();
        let mut sized = 0;
        let lights = scene
            .lights
            .iter()
            .zip(&input.lights)
            .map(|(light, values)| {
                let toward = match light.kind {
                    LightKind::Point | LightKind::Sphere { .. } => light.position,
                    LightKind::Beam { toward }
                    | LightKind::Spot { toward, .. }
                    | LightKind::Rectangle { toward, .. } => toward,
                };
                let difference = toward - light.position;
                let length = difference.length();
                let axis = if length > 0.0 {
                    difference * (1.0 / length)
                } else {
                    Vector3::new(0.0, -1.0, 0.0)
                };
                let shape = match light.kind {
                    LightKind::Point => LightShape::Point,
                    LightKind::Sphere { radius } => LightShape::Sphere { radius },
                    LightKind::Rectangle {
                        toward,
                        width,
                        height,
                    } => {
                        LightShape::Rectangle(Rectangle::new(light.position, toward, width, height))
                    }
                    LightKind::Beam { .. } => LightShape::Beam,
                    LightKind::Spot {
                        concentration,
                        angle_degrees,
                        ..
                    } => LightShape::Spot {
                        cos_cutoff: angle_degrees.to_radians().cos(),
                        concentration: Concentration::new(concentration),
                    },
                };
                let is_sized =
                    matches!(shape, LightShape::Sphere { .. } | LightShape::Rectangle(_));
                sized += u32::from(is_sized);
                RenderLight {
                    shape,
                    fill: light.fill,
                    position: light.position,
                    axis,
                    emission: spectrum(values) * light.intensity,
                    sized: is_sized.then(|| sized - 1),
                }
            })
            .collect::<Vec<RenderLight<N>>>();
        // Sized lights take the table's point-light arithmetic at their
        // centre, which the integrator then replaces by a drawn point's.
        let table = LightTable::new(lights.iter().map(|light| match light.shape {
            LightShape::Beam => (true, -light.axis, light.axis, -2.0),
            LightShape::Point | LightShape::Sphere { .. } | LightShape::Rectangle(_) => {
                (false, light.position, light.axis, -2.0)
            }
            LightShape::Spot { cos_cutoff, .. } => (false, light.position, light.axis, cos_cutoff),
        }));
        Lighting {
            materials,
            lights,
            table,
            sized_lights: sized,
            ambient: spectrum(&input.ambient) * scene.ambient.intensity,
            background: spectrum(&input.background),
            fog_distance: scene.fog.map(|fog| fog.distance),
            xyz_weights: [
                spectrum(&input.xyz_weights[0]),
                spectrum(&input.xyz_weights[1]),
                spectrum(&input.xyz_weights[2]),
            ],
        }
    }

    pub fn to_xyz(&self, spectrum: &Spectrum<N>) -> [f64; 3] {
        let dot = |weights: &Spectrum<N>| {
            weights
                .0
                .iter()
                .zip(&spectrum.0)
                .map(|(w, s)| w * s)
                .sum::<f64>()
        };
        [
            dot(&self.xyz_weights[0]),
            dot(&self.xyz_weights[1]),
            dot(&self.xyz_weights[2]),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::Concentration;

    #[test]
    fn whole_concentrations_agree_with_powf() {
        assert!(matches!(Concentration::new(25.0), Concentration::Whole(25)));
        assert!(matches!(
            Concentration::new(2.5),
            Concentration::Fractional(_)
        ));
        for power in [0.0, 1.0, 2.0, 7.0, 25.0, 60.0, 200.0, 1000.0] {
            for cos in [1.0, 0.999, 0.9, 0.5, 0.1, 1e-3] {
                let expected = f64::powf(cos, power);
                let found = Concentration::new(power).of(cos);
                assert!(
                    (found - expected).abs() <= 1e-13 * expected,
                    "{cos}^{power}: {found} against {expected}"
                );
            }
        }
    }
}

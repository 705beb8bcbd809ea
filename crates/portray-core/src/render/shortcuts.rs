//! The work the renderer leaves out because it cannot change the picture,
//! or can change it by less than the adaptive threshold. Each shortcut is
//! on by default and can be turned off, which makes the renderer do that
//! work after all (and throw away what it cannot use), so that a benchmark
//! can time what each one saves and show what it changes.

/// Which shortcuts a render takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shortcuts {
    /// Rays find objects through the bounding volume hierarchy; without
    /// it every object is tested against every ray.
    pub hierarchy: bool,
    /// A shadow ray first tries the object that last blocked the light.
    pub shadow_cache: bool,
    /// A shadow ray toward a point or spot light tests the objects its
    /// direction's cell of the light's buffer lists, not the hierarchy.
    pub light_buffer: bool,
    /// A primary ray tests the objects its image position's cell of the
    /// camera buffer lists, not the hierarchy.
    pub camera_buffer: bool,
    /// A shadow ray leaving a convex primitive on the outside of its
    /// surface does not test that primitive.
    pub convex_exit: bool,
    /// No shadow ray toward a light behind the surface.
    pub lights_behind: bool,
    /// No shadow ray toward a spot light whose cone leaves the point out.
    pub spot_cones: bool,
    /// No shadow ray toward a fill light (which casts no shadow).
    pub fill_lights: bool,
    /// Lights that together could add less than the adaptive threshold
    /// take no shadow ray (their unshadowed light is left out).
    pub faint_lights: bool,
    /// Reflected and refracted rays whose contribution could not reach the
    /// adaptive threshold are not traced.
    pub adaptive_depth: bool,
    /// Only pixels whose corners disagree are supersampled; without it,
    /// every pixel is.
    pub edges_only: bool,
    /// The rays at the middles of pixel edges are shared by the two refined
    /// pixels the edge separates.
    pub shared_edges: bool,
}

impl Shortcuts {
    /// Every shortcut's name, as `portray render --without` takes it.
    pub const NAMES: [&'static str; 12] = {
        let mut names = [""; 12];
        let mut index = 0;
        while index < names.len() {
            names[index] = FLAGS[index].0;
            index += 1;
        }
        names
    };

    pub const ALL: Shortcuts = Shortcuts {
        hierarchy: true,
        shadow_cache: true,
        light_buffer: true,
        camera_buffer: true,
        convex_exit: true,
        lights_behind: true,
        spot_cones: true,
        fill_lights: true,
        faint_lights: true,
        adaptive_depth: true,
        edges_only: true,
        shared_edges: true,
    };

    /// Every shortcut but the named ones; an unknown name is an error that
    /// lists the known ones.
    pub fn without<S: AsRef<str>>(names: &[S]) -> Result<Shortcuts, String> {
        let mut shortcuts = Shortcuts::ALL;
        for name in names {
            let name = name.as_ref();
            let Some((_, flag)) = FLAGS.iter().find(|(known, _)| *known == name) else {
                return Err(format!(
                    "no shortcut is called {name:?}; the shortcuts are {}",
                    Shortcuts::NAMES.join(", ")
                ));
            };
            *flag(&mut shortcuts) = false;
        }
        Ok(shortcuts)
    }
}

/// A shortcut's flag in a set of shortcuts.
type Flag = fn(&mut Shortcuts) -> &mut bool;

/// Each shortcut's name with its flag: the one place a name is spelled.
const FLAGS: [(&str, Flag); 12] = [
    ("hierarchy", |shortcuts| &mut shortcuts.hierarchy),
    ("shadow-cache", |shortcuts| &mut shortcuts.shadow_cache),
    ("light-buffer", |shortcuts| &mut shortcuts.light_buffer),
    ("camera-buffer", |shortcuts| &mut shortcuts.camera_buffer),
    ("convex-exit", |shortcuts| &mut shortcuts.convex_exit),
    ("lights-behind", |shortcuts| &mut shortcuts.lights_behind),
    ("spot-cones", |shortcuts| &mut shortcuts.spot_cones),
    ("fill-lights", |shortcuts| &mut shortcuts.fill_lights),
    ("faint-lights", |shortcuts| &mut shortcuts.faint_lights),
    ("adaptive-depth", |shortcuts| &mut shortcuts.adaptive_depth),
    ("edges-only", |shortcuts| &mut shortcuts.edges_only),
    ("shared-edges", |shortcuts| &mut shortcuts.shared_edges),
];

impl Default for Shortcuts {
    fn default() -> Self {
        Shortcuts::ALL
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_turns_off_one_shortcut() {
        let mut seen = Vec::new();
        for name in Shortcuts::NAMES {
            let shortcuts = Shortcuts::without(&[name]).unwrap();
            assert_ne!(shortcuts, Shortcuts::ALL, "{name}");
            assert!(!seen.contains(&shortcuts), "{name}");
            seen.push(shortcuts);
        }
        assert!(Shortcuts::without(&["bvh"])
            .unwrap_err()
            .contains("hierarchy"));
    }
}

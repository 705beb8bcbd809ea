//! The PORTRAY core: the scene compiler and, per ray, everything that runs,
//! in pure Rust, so that `cargo test` exercises it without Python.
#![forbid(unsafe_code)]

pub mod csd;
pub mod geometry;
pub mod images;
pub mod paths;
pub mod render;
pub mod scene;

/// The version of the core crate, which the Python binding reports so that a
/// mismatched build (stale extension module) is visible at once.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

#[cfg(test)]
mod tests {
    use super::VERSION;

    #[test]
    fn version_is_the_workspace_version() {
        let parts: Vec<&str> = VERSION.split('.').collect();
        assert_eq!(parts.len(), 3, "semantic version expected, got {VERSION}");
        assert!(parts.iter().all(|part| part.parse::<u32>().is_ok()));
    }
}

//! Path arithmetic without touching the file system.

use std::path::{Component, Path, PathBuf};

/// `target` relative to `base` when they share more than the root, else
/// `target` itself. Both are expected to be absolute and canonical.
pub fn relative_to(base: &Path, target: &Path) -> PathBuf {
    let base_parts: Vec<Component> = base.components().collect();
    let target_parts: Vec<Component> = target.components().collect();
    let common = base_parts
        .iter()
        .zip(&target_parts)
        .take_while(|(a, b)| a == b)
        .count();
    if common <= 1 {
        return target.to_path_buf();
    }
    let mut relative = PathBuf::new();
    for _ in common..base_parts.len() {
        relative.push("..");
    }
    for part in &target_parts[common..] {
        relative.push(part.as_os_str());
    }
    relative
}

/// The path written in a `.csd`: relative to its directory, `/`-separated.
pub fn written_path(directory: Option<&Path>, path: &Path) -> String {
    let shown = match directory {
        Some(directory) => relative_to(directory, path),
        None => path.to_path_buf(),
    };
    shown.to_string_lossy().replace('\\', "/")
}

/// Drops `.` and folds `name/..`, so that `sub/../a.inc` reads `a.inc`;
/// leading `..` stay.
pub fn lexically_normal(path: &Path) -> PathBuf {
    let mut result = PathBuf::new();
    for component in path.components() {
        match component {
            Component::CurDir => {}
            Component::ParentDir if result.file_name().is_some() => {
                result.pop();
            }
            other => result.push(other.as_os_str()),
        }
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_climb_and_descend() {
        assert_eq!(
            relative_to(Path::new("/a/b/c"), Path::new("/a/b/c/x.scn")),
            PathBuf::from("x.scn")
        );
        assert_eq!(
            relative_to(Path::new("/a/b/out"), Path::new("/a/b/scenes/x.scn")),
            PathBuf::from("../scenes/x.scn")
        );
        assert_eq!(
            relative_to(Path::new("/x"), Path::new("/y/z.scn")),
            PathBuf::from("/y/z.scn")
        );
    }

    #[test]
    fn normal_paths_fold_parent_steps() {
        assert_eq!(
            lexically_normal(Path::new("a/./sub/../b.inc")),
            PathBuf::from("a/b.inc")
        );
        assert_eq!(
            lexically_normal(Path::new("../../x")),
            PathBuf::from("../../x")
        );
        assert_eq!(
            lexically_normal(Path::new("/a/b/../../c")),
            PathBuf::from("/c")
        );
    }
}

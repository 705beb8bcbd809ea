//! The one error type of scene reading: a message, where it happened and,
//! for included files, the chain of include statements that led there.

use std::fmt;

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SourceLocation {
    pub file: String,
    pub line: usize,
    pub column: usize,
}

impl fmt::Display for SourceLocation {
    fn fmt(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Line 0 stands for the file as a whole (it could not be read).
        if self.line == 0 {
            write!(formatter, "{}", self.file)
        } else {
            write!(formatter, "{}:{}:{}", self.file, self.line, self.column)
        }
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    pub location: SourceLocation,
    pub message: String,
    /// The include statements that led to `location`, innermost first.
    pub included_from: Vec<SourceLocation>,
}

impl SceneError {
    pub fn new(location: SourceLocation, message: impl Into<String>) -> Self {
        Self {
            location,
            message: message.into(),
            included_from: Vec::new(),
        }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(formatter, "{}: {}", self.location, self.message)?;
        for location in &self.included_from {
            write!(formatter, "\n    in the file included from {location}")?;
        }
        Ok(())
    }
}

impl std::error::Error for SceneError {}

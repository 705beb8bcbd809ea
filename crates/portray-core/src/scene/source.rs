//! A scene source file: its text, the name to show in messages and the
//! byte-offset to line-and-column map.

use std::path::{Path, PathBuf};

use super::ast::Span;
use super::error::SourceLocation;

#[derive(Debug)]
pub struct SourceFile {
    /// The path as the user (or the including file) gave it.
    pub display: String,
    /// The canonical path, for include cycles; `None` for in-memory text.
    pub canonical: Option<PathBuf>,
    /// The directory that relative include paths start from.
    pub directory: PathBuf,
    pub text: String,
    line_starts: Vec<usize>,
}

/// Scene files larger than this are refused rather than read.
pub const MAX_SOURCE_BYTES: u64 = 1 << 30;

/// Why a file could not become a `SourceFile`.
#[derive(Debug)]
pub enum ReadProblem {
    Io(std::io::Error),
    /// A directory, device, pipe or an oversized file: the reason.
    NotAFile(&'static str),
    /// Not UTF-8: the line, column and value of the first bad byte.
    NotText {
        line: usize,
        column: usize,
        byte: u8,
    },
}

impl SourceFile {
    pub fn from_text(display: &str, directory: &Path, text: String) -> Self {
        // A byte-order mark is an encoding signature, not content.
        let text = match text.strip_prefix('\u{FEFF}') {
            Some(rest) => rest.to_string(),
            None => text,
        };
        // Lines end at LF, CR LF, or a lone CR (old Macintosh files).
        let bytes = text.as_bytes();
        let mut line_starts = vec![0];
        for (index, byte) in bytes.iter().enumerate() {
            let ends_line =
                *byte == b'\n' || (*byte == b'\r' && bytes.get(index + 1) != Some(&b'\n'));
            if ends_line {
                line_starts.push(index + 1);
            }
        }
        Self {
            display: display.to_string(),
            canonical: None,
            directory: directory.to_path_buf(),
            text,
            line_starts,
        }
    }

    pub fn read(path: &Path, display: &str) -> Result<Self, ReadProblem> {
        let metadata = std::fs::metadata(path).map_err(ReadProblem::Io)?;
        if metadata.is_dir() {
            return Err(ReadProblem::NotAFile("it is a directory"));
        }
        if !metadata.is_file() {
            return Err(ReadProblem::NotAFile(
                "it is not a regular file (a device, pipe or socket)",
            ));
        }
        if metadata.len() > MAX_SOURCE_BYTES {
            return Err(ReadProblem::NotAFile("it is larger than 1 GiB"));
        }
        let bytes = std::fs::read(path).map_err(ReadProblem::Io)?;
        let canonical = std::fs::canonicalize(path).map_err(ReadProblem::Io)?;
        let directory = canonical
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let text = match String::from_utf8(bytes) {
            Ok(text) => text,
            Err(error) => {
                let bytes = error.as_bytes();
                let valid = error.utf8_error().valid_up_to();
                let prefix = std::str::from_utf8(&bytes[..valid]).unwrap_or_default();
                let line = prefix.matches('\n').count() + 1;
                let column = prefix
                    .rsplit('\n')
                    .next()
                    .unwrap_or_default()
                    .chars()
                    .count()
                    + 1;
                return Err(ReadProblem::NotText {
                    line,
                    column,
                    byte: bytes[valid],
                });
            }
        };
        let mut source = Self::from_text(display, &directory, text);
        source.canonical = Some(canonical);
        Ok(source)
    }

    /// Line and column (both from 1; columns count characters) of an offset.
    pub fn line_column(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line_index = self.line_starts.partition_point(|&start| start <= offset) - 1;
        let line_start = self.line_starts[line_index];
        let column = self.text[line_start..offset].chars().count() + 1;
        (line_index + 1, column)
    }

    pub fn location(&self, offset: usize) -> SourceLocation {
        let (line, column) = self.line_column(offset);
        SourceLocation {
            file: self.display.clone(),
            line,
            column,
        }
    }

    pub fn location_of(&self, span: Span) -> SourceLocation {
        self.location(span.start)
    }

    pub fn slice(&self, span: Span) -> &str {
        &self.text[span.start..span.end]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_columns_count_from_one() {
        let source = SourceFile::from_text("t.scn", Path::new("."), "ab\ncdé\n\nx".into());
        assert_eq!(source.line_column(0), (1, 1));
        assert_eq!(source.line_column(1), (1, 2));
        assert_eq!(source.line_column(3), (2, 1));
        assert_eq!(source.line_column(7), (2, 4));
        assert_eq!(source.line_column(8), (3, 1));
        assert_eq!(source.line_column(9), (4, 1));
        assert_eq!(source.line_column(10), (4, 2));
    }
}

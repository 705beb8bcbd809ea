//! The compiled scene description (`.csd`), PRCOMP's intermediate language
//! (report 6.2.1): ASCII lines whose first character gives the line type,
//! or the same records in a binary form for large scenes.
//! `docs/csd-format.md` is the full specification.

mod binary;
mod check;
mod number;
mod read;
mod write;

pub use binary::{is_binary, read_binary_csd, write_binary_csd, write_binary_csd_to, BINARY_MAGIC};
pub use check::{CsdError, CsdFileError};
pub use read::{read_csd, read_csd_file};
pub use write::{write_csd, write_csd_to};

/// The format version, written on the first line as `V portray-csd 1`.
pub const FORMAT_VERSION: u32 = 1;
pub const MAGIC: &str = "portray-csd";

//! The compiled scene description (`.csd`), PRCOMP's intermediate language
//! (report 6.2.1): ASCII lines whose first character gives the line type.
//! `docs/csd-format.md` is the full specification.

mod number;
mod read;
mod write;

pub use read::{read_csd, read_csd_file, CsdError, CsdFileError};
pub use write::{write_csd, write_csd_to};

/// The format version, written on the first line as `V portray-csd 1`.
pub const FORMAT_VERSION: u32 = 1;
pub const MAGIC: &str = "portray-csd";

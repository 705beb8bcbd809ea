//! Image tools that run per pixel and would be slow in Python: scene XYZ
//! to device codes, the run-length codec of PORTRAY's LIBIMG files
//! (docs/image-files.md) and colour-table mapping for 8-bit frame buffers
//! (nearest entry, error diffusion), and the search that inverts a device
//! described by a 3-D table.

pub mod device_codes;
pub mod palette;
pub mod rle;
pub mod table_inverse;

//! Vectors, affine transforms and axis-aligned bounds in f64.

mod bounds;
mod transform;
mod vector;

pub use bounds::Bounds3;
pub use transform::Affine3;
pub use vector::Vector3;

//! The scene description language: lexing, parsing, semantic resolution,
//! and the resolved scene model it produces.

pub mod ast;
pub mod color;
pub mod error;
pub mod lexer;
pub mod limits;
pub mod model;
pub mod parse;
pub mod resolve;
pub mod source;
pub mod time;

pub use error::{SceneError, SourceLocation};
pub use model::*;
pub use resolve::{
    check_file_frames, compile_file, compile_file_at, compile_file_frame, compile_text,
    compile_text_at, Compiled,
};
pub use time::Sequence;

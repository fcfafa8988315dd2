//! One module per `pursuit` subcommand: argument parsing and output only.

pub mod bench;
pub mod colour;
pub mod decode;
pub mod detect;
pub mod eval;
pub mod mission;
pub mod serve;
pub mod sim;
pub mod track;

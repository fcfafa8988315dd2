//! Shared support for the end-to-end tests in `tests/`.

pub mod http;
pub mod mail;
pub mod shared;
pub mod station;

//! Shared support for the end-to-end tests in `tests/`.

pub mod browser;
pub mod http;
pub mod images;
pub mod mail;
pub mod shared;
pub mod station;

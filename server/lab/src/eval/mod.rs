//! Evaluation harnesses behind `pursuit eval` (evaluation.md): each computes the
//! metrics and JSON of one area; `report` has what they share (progress, JSON, plots).

pub mod acquire;
pub mod colour;
pub mod detect;
pub mod frames;
pub mod playback;
pub mod report;
pub mod split;
pub mod track;

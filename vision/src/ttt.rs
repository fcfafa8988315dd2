//! TTT — tiered-template tracking (vision.md §3).

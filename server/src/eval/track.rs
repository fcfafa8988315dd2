//! `pursuit eval track` harness (evaluation.md) — not built yet.

//! `pursuit eval detect` harness (evaluation.md) — not built yet.

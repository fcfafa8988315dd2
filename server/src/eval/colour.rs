//! `pursuit eval colour` harness (evaluation.md) — not built yet.

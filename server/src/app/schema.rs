//! Hand-made field schemas for the API document (gcs.md §1), for fields whose type does not
//! say enough: a string checked by a parser's own pattern. A leaf, so the handlers that use it
//! and the document that gathers the handlers do not import each other.

use utoipa::openapi::{ObjectBuilder, Type};

/// A string schema with `pattern` (the parsers' own patterns: key names, text commands,
/// recording ids).
pub fn string_matching(pattern: &str) -> ObjectBuilder {
    ObjectBuilder::new()
        .schema_type(Type::String)
        .pattern(Some(pattern))
}

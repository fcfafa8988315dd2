//! Loading a detector's model file (Haar cascades, the MTCNN networks) with one error path: a
//! missing or unreadable file is the detector's own "missing" error, never a panic.

use std::path::{Path, PathBuf};

use super::GhdError;

/// Load the model file at `path` with `open`; `missing(path)` when the file
/// is absent, `open` fails or the model it gives is `empty`.
pub(super) fn load_model<T>(
    path: &Path,
    missing: fn(PathBuf) -> GhdError,
    open: impl FnOnce(&str) -> opencv::Result<T>,
    empty: impl FnOnce(&T) -> bool,
) -> Result<T, GhdError> {
    let err = || missing(path.to_path_buf());
    let name = path.to_str().filter(|_| path.is_file()).ok_or_else(err)?;
    let model = open(name).map_err(|_| err())?;
    if empty(&model) {
        return Err(err());
    }
    Ok(model)
}

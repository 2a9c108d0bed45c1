//! JSON files that must never be seen half written (checkpoints): written to a temporary file
//! and renamed into place; read back with errors that name the file.

use crate::SimError;
use std::path::Path;

/// Write `value` as JSON to `path` (f64 values round-trip exactly).
pub fn save_json<S: serde::Serialize>(path: &Path, value: &S) -> Result<(), SimError> {
    let output = |path: &Path, message: String| SimError::Output {
        path: path.display().to_string(),
        message,
    };
    let text = serde_json::to_string(value).map_err(|e| output(path, e.to_string()))?;
    let partial = path.with_extension("partial");
    std::fs::write(&partial, text).map_err(|e| output(&partial, e.to_string()))?;
    std::fs::rename(&partial, path).map_err(|e| output(path, e.to_string()))
}

/// Read JSON written by [`save_json`]; `what` names the expected content in the error.
pub fn load_json<T: serde::de::DeserializeOwned>(path: &Path, what: &str) -> Result<T, SimError> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::input(path, e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| SimError::input(path, format!("not {what}: {e}")))
}

/// Make sure files can be written into the folder `dir` (created if missing), before a run
/// spends its time: a probe file is written and removed.
pub fn check_writable_folder(dir: &Path) -> Result<(), SimError> {
    std::fs::create_dir_all(dir).map_err(|e| SimError::output(dir, e))?;
    let probe = dir.join(".granular-write-probe");
    std::fs::write(&probe, b"").map_err(|e| SimError::output(dir, e))?;
    std::fs::remove_file(&probe).map_err(|e| SimError::output(dir, e))
}

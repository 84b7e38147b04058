//! Native file dialogs (a dialog that cannot open returns nothing, as a Cancel would) and the
//! JSON files the panels load and save.

use std::path::{Path, PathBuf};

/// A JSON file to open.
pub fn pick_json(what: &str) -> Option<PathBuf> {
    rfd::FileDialog::new()
        .add_filter(what, &["json"])
        .pick_file()
}

/// Where to save a JSON file, `name` proposed.
pub fn save_json(what: &str, name: &str) -> Option<PathBuf> {
    rfd::FileDialog::new()
        .add_filter(what, &["json"])
        .set_file_name(name)
        .save_file()
}

/// `value` as pretty JSON with a final newline, written atomically.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), String> {
    let text = serde_json::to_string_pretty(value).map_err(|e| e.to_string())?;
    trafficscope::files::write_atomic(path, format!("{text}\n").as_bytes())
        .map_err(|e| e.to_string())
}

//! The bundled sample clip: CDnet 2014 "highway" (frames 1–700), H.264, embedded in the binary.
//!
//! It is the default input wherever the user gives none. Because OpenCV reads videos from a
//! path, the embedded bytes are written once to a cache file (`$XDG_CACHE_HOME/trafficscope/`,
//! else `~/.cache/trafficscope/`, else the temporary directory) and that path is used; a copy
//! next to the executable (`assets/highway.mp4` beside it or in its parent folders) is preferred
//! when present. See `assets/README.md` for the source and licence.

use std::path::PathBuf;

/// The clip's bytes.
pub const SAMPLE_CLIP: &[u8] = include_bytes!("../../assets/highway.mp4");
/// The clip's file name.
pub const SAMPLE_NAME: &str = "highway.mp4";

/// A path to the sample clip, writing the embedded copy out when no file is found.
pub fn sample_clip_path() -> crate::Result<PathBuf> {
    if let Ok(exe) = std::env::current_exe() {
        for dir in exe.ancestors().skip(1).take(4) {
            let p = dir.join("assets").join(SAMPLE_NAME);
            if p.metadata()
                .map(|m| m.len() == SAMPLE_CLIP.len() as u64)
                .unwrap_or(false)
            {
                return Ok(p);
            }
        }
    }
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(std::env::temp_dir)
        .join("trafficscope");
    let path = base.join(SAMPLE_NAME);
    let fresh = path
        .metadata()
        .map(|m| m.len() == SAMPLE_CLIP.len() as u64)
        .unwrap_or(false)
        && std::fs::read(&path)
            .map(|b| b == SAMPLE_CLIP)
            .unwrap_or(false);
    if !fresh {
        std::fs::create_dir_all(&base).map_err(|e| crate::Error::io("creating", &base, e))?;
        let tmp = base.join(format!(".{SAMPLE_NAME}.{}.tmp", std::process::id()));
        std::fs::write(&tmp, SAMPLE_CLIP).map_err(|e| crate::Error::io("writing", &tmp, e))?;
        std::fs::rename(&tmp, &path).map_err(|e| crate::Error::io("writing", &path, e))?;
    }
    Ok(path)
}

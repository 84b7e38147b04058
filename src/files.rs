//! Files on disk: atomic writes (every file the tool writes goes through them) and reading text
//! with the path and line in the error.

use crate::{Error, Result};
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, written and
/// fsynced, renamed over the target, then the folder fsynced (so the rename itself is durable).
/// A crash leaves the old file or the new one, whole.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    static SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let seq = SEQ.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.{}.{seq}.tmp", std::process::id()));
    let res = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)?;
        // The folder's entry: without this a power cut may forget the rename. (Folders cannot
        // be opened for syncing on every platform; where they cannot, the rename is all.)
        #[cfg(unix)]
        std::fs::File::open(dir)?.sync_all()?;
        Ok(())
    })();
    if let Err(e) = res {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io("writing", path, e));
    }
    Ok(())
}

/// Reads a whole text file, with the path in the error.
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::io("reading", path, e))?;
    String::from_utf8(bytes).map_err(|e| {
        let upto = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = upto.iter().filter(|&&b| b == b'\n').count() + 1;
        Error::Parse {
            path: path.to_path_buf(),
            line,
            message: "the file is not UTF-8 text".into(),
        }
    })
}

/// Whether the current user may create files in `dir` (or, when `dir` does not exist yet, in
/// the nearest folder above it that does: it would be created there).
///
/// The policy: the folder must be writable for the user (access(2) on Unix: permission bits,
/// groups, ACLs and read-only mounts all count). For root, which may write anywhere, a folder
/// counts as writable only when its permission bits would let root write it as an ordinary
/// user: owned by root with the owner's write bit, or writable by everyone. A folder that
/// belongs to another user (a shared data folder, another user's home) or whose bits say
/// read-only is thus never written into just because the app runs as root.
pub fn dir_writable_by_user(dir: &Path) -> bool {
    let mut d = dir;
    loop {
        if d.as_os_str().is_empty() {
            d = Path::new(".");
        }
        match std::fs::metadata(d) {
            Ok(m) if m.is_dir() => return writable_now(d, &m),
            Ok(_) => return false,
            Err(_) => match d.parent() {
                Some(p) => d = p,
                None => return false,
            },
        }
    }
}

#[cfg(unix)]
fn writable_now(dir: &Path, meta: &std::fs::Metadata) -> bool {
    use std::os::unix::ffi::OsStrExt;
    use std::os::unix::fs::MetadataExt;
    let Ok(c) = std::ffi::CString::new(dir.as_os_str().as_bytes()) else {
        return false;
    };
    // SAFETY: `c` is a valid NUL-terminated path for the duration of the call.
    let access_ok = unsafe { libc::access(c.as_ptr(), libc::W_OK) } == 0;
    // SAFETY: geteuid has no preconditions.
    let euid = unsafe { libc::geteuid() };
    if !access_ok {
        return false;
    }
    if euid != 0 {
        return true;
    }
    let mode = meta.mode();
    (meta.uid() == 0 && mode & 0o200 != 0)
        || (meta.gid() == 0 && mode & 0o020 != 0)
        || mode & 0o002 != 0
}

#[cfg(not(unix))]
fn writable_now(_dir: &Path, meta: &std::fs::Metadata) -> bool {
    !meta.permissions().readonly()
}

#[cfg(test)]
mod writable_tests {
    use super::*;

    #[test]
    fn a_folder_with_no_write_bits_is_not_writable_even_for_root() {
        let t = tempfile::tempdir().unwrap();
        assert!(dir_writable_by_user(t.path()));
        // A folder that does not exist yet is judged by the one it would be created in.
        assert!(dir_writable_by_user(&t.path().join("ground_truth/deeper")));
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let ro = t.path().join("ro");
            std::fs::create_dir(&ro).unwrap();
            std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
            assert!(!dir_writable_by_user(&ro));
            assert!(!dir_writable_by_user(&ro.join("ground_truth")));
            std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
        }
    }
}

//! The real clips of `../shared/data`, for the tests that measure on them.

use std::path::PathBuf;

/// `../shared/data` beside the repository, or `None` (with a note) when it is not there; on
/// CI (`CI` set) its absence is a failure.
pub fn shared_data() -> Option<PathBuf> {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    if d.exists() {
        return Some(d);
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "{} is missing on CI",
        d.display()
    );
    eprintln!("skipped: {} is not here", d.display());
    None
}

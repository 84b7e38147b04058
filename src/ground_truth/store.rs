//! Saving and loading a clip's ground-truth file so that no label is ever lost.
//!
//! The labelling UI keeps one project JSON file ([`super::json`]) per clip and saves it after
//! every change. This module is what it calls:
//!
//! - [`save`] writes the file by an atomic write ([`crate::analysis::output::write_atomic`]: a temporary
//!   file in the same folder, written, fsynced, renamed over the file, the folder fsynced), after
//!   keeping the version on disk as the backup `<name>.bak` (e.g. `highway.json.bak`), itself
//!   replaced atomically. A crash or a kill at any moment leaves the file either at its old
//!   version or at its new one, whole, and the backup at a whole earlier version. A file on disk
//!   that is damaged is never copied over a good backup.
//! - [`load`] reads the file and returns it with a [`Stamp`] (length and content hash) of the
//!   bytes it read. A damaged file gives [`Error::DamagedLabels`], which carries the file, the
//!   line, what is wrong, the backup's path and whether the backup reads; [`load_backup`] reads
//!   the backup and [`restore_backup`] puts it back in place (keeping the damaged file as
//!   `<name>.damaged`).
//! - [`LabelFile`] ties the two together for an open clip: it remembers the stamp of what it
//!   loaded or saved last, tells whether the file [has changed on disk](LabelFile::has_changed_on_disk)
//!   since (another program, another Trafficscope), and its [`LabelFile::save`] refuses to
//!   overwrite such a change ([`Error::LabelsChangedOnDisk`]) unless asked to
//!   ([`LabelFile::save_overwriting`]; the overwritten version is still kept as the backup).
//!
//! ```
//! use trafficscope::ground_truth::store::{self, LabelFile};
//! # fn main() -> trafficscope::Result<()> {
//! # // A copy of the bundled clip's labels in a temporary folder (the example saves).
//! # let dir = tempfile::tempdir().unwrap();
//! # let path = dir.path().join("highway.json");
//! # std::fs::copy(concat!(env!("CARGO_MANIFEST_DIR"), "/ground_truth/highway.json"), &path).unwrap();
//! let (mut file, mut gt) = LabelFile::open(&path)?;
//! gt.provenance = Some("checked by hand".into());
//! file.save(&gt)?; // atomic, previous version in highway.json.bak
//! # assert_eq!(store::load(&path)?.ground_truth.provenance.as_deref(), Some("checked by hand"));
//! # assert_ne!(store::load_backup(&path)?.ground_truth, gt);
//! # Ok(()) }
//! ```

use super::json;
use super::model::GroundTruth;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What identifies one version of a file's bytes: its length and a 64-bit content hash (xxh3).
/// Serialisable, so that an app can remember what it saved last across sessions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Stamp {
    pub len: u64,
    pub hash: u64,
}

impl Stamp {
    /// The stamp of some bytes.
    pub fn of_bytes(bytes: &[u8]) -> Self {
        Self {
            len: bytes.len() as u64,
            hash: xxhash_rust::xxh3::xxh3_64(bytes),
        }
    }

    /// The stamp of a file's current contents, or `None` when it does not exist.
    pub fn of_file(path: &Path) -> Result<Option<Self>> {
        match std::fs::read(path) {
            Ok(b) => Ok(Some(Self::of_bytes(&b))),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(Error::io("reading", path, e)),
        }
    }
}

/// A ground-truth file as loaded: its contents and the stamp of the bytes they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded {
    pub ground_truth: GroundTruth,
    pub stamp: Stamp,
}

/// The backup of a ground-truth file: `<file name>.bak` beside it.
pub fn backup_path(path: &Path) -> PathBuf {
    with_suffix(path, ".bak")
}

fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(suffix);
    path.with_file_name(name)
}

/// Parses bytes as the project's JSON; `path` names them in errors.
fn parse_bytes(path: &Path, bytes: &[u8]) -> Result<GroundTruth> {
    let text = std::str::from_utf8(bytes).map_err(|e| Error::Parse {
        path: path.to_path_buf(),
        line: bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1,
        message: "the file is not UTF-8 text".into(),
    })?;
    if text.trim().is_empty() {
        return Err(Error::Parse {
            path: path.to_path_buf(),
            line: 1,
            message: "the file is empty".into(),
        });
    }
    json::parse(path, text)
}

/// Loads a ground-truth file (the project's JSON).
///
/// Errors: [`Error::Io`] when it cannot be read (including when it does not exist), and
/// [`Error::DamagedLabels`] when it does not parse, with the backup's state.
pub fn load(path: &Path) -> Result<Loaded> {
    let bytes = std::fs::read(path).map_err(|e| Error::io("reading", path, e))?;
    match parse_bytes(path, &bytes) {
        Ok(ground_truth) => Ok(Loaded {
            ground_truth,
            stamp: Stamp::of_bytes(&bytes),
        }),
        Err(e) => {
            let (line, message) = match e {
                Error::Parse { line, message, .. } => (line, message),
                other => (0, other.to_string()),
            };
            let bak = backup_path(path);
            let (backup, backup_ok) = if bak.is_file() {
                (Some(bak.clone()), load_backup(path).is_ok())
            } else {
                (None, false)
            };
            Err(Error::DamagedLabels {
                path: path.to_path_buf(),
                line,
                message,
                backup,
                backup_ok,
            })
        }
    }
}

/// Loads the backup of `path` ([`backup_path`]).
pub fn load_backup(path: &Path) -> Result<Loaded> {
    let bak = backup_path(path);
    let bytes = std::fs::read(&bak).map_err(|e| Error::io("reading", &bak, e))?;
    let ground_truth = parse_bytes(&bak, &bytes)?;
    Ok(Loaded {
        ground_truth,
        stamp: Stamp::of_bytes(&bytes),
    })
}

/// Puts the backup back in place of a damaged file: the damaged file is kept as
/// `<name>.damaged`, then the backup's bytes are written atomically over `path`. The backup
/// stays. Returns what was restored.
pub fn restore_backup(path: &Path) -> Result<Loaded> {
    let bak = backup_path(path);
    let bytes = std::fs::read(&bak).map_err(|e| Error::io("reading", &bak, e))?;
    let ground_truth = parse_bytes(&bak, &bytes)?;
    if let Ok(damaged) = std::fs::read(path) {
        crate::analysis::output::write_atomic(&with_suffix(path, ".damaged"), &damaged)?;
    }
    crate::analysis::output::write_atomic(path, &bytes)?;
    Ok(Loaded {
        ground_truth,
        stamp: Stamp::of_bytes(&bytes),
    })
}

/// Saves `gt` to `path` (the project's JSON; the clip must be known), keeping the version on
/// disk as the backup. Does nothing when the file already holds exactly these bytes. Returns
/// the stamp of what is now on disk.
pub fn save(path: &Path, gt: &GroundTruth) -> Result<Stamp> {
    let text = json::to_string(gt)?;
    let bytes = text.as_bytes();
    let stamp = Stamp::of_bytes(bytes);
    match std::fs::read(path) {
        Ok(old) => {
            if old == bytes {
                return Ok(stamp);
            }
            // Only a whole version becomes the backup: a damaged file never replaces a good one.
            if parse_bytes(path, &old).is_ok() {
                crate::analysis::output::write_atomic(&backup_path(path), &old)?;
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(Error::io("reading", path, e)),
    }
    crate::analysis::output::write_atomic(path, bytes)?;
    Ok(stamp)
}

/// An open clip's ground-truth file: where it is and the stamp of the version last loaded or
/// saved, to notice changes made on disk by someone else.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LabelFile {
    path: PathBuf,
    stamp: Option<Stamp>,
}

impl LabelFile {
    /// A file that does not exist yet (its first save creates it).
    pub fn new(path: &Path) -> Self {
        Self {
            path: path.to_path_buf(),
            stamp: None,
        }
    }

    /// Loads an existing file (see [`load`] for the errors).
    pub fn open(path: &Path) -> Result<(Self, GroundTruth)> {
        let loaded = load(path)?;
        Ok((
            Self {
                path: path.to_path_buf(),
                stamp: Some(loaded.stamp),
            },
            loaded.ground_truth,
        ))
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The stamp of the version last loaded or saved here (`None` before the first save of a
    /// new file).
    pub fn stamp(&self) -> Option<Stamp> {
        self.stamp
    }

    /// Whether the file on disk is no longer what was last loaded or saved here: changed,
    /// replaced, removed, or (for a new file) created by someone else.
    pub fn has_changed_on_disk(&self) -> Result<bool> {
        Ok(Stamp::of_file(&self.path)? != self.stamp)
    }

    /// Saves `gt` (see [`save`]); refuses with [`Error::LabelsChangedOnDisk`] when the file has
    /// changed on disk since it was loaded or saved here.
    pub fn save(&mut self, gt: &GroundTruth) -> Result<()> {
        if self.has_changed_on_disk()? {
            return Err(Error::LabelsChangedOnDisk {
                path: self.path.clone(),
            });
        }
        self.stamp = Some(save(&self.path, gt)?);
        Ok(())
    }

    /// Saves `gt` even when the file has changed on disk (that version becomes the backup).
    pub fn save_overwriting(&mut self, gt: &GroundTruth) -> Result<()> {
        self.stamp = Some(save(&self.path, gt)?);
        Ok(())
    }

    /// Reads the file again (after [`LabelFile::has_changed_on_disk`]), taking its new stamp.
    pub fn reload(&mut self) -> Result<GroundTruth> {
        let loaded = load(&self.path)?;
        self.stamp = Some(loaded.stamp);
        Ok(loaded.ground_truth)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::BBox;
    use crate::ground_truth::{ClipInfo, GtBox, GtObject, Label};

    fn gt(n: u32) -> GroundTruth {
        let mut g = GroundTruth {
            clip: Some(ClipInfo {
                file_name: "a.mp4".into(),
                frame_count: 100,
                width: 64,
                height: 48,
            }),
            provenance: Some(format!("version {n}")),
            ..Default::default()
        };
        for id in 1..=n {
            let mut o = GtObject::new(id, Label::Car);
            o.boxes
                .push(GtBox::keyframe(1, BBox::new(1.0, 2.0, 3.0, 4.0)));
            g.objects.push(o);
        }
        g
    }

    #[test]
    fn save_keeps_the_previous_version_as_backup() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        save(&p, &gt(1)).unwrap();
        assert!(
            !backup_path(&p).exists(),
            "no backup before a second version"
        );
        save(&p, &gt(2)).unwrap();
        assert_eq!(load(&p).unwrap().ground_truth, gt(2));
        assert_eq!(load_backup(&p).unwrap().ground_truth, gt(1));
        // Saving the same contents again changes nothing (the backup stays the older version).
        save(&p, &gt(2)).unwrap();
        assert_eq!(load_backup(&p).unwrap().ground_truth, gt(1));
        assert_eq!(backup_path(&p), dir.path().join("a.json.bak"));
        // No temporary file is left behind.
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
    }

    #[test]
    fn a_damaged_file_names_line_and_offers_the_backup() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        save(&p, &gt(1)).unwrap();
        save(&p, &gt(2)).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        std::fs::write(&p, &text[..text.len() / 2]).unwrap();
        let e = load(&p).unwrap_err();
        let Error::DamagedLabels {
            line,
            backup,
            backup_ok,
            ..
        } = &e
        else {
            panic!("{e}")
        };
        assert!(*line > 1, "{e}");
        assert_eq!(backup.as_deref(), Some(backup_path(&p).as_path()));
        assert!(*backup_ok);
        let msg = e.to_string();
        assert!(
            msg.contains("a.json:") && msg.contains("damaged") && msg.contains("a.json.bak"),
            "{msg}"
        );
        // Saving over a damaged file does not replace the good backup with the damage.
        save(&p, &gt(3)).unwrap();
        assert_eq!(load_backup(&p).unwrap().ground_truth, gt(1));
        // Damage it again and restore: the damaged bytes are kept aside.
        std::fs::write(&p, b"{\"format\": ").unwrap();
        let restored = restore_backup(&p).unwrap();
        assert_eq!(restored.ground_truth, gt(1));
        assert_eq!(load(&p).unwrap().ground_truth, gt(1));
        assert_eq!(
            std::fs::read(dir.path().join("a.json.damaged")).unwrap(),
            b"{\"format\": "
        );
    }

    #[test]
    fn empty_file_and_missing_backup() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        std::fs::write(&p, b"").unwrap();
        let e = load(&p).unwrap_err();
        assert!(
            matches!(
                &e,
                Error::DamagedLabels {
                    backup: None,
                    backup_ok: false,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("empty"), "{e}");
        assert!(e.to_string().contains("no backup"), "{e}");
    }

    #[test]
    fn changes_on_disk_are_noticed_and_not_overwritten() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        let mut f = LabelFile::new(&p);
        assert!(!f.has_changed_on_disk().unwrap());
        f.save(&gt(1)).unwrap();
        assert!(!f.has_changed_on_disk().unwrap());
        let (mut g, loaded) = LabelFile::open(&p).unwrap();
        assert_eq!(loaded, gt(1));
        // Another writer saves a new version.
        save(&p, &gt(5)).unwrap();
        assert!(f.has_changed_on_disk().unwrap());
        assert!(g.has_changed_on_disk().unwrap());
        let e = f.save(&gt(2)).unwrap_err();
        assert!(matches!(e, Error::LabelsChangedOnDisk { .. }), "{e}");
        assert_eq!(load(&p).unwrap().ground_truth, gt(5), "not overwritten");
        assert_eq!(g.reload().unwrap(), gt(5));
        assert!(!g.has_changed_on_disk().unwrap());
        f.save_overwriting(&gt(2)).unwrap();
        assert_eq!(load(&p).unwrap().ground_truth, gt(2));
        assert_eq!(load_backup(&p).unwrap().ground_truth, gt(5));
        std::fs::remove_file(&p).unwrap();
        assert!(
            f.has_changed_on_disk().unwrap(),
            "a removed file is a change"
        );
    }
}

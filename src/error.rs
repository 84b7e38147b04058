//! The library's error type. Messages say what went wrong and where; paths come last.

use std::path::PathBuf;

/// Everything that can go wrong in the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A frame source (video file or image folder) could not be opened or read.
    #[error("cannot read video source: {reason}: {}", path.display())]
    Source { path: PathBuf, reason: String },

    /// A frame index beyond the end of the source.
    #[error("frame {frame_no} is outside the clip (it has {frame_count} frames)")]
    FrameOutOfRange { frame_no: usize, frame_count: usize },

    /// A parameter file or value that does not validate.
    #[error("{0}")]
    Params(String),

    /// A file whose contents could not be parsed: the file, the line (1-based, 0 when the
    /// problem is not on one line) and what was wrong.
    #[error("{}{}: {message}", path.display(), if *line > 0 { format!(":{line}") } else { String::new() })]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },

    /// Input that is well-formed but cannot be used (for example ground truth made for another clip).
    #[error("{0}")]
    Invalid(String),

    /// An I/O error on a named file. (The I/O error is in the message, not a `source`: a
    /// chain printed in full, as the CLI prints errors, would say it twice.)
    #[error("{action} {}: {error}", path.display())]
    Io {
        action: &'static str,
        path: PathBuf,
        error: std::io::Error,
    },

    /// A ground-truth file that does not parse: the file, the line (0 when not on one line),
    /// what is wrong, and its backup (`<name>.bak`) if there is one and whether that reads.
    #[error("{}{}: the label file is damaged: {message}; {}", path.display(),
        if *line > 0 { format!(":{line}") } else { String::new() },
        match backup {
            Some(b) if *backup_ok => format!("its backup {} reads correctly and can be restored", b.display()),
            Some(b) => format!("its backup {} is damaged too", b.display()),
            None => "there is no backup".to_string(),
        })]
    DamagedLabels {
        path: PathBuf,
        line: usize,
        message: String,
        backup: Option<PathBuf>,
        backup_ok: bool,
    },

    /// A ground-truth file changed on disk since it was loaded or saved (not overwritten).
    #[error("{}: the label file has changed on disk since it was loaded (another program saved it); reload it, or save over it (that version is kept as the backup)", path.display())]
    LabelsChangedOnDisk { path: PathBuf },

    /// The work was cancelled (a re-run replaced it, or the clip was closed).
    #[error("cancelled")]
    Cancelled,

    /// An error reported by OpenCV.
    #[error("OpenCV: {0}")]
    OpenCv(#[from] opencv::Error),
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An I/O error with the action ("reading", "writing", …) and the path it concerns.
    pub fn io(action: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            action,
            path: path.into(),
            error: source,
        }
    }
}

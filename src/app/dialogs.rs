//! Every file the app reads or writes is chosen here: the native dialog (rfd) where one can open,
//! otherwise the in-app chooser ([`super::chooser`]); never a silent no-op. The native dialog is
//! skipped when it certainly cannot open (no D-Bus session for a desktop portal and no zenity),
//! when `TRAFFICSCOPE_FILE_DIALOG=builtin`, and for the rest of the session once it failed
//! (rfd only logs a failure: a small logger notices it). Also the JSON files the panels write.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use trafficscope::eval::ReportFormat;
use trafficscope::ground_truth::Format;

/// What a chosen file is for (and so: open or save, filters, proposed name, what follows).
#[derive(Debug, Clone, PartialEq)]
pub enum Purpose {
    OpenVideo,
    OpenFolder,
    LoadGroundTruth,
    LoadParams,
    SaveParams,
    ImportLabels,
    ExportLabels(Format),
    SaveLabelsAs,
    ExportEval(ReportFormat),
    LoadLines,
    SaveLines,
    ExportLines,
    LoadRegions,
    SaveRegions,
    /// Another tracker's results to review.
    OpenResults,
    /// A batch's output folder, to review clip by clip.
    OpenBatch,
}

/// Open an existing file, save to a (new) file, or pick a folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Open,
    Save,
    Folder,
}

const VIDEO: &[&str] = &[
    "mp4", "avi", "mkv", "mov", "webm", "m4v", "mpg", "mpeg", "wmv",
];
const GROUND_TRUTH: &[&str] = &["json", "txt", "xml"];

impl Purpose {
    pub fn mode(&self) -> Mode {
        use Purpose as P;
        match self {
            P::OpenFolder | P::OpenBatch => Mode::Folder,
            P::OpenVideo | P::LoadGroundTruth | P::LoadParams | P::ImportLabels => Mode::Open,
            P::LoadLines | P::LoadRegions | P::OpenResults => Mode::Open,
            _ => Mode::Save,
        }
    }

    pub fn title(&self) -> String {
        use Purpose as P;
        match self {
            P::OpenVideo => "Open video".into(),
            P::OpenFolder => "Open image folder".into(),
            P::LoadGroundTruth => "Load ground truth".into(),
            P::LoadParams => "Load parameters".into(),
            P::SaveParams => "Save parameters".into(),
            P::ImportLabels => "Import labels".into(),
            P::ExportLabels(f) => format!("Export labels ({})", f.display_name()),
            P::SaveLabelsAs => "Save labels as".into(),
            P::ExportEval(_) => "Export the evaluation".into(),
            P::LoadLines => "Load counting lines".into(),
            P::SaveLines => "Save counting lines".into(),
            P::ExportLines => "Export lines.json".into(),
            P::LoadRegions => "Load regions".into(),
            P::SaveRegions => "Save regions".into(),
            P::OpenResults => "Open tracking results".into(),
            P::OpenBatch => "Open batch results (the folder of batch --out)".into(),
        }
    }

    /// The filters offered, first the one selected; "All files" last.
    pub fn filters(&self) -> Vec<(String, Vec<&'static str>)> {
        use Purpose as P;
        let one = |name: &str, exts: &[&'static str]| vec![(name.to_string(), exts.to_vec())];
        let mut f = match self {
            P::OpenVideo => one("Video", VIDEO),
            P::OpenFolder | P::OpenBatch => Vec::new(),
            P::LoadGroundTruth | P::ImportLabels => one("Ground truth", GROUND_TRUTH),
            P::OpenResults => one("Tracking results", GROUND_TRUTH),
            P::ExportLabels(Format::Cvat) => one("CVAT XML", &["xml"]),
            P::ExportLabels(Format::Json) | P::SaveLabelsAs => one("Labels JSON", &["json"]),
            P::ExportLabels(_) => one("MOTChallenge text", &["txt"]),
            P::ExportEval(f) => one(ext_of(*f), &[ext_of(*f)]),
            _ => one("JSON", &["json"]),
        };
        if self.mode() != Mode::Folder {
            f.push(("All files".into(), Vec::new()));
        }
        f
    }

    /// The file name proposed when saving, after the clip (`stem`).
    pub fn proposed_name(&self, stem: &str) -> String {
        use Purpose as P;
        match self {
            P::SaveParams => format!("{stem}-params.json"),
            P::ExportLabels(Format::Json) => format!("{stem}-labels.json"),
            P::ExportLabels(Format::Cvat) => format!("{stem}-labels.xml"),
            P::ExportLabels(Format::MotResults) => format!("{stem}-results.txt"),
            P::ExportLabels(_) => format!("{stem}-gt.txt"),
            P::SaveLabelsAs => format!("{stem}.json"),
            P::ExportEval(f) => format!("{stem}-evaluation.{}", ext_of(*f)),
            P::SaveLines => format!("{stem}-lines-def.json"),
            P::ExportLines => format!("{stem}-lines.json"),
            P::SaveRegions => format!("{stem}-roi.json"),
            _ => String::new(),
        }
    }
}

pub fn ext_of(f: ReportFormat) -> &'static str {
    match f {
        ReportFormat::Csv => "csv",
        ReportFormat::Markdown => "md",
        ReportFormat::Latex => "tex",
        ReportFormat::Json => "json",
    }
}

/// The app's data folder (settings, labels of read-only clips, exports with nowhere else to go).
pub fn data_dir() -> Option<PathBuf> {
    eframe::storage_dir("trafficscope")
}

/// Where a dialog starts: the folder used last (`last_dir`) while it is there (and, for a save,
/// writable), else the clip's folder; a save the user cannot write there goes to the app's data
/// folder (`exports/`).
pub fn start_dir(clip_path: Option<&Path>, last_dir: Option<&Path>, purpose: &Purpose) -> PathBuf {
    let save = purpose.mode() == Mode::Save;
    if let Some(d) =
        last_dir.filter(|d| d.is_dir() && (!save || trafficscope::files::dir_writable_by_user(d)))
    {
        return d.to_path_buf();
    }
    let clip_dir = clip_path
        .and_then(|p| p.parent().map(Path::to_path_buf))
        .filter(|d| !d.as_os_str().is_empty())
        .or_else(|| std::env::current_dir().ok())
        .unwrap_or_else(|| PathBuf::from("."));
    if purpose.mode() == Mode::Save && !trafficscope::files::dir_writable_by_user(&clip_dir) {
        if let Some(d) = data_dir() {
            return d.join("exports");
        }
    }
    clip_dir
}

/// The path proposed for `purpose`: a folder (opening) or a file in it (saving).
pub fn proposed_path(
    clip_path: Option<&Path>,
    last_dir: Option<&Path>,
    purpose: &Purpose,
) -> PathBuf {
    let dir = start_dir(clip_path, last_dir, purpose);
    let stem = clip_path
        .and_then(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "trafficscope".into());
    match purpose.mode() {
        Mode::Save => dir.join(purpose.proposed_name(&stem)),
        _ => dir,
    }
}

/// The native dialog for `purpose`: `Err` when it could not open (or certainly cannot: the
/// in-app chooser is needed), else what the user chose (`None`: cancelled).
pub fn native_choice(purpose: &Purpose, proposed: &Path) -> Result<Option<PathBuf>, ()> {
    if !native_may_open() {
        return Err(());
    }
    install_logger();
    FAILED.store(false, Ordering::SeqCst);
    let picked = native(purpose, proposed);
    if FAILED.load(Ordering::SeqCst) {
        return Err(());
    }
    Ok(picked)
}

/// Whether the native dialog can possibly open (rfd asks a desktop portal over D-Bus, or runs
/// zenity).
fn native_may_open() -> bool {
    if cfg!(not(target_os = "linux")) {
        return true;
    }
    let portal = std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_some();
    let zenity = std::env::var_os("PATH")
        .is_some_and(|paths| std::env::split_paths(&paths).any(|d| d.join("zenity").is_file()));
    portal || zenity
}

fn native(purpose: &Purpose, proposed: &Path) -> Option<PathBuf> {
    let mut d = rfd::FileDialog::new().set_title(purpose.title());
    for (name, exts) in purpose.filters() {
        d = d.add_filter(name, if exts.is_empty() { &["*"] } else { &exts });
    }
    match purpose.mode() {
        Mode::Open => d.set_directory(proposed).pick_file(),
        Mode::Folder => d.set_directory(proposed).pick_folder(),
        Mode::Save => {
            if let Some(dir) = proposed.parent() {
                d = d.set_directory(dir);
            }
            if let Some(n) = proposed.file_name() {
                d = d.set_file_name(n.to_string_lossy());
            }
            d.save_file()
        }
    }
}

/// Set when rfd logs that its dialog could not be shown.
static FAILED: AtomicBool = AtomicBool::new(false);

struct RfdFailures;

impl log::Log for RfdFailures {
    fn enabled(&self, m: &log::Metadata) -> bool {
        m.target().starts_with("rfd") && m.level() <= log::Level::Error
    }
    fn log(&self, r: &log::Record) {
        if self.enabled(r.metadata()) {
            FAILED.store(true, Ordering::SeqCst);
            eprintln!("trafficscope: the native file dialog failed: {}", r.args());
        }
    }
    fn flush(&self) {}
}

fn install_logger() {
    static LOGGER: RfdFailures = RfdFailures;
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if log::set_logger(&LOGGER).is_ok() {
            log::set_max_level(log::LevelFilter::Error);
        }
    });
}

/// `value` as pretty JSON with a final newline, written atomically.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), String> {
    let text = serde_json::to_string_pretty(value).map_err(|e| e.to_string())?;
    trafficscope::files::write_atomic(path, format!("{text}\n").as_bytes())
        .map_err(|e| e.to_string())
}

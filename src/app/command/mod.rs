//! What the user asked for, recorded while the frame is drawn and applied by one function at
//! the end of the frame ([`apply`]). The commands and what they carry are plain data: this
//! module imports nothing of the panels that push them.

mod apply;
mod files;
mod labelling;
mod queue;

use super::dialogs::Purpose;
use super::labels::LabelCmd;
use super::settings::Overlay;
use std::path::PathBuf;
use trafficscope::eval::FrameIssues;
use trafficscope::experiment::sweep::SweepRow;
use trafficscope::viewer::lanes::LaneSource;
use trafficscope::viewer::playback::TimeCommand;
use trafficscope::Params;

/// Everything the user can ask for.
// A few commands a frame at most, each applied at once: `SetParams` holding its parameters
// inline (272 bytes) costs nothing measurable, and boxing them would touch every caller.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    Open(PathBuf),
    OpenFileDialog,
    OpenFolderDialog,
    LoadGroundTruth(PathBuf),
    LoadGroundTruthDialog,
    /// Review another tracker's results over the clip.
    #[cfg_attr(not(test), allow(dead_code))]
    OpenResults(PathBuf),
    OpenResultsDialog,
    CloseResults,
    Time(TimeCommand),
    /// Go to a 1-based frame typed by the user.
    GoTo(usize),
    Select(Option<u32>),
    /// Select an object and show its first frame.
    JumpToObject(u32),
    ToggleOverlay(Overlay),
    ToggleHelp,
    /// Use these parameters (B): re-analyse from the earliest stage they change.
    SetParams(Params),
    LoadParamsDialog,
    SaveParamsDialog,
    LoadParams(PathBuf),
    SaveParams(PathBuf),
    /// Keep the current parameters and results as A.
    PinA,
    Unpin,
    /// Show A or B in the view.
    ToggleAB,
    ToggleParamsPanel,
    SweepSettings {
        param: String,
        from: f64,
        to: f64,
        step: f64,
        score: Score,
    },
    RunSweep,
    TuneSettings {
        score: trafficscope::experiment::tune::Score,
        keys: String,
        budget: usize,
    },
    RunTune,
    StopTune,
    ToggleEvaluation,
    /// Export the evaluation table (a save dialog).
    ExportEval(trafficscope::eval::ReportFormat),
    /// Copy the evaluation table (Markdown) to the clipboard.
    CopyEval,
    /// Write the evaluation table to a file (what the export dialog does).
    ExportEvalTo(PathBuf, trafficscope::eval::ReportFormat),
    /// A labelling action.
    Label(LabelCmd),
    /// A counting-line action.
    Lines(LineCmd),
    /// A track-lanes action.
    Lanes(LaneCmd),
    /// A region-of-interest action.
    Regions(RegionCmd),
    /// A review-queue action (a batch's results, clip by clip).
    Queue(QueueCmd),
    /// Go to the next (true) or previous frame of the evaluation window with this issue.
    JumpToIssue(IssueKind, bool),
    /// Put the keyboard focus in the "go to frame" field.
    FocusGoTo,
    ResetView,
    /// Show this message in a banner, as an error (a warning when it starts "Warning:").
    ShowError(String),
    /// Dismiss this banner ([`crate::app::notices::Notice::id`]).
    DismissNotice(u64),
    /// Dismiss every banner.
    DismissNotices,
    /// List every banner (true, "+N more") or only the first few.
    ExpandNotices(bool),
    /// The class of the objects of a ground-truth file that has none, remembered or not.
    GroundTruthClass(PathBuf, trafficscope::class::Class, bool),
    /// A file chosen (in a dialog) for this purpose.
    Chosen(Purpose, PathBuf),
    Quit,
}

/// What the user can do with counting lines.
#[derive(Debug, Clone, PartialEq)]
pub enum LineCmd {
    ToggleTool,
    Add {
        a: (f64, f64),
        b: (f64, f64),
    },
    Remove(usize),
    Clear,
    Load(PathBuf),
    LoadDialog,
    Save(PathBuf),
    SaveDialog,
    /// Write `lines.json` (counts and crossings over the whole analysed clip).
    Export(PathBuf),
    ExportDialog,
}

/// What the user can do with regions.
#[derive(Debug, Clone, PartialEq)]
pub enum RegionCmd {
    ToggleTool,
    /// New rectangles exclude (true) or include (false).
    SetExclude(bool),
    /// A rectangle from corner to corner, image pixels.
    Add {
        a: (f64, f64),
        b: (f64, f64),
    },
    Remove {
        exclude: bool,
        index: usize,
    },
    Clear,
    Load(PathBuf),
    LoadDialog,
    Save(PathBuf),
    SaveDialog,
}

/// What the user can do with a batch's review queue.
#[derive(Debug, Clone, PartialEq)]
pub enum QueueCmd {
    /// Read a batch's output folder and open its first clip (or the clip folder named).
    OpenBatch(PathBuf),
    OpenBatchDialog,
    /// The next (true) or previous clip (failed ones passed over when they are skipped).
    Step(bool),
    /// Open the clip at this position.
    Go(usize),
    SkipFailed(bool),
    TogglePanel,
    Close,
}

/// What the lanes panel asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum LaneCmd {
    Toggle,
    /// Select this object and show this 1-based frame.
    Pick {
        source: LaneSource,
        id: u32,
        frame: usize,
    },
    /// A labelling command from a lane's menu (the panel passes it on as `Command::Label`).
    Label(super::labels::LabelCmd),
}

/// What to jump to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IssueKind {
    FalsePositive,
    Miss,
    WrongClass,
    IdSwitch,
}

impl IssueKind {
    pub const ALL: [IssueKind; 4] = [
        IssueKind::FalsePositive,
        IssueKind::Miss,
        IssueKind::WrongClass,
        IssueKind::IdSwitch,
    ];

    pub fn name(self) -> &'static str {
        match self {
            IssueKind::FalsePositive => "false positive",
            IssueKind::Miss => "missed object",
            IssueKind::WrongClass => "wrong class",
            IssueKind::IdSwitch => "ID switch",
        }
    }

    pub fn count(self, i: &FrameIssues) -> usize {
        match self {
            IssueKind::FalsePositive => i.false_positives.len(),
            IssueKind::Miss => i.misses.len(),
            IssueKind::WrongClass => i.wrong_class.len(),
            IssueKind::IdSwitch => i.id_switches.len(),
        }
    }
}

/// What the plot shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Score {
    Counted,
    Mota,
    Idf1,
    Hota,
    LOverK,
}

impl Score {
    pub fn name(self) -> &'static str {
        match self {
            Score::Counted => "objects counted",
            Score::Mota => "MOTA",
            Score::Idf1 => "IDF1",
            Score::Hota => "HOTA",
            Score::LOverK => "L/K",
        }
    }

    pub fn of(self, r: &SweepRow) -> Option<f64> {
        match self {
            Score::Counted => Some(f64::from(r.total)),
            Score::Mota => r.mota,
            Score::Idf1 => r.idf1,
            Score::Hota => r.hota,
            Score::LOverK => r.l_over_k,
        }
    }
}

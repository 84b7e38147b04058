//! What the app remembers between runs (saved by eframe's persistence).

use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// How often eframe writes the settings (and the app autosaves labels and projects).
pub const AUTOSAVE_EVERY: std::time::Duration = std::time::Duration::from_secs(5);

/// Which overlays are drawn over the frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Overlays {
    pub mask: bool,
    pub mask_opacity: f32,
    pub boxes: bool,
    pub trajectories: bool,
    /// Frames of path drawn behind each object.
    pub trajectory_len: usize,
    pub predictions: bool,
    pub links: bool,
    pub ground_truth: bool,
    /// Brightness, contrast and gamma of the picture (the view only).
    pub picture: trafficscope::viewer::adjust::ViewAdjust,
}

impl Default for Overlays {
    fn default() -> Self {
        Self {
            mask: true,
            mask_opacity: 0.45,
            boxes: true,
            trajectories: true,
            trajectory_len: 50,
            predictions: false,
            links: true,
            ground_truth: true,
            picture: Default::default(),
        }
    }
}

/// One overlay, for commands and shortcuts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Overlay {
    Mask,
    Boxes,
    Trajectories,
    Predictions,
    Links,
    GroundTruth,
}

impl Overlays {
    pub fn toggle(&mut self, o: Overlay) {
        let flag = match o {
            Overlay::Mask => &mut self.mask,
            Overlay::Boxes => &mut self.boxes,
            Overlay::Trajectories => &mut self.trajectories,
            Overlay::Predictions => &mut self.predictions,
            Overlay::Links => &mut self.links,
            Overlay::GroundTruth => &mut self.ground_truth,
        };
        *flag = !*flag;
    }

    #[cfg(test)]
    pub fn get(&self, o: Overlay) -> bool {
        match o {
            Overlay::Mask => self.mask,
            Overlay::Boxes => self.boxes,
            Overlay::Trajectories => self.trajectories,
            Overlay::Predictions => self.predictions,
            Overlay::Links => self.links,
            Overlay::GroundTruth => self.ground_truth,
        }
    }
}

/// Everything persisted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    pub overlays: Overlays,
    pub last_clip: Option<PathBuf>,
    /// Most recent first.
    pub recent: Vec<PathBuf>,
    /// Folders files were last chosen in (the in-app chooser's shortcuts), most recent first.
    pub recent_dirs: Vec<PathBuf>,
    /// The folder of the last file (or the folder) chosen in a file dialog: where the next one
    /// starts.
    pub last_dir: Option<PathBuf>,
    pub show_side_panel: bool,
    pub show_params_panel: bool,
    pub show_plot: bool,
    /// Memory budget of the decoded-frame cache, MiB.
    pub frame_cache_mib: usize,
    /// What the app saved last to each label file (canonical path): a file that differs when it
    /// is opened again was changed elsewhere.
    pub label_stamps: std::collections::BTreeMap<String, trafficscope::ground_truth::store::Stamp>,
    /// The class chosen for the objects of ground-truth files that have none (canonical path →
    /// class name).
    pub gt_classes: std::collections::BTreeMap<String, String>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            overlays: Overlays::default(),
            last_clip: None,
            recent: Vec::new(),
            recent_dirs: Vec::new(),
            last_dir: None,
            show_side_panel: true,
            show_params_panel: false,
            show_plot: true,
            frame_cache_mib: 512,
            label_stamps: Default::default(),
            gt_classes: Default::default(),
        }
    }
}

/// Most recent files kept.
pub const MAX_RECENT: usize = 10;

impl Settings {
    /// Puts `path` first in the recent list (absolute: the list does not depend on the folder
    /// the app was started from; the same file by another path is one entry).
    pub fn remember(&mut self, path: &std::path::Path) {
        use trafficscope::labelling::project::{absolute, clip_key};
        let p = absolute(path);
        let key = clip_key(&p);
        self.recent.retain(|r| clip_key(r) != key);
        self.recent.insert(0, p.clone());
        self.recent.truncate(MAX_RECENT);
        if let Some(d) = path.parent() {
            remember_dir(&mut self.recent_dirs, d.to_path_buf());
        }
        self.last_clip = Some(p);
    }

    /// A file (or a folder) chosen in a file dialog: its folder is where the next dialog starts,
    /// and first among the recent folders.
    pub fn remember_chosen(&mut self, chosen: &std::path::Path) {
        let dir = if chosen.is_dir() {
            Some(chosen)
        } else {
            chosen.parent()
        };
        let Some(dir) = dir.filter(|d| !d.as_os_str().is_empty()) else {
            return;
        };
        let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
        self.last_dir = Some(dir.clone());
        remember_dir(&mut self.recent_dirs, dir);
    }
}

/// Recent folders kept.
pub const MAX_RECENT_DIRS: usize = 8;

/// Puts `dir` first among the recent folders (the in-app chooser's shortcuts), canonical: the
/// same folder reached by another path is the same entry.
pub fn remember_dir(recent: &mut Vec<PathBuf>, dir: PathBuf) {
    if dir.as_os_str().is_empty() {
        return;
    }
    let canonical = |d: &PathBuf| std::fs::canonicalize(d).unwrap_or_else(|_| d.clone());
    let dir = canonical(&dir);
    recent.retain(|d| canonical(d) != dir);
    recent.insert(0, dir);
    recent.truncate(MAX_RECENT_DIRS);
}

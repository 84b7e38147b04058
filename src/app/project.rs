//! A clip is a project: its label file, ground truth, counting lines, regions and parameters
//! kept in the app's data folder ([`trafficscope::labelling::project`]) whenever they change,
//! and restored when the clip is opened again by any route (command line, Recent, File → Open,
//! drag and drop): nothing set up on a clip is lost at Quit or when another clip is opened.

use super::TrafficscopeApp;
use std::path::{Path, PathBuf};
use trafficscope::labelling::project::{self, ClipProject};

/// Where projects are kept, and the last state written.
#[derive(Default)]
pub struct ProjectState {
    /// `None`: projects are not kept (tests that do not ask for it).
    pub dir: Option<PathBuf>,
    pub(crate) last: Option<ClipProject>,
    /// Where the last project was written or what went wrong.
    pub message: Option<String>,
}

/// The default folder: `projects/` in the app's data folder.
pub fn default_dir() -> Option<PathBuf> {
    eframe::storage_dir("trafficscope").map(|d| d.join("projects"))
}

/// What is set up on the open clip now.
pub fn snapshot(app: &TrafficscopeApp) -> Option<ClipProject> {
    let clip = app.clip.as_ref()?;
    let label_file = clip.labels.as_ref().map(|l| l.file.path().to_path_buf());
    let ground_truth = clip
        .ground_truth_path
        .clone()
        .filter(|g| Some(g) != label_file.as_ref());
    let params = (clip.params != trafficscope::Params::recommended())
        .then(|| serde_json::from_str(&clip.params.to_json_pretty()).ok())
        .flatten();
    Some(ClipProject {
        clip: project::clip_key(&clip.path),
        label_file,
        ground_truth,
        lines: app.lines.lines.clone(),
        regions: app.regions.file.clone(),
        params,
    })
}

/// Writes the open clip's project when it changed since it was last written or read.
pub fn autosave(app: &mut TrafficscopeApp) {
    let Some(dir) = app.project.dir.clone() else {
        return;
    };
    let Some(now) = snapshot(app) else { return };
    if app.project.last.as_ref() == Some(&now) {
        return;
    }
    let exists = project::project_path(&dir, &now.clip).exists();
    if now.is_empty() && !exists {
        app.project.last = Some(now);
        return;
    }
    app.project.message = Some(match project::save(&dir, &now) {
        Ok(p) => format!("project saved to {}", p.display()),
        Err(e) => format!("the clip's project could not be saved: {e}"),
    });
    app.project.last = Some(now);
}

/// The project kept for `clip`, if any (a damaged one is reported and ignored).
pub fn load(app: &mut TrafficscopeApp, clip: &Path) -> Option<ClipProject> {
    let dir = app.project.dir.clone()?;
    match project::load(&dir, clip) {
        Ok(p) => p,
        Err(e) => {
            app.error = Some(format!(
                "The clip's project is damaged and was not restored: {e}"
            ));
            None
        }
    }
}

/// Restores what [`load`] found, once the clip is open: the ground truth and the label file
/// (the lines, regions and parameters were taken when the clip was opened).
pub fn restore_files(app: &mut TrafficscopeApp, p: &ClipProject) {
    if let Some(g) = p.ground_truth.as_ref().filter(|g| g.exists()) {
        app.load_ground_truth(g);
    }
    if let Some(l) = &p.label_file {
        app.use_label_file(l);
    }
    app.project.last = snapshot(app);
}

/// The state now counts as written (a clip just opened with no project).
pub fn mark_saved(app: &mut TrafficscopeApp) {
    app.project.last = snapshot(app);
}

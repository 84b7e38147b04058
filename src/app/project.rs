//! A clip is a project: its label file, ground truth, counting lines, regions and parameters
//! kept in the app's data folder ([`trafficscope::labelling::project`]) whenever they change,
//! and restored when the clip is opened again by any route (command line, Recent, File → Open,
//! drag and drop): nothing set up on a clip is lost at Quit or when another clip is opened.

use super::clip::Clip;
use super::lines::LinesState;
use super::regions::RegionsState;
use std::path::{Path, PathBuf};
use trafficscope::labelling::project::{self, ClipProject};

/// Where projects are kept, and the last state written.
#[derive(Default)]
pub struct ProjectState {
    /// `None`: projects are not kept (tests that do not ask for it).
    pub dir: Option<PathBuf>,
    pub(crate) last: Option<ClipProject>,
    /// Where the last project was written (what went wrong is an error in the notice queue).
    pub message: Option<String>,
    /// The label file the open clip's project brought back, if any (see
    /// `TrafficscopeApp::forget_projects_labels`).
    pub(crate) restored_labels: Option<PathBuf>,
}

/// The default folder: `projects/` in the app's data folder.
pub fn default_dir() -> Option<PathBuf> {
    eframe::storage_dir("trafficscope").map(|d| d.join("projects"))
}

/// What is set up on the open clip now.
pub fn snapshot(
    clip: Option<&Clip>,
    lines: &LinesState,
    regions: &RegionsState,
) -> Option<ClipProject> {
    let clip = clip?;
    // Absolute paths: the project must not depend on the folder the app was started from.
    let label_file = clip
        .labels
        .as_ref()
        .map(|l| project::absolute(l.file.path()));
    let ground_truth = clip
        .ground_truth_path
        .as_deref()
        .map(project::absolute)
        .filter(|g| Some(g) != label_file.as_ref());
    let params = (clip.params != trafficscope::Params::recommended())
        .then(|| serde_json::from_str(&clip.params.to_json_pretty()).ok())
        .flatten();
    Some(ClipProject {
        clip: project::clip_key(&clip.path),
        label_file,
        ground_truth,
        lines: lines.lines.clone(),
        regions: regions.file.clone(),
        params,
    })
}

/// Writes the open clip's project when it changed since it was last written or read; returns
/// whether it was written (`None`: nothing to write) or what went wrong.
pub fn autosave(
    st: &mut ProjectState,
    clip: Option<&Clip>,
    lines: &LinesState,
    regions: &RegionsState,
) -> Option<Result<(), String>> {
    let dir = st.dir.clone()?;
    let now = snapshot(clip, lines, regions)?;
    if st.last.as_ref() == Some(&now) {
        return None;
    }
    let exists = project::project_path(&dir, &now.clip).exists();
    if now.is_empty() && !exists {
        st.last = Some(now);
        return None;
    }
    let saved = project::save(&dir, &now);
    st.last = Some(now);
    Some(match saved {
        Ok(p) => {
            st.message = Some(format!("project saved to {}", p.display()));
            Ok(())
        }
        Err(e) => {
            st.message = None;
            Err(format!("The clip's project could not be saved: {e}"))
        }
    })
}

/// The project kept for `clip`, if any (a damaged one is reported and ignored).
pub fn load(st: &ProjectState, error: &mut Option<String>, clip: &Path) -> Option<ClipProject> {
    let dir = st.dir.clone()?;
    match project::load(&dir, clip) {
        Ok(p) => p,
        Err(e) => {
            *error = Some(format!(
                "The clip's project is damaged and was not restored: {e}"
            ));
            None
        }
    }
}

/// What the parameters of a clip with none of its own are: those given at the start (`start`),
/// else the default preset (named as the panel's preset menu names it).
pub fn default_origin(start: Option<&trafficscope::Params>) -> String {
    use trafficscope::params::{presets::find, DEFAULT_PRESET, PRESETS};
    match start {
        None => {
            let name = find(DEFAULT_PRESET).map_or(DEFAULT_PRESET, |p| p.label);
            format!("the default preset, {name} (the clip has none of its own)")
        }
        Some(p) => match PRESETS.iter().find(|k| k.params() == *p) {
            Some(k) => format!(
                "the preset given at the start, {} (the clip has none of its own)",
                k.label
            ),
            None => "the parameters given at the start (the clip has none of its own)".into(),
        },
    }
}

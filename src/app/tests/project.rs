//! A clip is a project: counting lines, regions, parameters and the label file set up on a clip
//! come back after a restart, whichever way the clip is opened again (command line, Recent /
//! File → Open, drag and drop).

use super::support::{analysed, app_harness, bundled, clip, step_until};
use crate::app::labels::LabelCmd;
use crate::app::lines::LineCmd;
use crate::app::regions::RegionCmd;
use crate::app::*;
use trafficscope::geometry::BBox;

#[test]
fn lines_regions_parameters_and_labels_come_back_by_every_route() {
    let dir = tempfile::tempdir().unwrap();
    let projects = dir.path().join("projects");
    let labels = dir.path().join("labels.json");
    let start = || StartOptions {
        source: Some(bundled()),
        project_dir: Some(projects.clone()),
        ..Default::default()
    };
    let mut h = app_harness(
        (1100.0, 720.0),
        StartOptions {
            label_file: Some(labels.clone()),
            ..start()
        },
    );
    analysed(&mut h);
    h.state_mut().command(Command::Lines(LineCmd::Add {
        a: (0.0, 120.0),
        b: (320.0, 120.0),
    }));
    h.state_mut().command(Command::Regions(RegionCmd::Add {
        a: (0.0, 0.0),
        b: (320.0, 30.0),
    }));
    let mut p = clip(&h).params.clone();
    p.set("c", 3.0).unwrap();
    h.state_mut().command(Command::SetParams(p.clone()));
    h.state_mut().command(Command::Label(LabelCmd::Draw {
        frame: 5,
        bbox: BBox::new(10.0, 10.0, 20.0, 20.0),
    }));
    step_until(&mut h, "the project written", |a| {
        a.project
            .dir
            .as_ref()
            .and_then(|d| {
                trafficscope::labelling::project::load(d, &bundled())
                    .ok()
                    .flatten()
            })
            .is_some_and(|k| !k.lines.is_empty() && k.params.is_some() && k.label_file.is_some())
    });
    step_until(&mut h, "the labels saved", |a| {
        a.clip
            .as_ref()
            .and_then(|c| c.labels.as_ref())
            .is_some_and(|l| l.is_saved())
    });
    analysed(&mut h);
    let lines = h.state().lines.lines.clone();
    let regions = h.state().regions.file.clone();
    drop(h);

    // A restart on the same clip (the command line): lines, regions and labels are back; the
    // parameters given at the start win over the project's.
    let mut h = app_harness((1100.0, 720.0), start());
    h.run_steps(2);
    assert_eq!(h.state().lines.lines, lines);
    assert_eq!(h.state().regions.file, regions);
    let file = clip(&h)
        .labels
        .as_ref()
        .map(|l| l.file.path().to_path_buf());
    assert_eq!(file.as_deref(), Some(labels.as_path()));
    assert_eq!(
        clip(&h).labels.as_ref().unwrap().editor.boxes_at(5).len(),
        1
    );
    assert_eq!(
        clip(&h).params.get("c"),
        Some(trafficscope::Params::paper().c)
    );
    // Opened again as from Recent (or File → Open): the parameters too.
    h.state_mut().command(Command::Open(bundled()));
    h.run_steps(2);
    assert_eq!(clip(&h).params.get("c"), Some(3.0));
    assert_eq!(h.state().lines.lines, lines);
    // A notice says so (the counts differ from the preset's), and in what.
    let said = super::support::notice_texts(&h);
    assert!(
        said.iter().any(|t| t.contains("the clip's own, kept in its project") && t.contains("c: 2.1 -> 3")),
        "{said:?}"
    );
    // Dropped on the window: the same.
    h.input_mut()
        .dropped_files
        .push(std::sync::Arc::new(Dropped(bundled())));
    h.run_steps(3);
    assert_eq!(
        h.state().lines.lines,
        lines,
        "the project was written without the line? no: restored"
    );
    assert_eq!(h.state().regions.file, regions);
    assert_eq!(clip(&h).params.get("c"), Some(3.0));
    analysed(&mut h);
}

/// A file dropped on the window.
#[derive(Debug)]
struct Dropped(std::path::PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &std::path::Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

/// A restart with `--labels NEW.json` (a file not there yet, no `--gt`) on a clip whose project
/// has labels in another file: the new file starts empty, and the project's file is untouched
/// (the real window copied the project's labels into the new file on the first edit). The
/// first start, with no project, still imports the ground truth found beside the clip.
#[test]
fn a_new_label_file_on_the_command_line_starts_empty() {
    let dir = tempfile::tempdir().unwrap();
    let projects = dir.path().join("projects");
    let first = dir.path().join("first.json");
    let start = |labels: &std::path::Path| StartOptions {
        source: Some(bundled()),
        project_dir: Some(projects.clone()),
        label_file: Some(labels.to_path_buf()),
        label_mode: true,
        ..Default::default()
    };
    let mut h = app_harness((1100.0, 720.0), start(&first));
    analysed(&mut h);
    h.state_mut().command(Command::Label(LabelCmd::Draw {
        frame: 5,
        bbox: BBox::new(10.0, 10.0, 20.0, 20.0),
    }));
    step_until(&mut h, "the labels saved and the project written", |a| {
        let saved = a
            .clip
            .as_ref()
            .and_then(|c| c.labels.as_ref())
            .is_some_and(|l| l.is_saved() && l.file.path().exists());
        let project = a.project.dir.as_ref().and_then(|d| {
            trafficscope::labelling::project::load(d, &bundled())
                .ok()
                .flatten()
        });
        saved && project.is_some_and(|k| k.label_file.is_some())
    });
    drop(h);
    let before = std::fs::read(&first).unwrap();

    let second = dir.path().join("second.json");
    let mut h = app_harness((1100.0, 720.0), start(&second));
    h.run_steps(2);
    let l = clip(&h).labels.as_ref().expect("label mode has labels");
    assert_eq!(l.file.path(), second.as_path());
    assert_eq!(l.editor.objects().count(), 0, "the new file starts empty");
    h.state_mut().command(Command::Label(LabelCmd::Draw {
        frame: 7,
        bbox: BBox::new(30.0, 30.0, 20.0, 20.0),
    }));
    step_until(&mut h, "the new labels saved", |a| {
        a.clip
            .as_ref()
            .and_then(|c| c.labels.as_ref())
            .is_some_and(|l| l.is_saved() && l.editor.objects().count() > 0)
    });
    let saved = trafficscope::ground_truth::store::load(&second)
        .unwrap()
        .ground_truth;
    assert_eq!(saved.objects.len(), 1, "only the box drawn in this session");
    let firsts = trafficscope::ground_truth::store::load(&first).unwrap();
    assert!(
        firsts.ground_truth.objects.len() > 1,
        "the first file has the ground truth found beside the clip (imported) and the box"
    );
    assert_eq!(
        std::fs::read(&first).unwrap(),
        before,
        "the project's file is untouched"
    );
}

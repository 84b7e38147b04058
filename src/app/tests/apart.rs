//! Clips keep to themselves: two clips of one name never share a label file, each open uses
//! that clip's own parameters or the default ones (and says which), and what is stored about a
//! clip (its project, Recent) does not depend on the folder the app was started from.

use super::support::{app_harness, bundled, clip, step_until};
use crate::app::labels::{LabelCmd, Question};
use crate::app::*;
use egui_kittest::Harness;
use std::path::{Path, PathBuf};
use trafficscope::geometry::BBox;
use trafficscope::ground_truth::store;

/// The bundled clip copied into `dir` (made), which is then made read-only.
fn clip_in_readonly(dir: &Path) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    std::fs::create_dir_all(dir).unwrap();
    let clip = dir.join("highway.mp4");
    std::fs::copy(bundled(), &clip).unwrap();
    std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o555)).unwrap();
    clip
}

fn opened(h: &mut Harness<'static, TrafficscopeApp>, path: &Path) {
    let p = path.to_path_buf();
    step_until(h, "the clip open", move |a| {
        a.clip
            .as_ref()
            .is_some_and(|c| c.path == p && c.is_current_shown())
    });
}

fn saved_to(h: &mut Harness<'static, TrafficscopeApp>) -> PathBuf {
    step_until(h, "the labels saved", |a| {
        a.labelling.question.is_some()
            || a.clip
                .as_ref()
                .and_then(|c| c.labels.as_ref())
                .is_some_and(|l| l.is_saved())
    });
    assert_eq!(h.state().labelling.question, None, "no question asked");
    clip(h).labels.as_ref().unwrap().file.path().to_path_buf()
}

fn draw(h: &mut Harness<'static, TrafficscopeApp>, frame: usize) {
    h.state_mut().command(Command::Label(LabelCmd::Draw {
        frame,
        bbox: BBox::new(10.0, 10.0, 20.0, 20.0),
    }));
    h.run_steps(2);
}

fn frames_labelled(file: &Path) -> Vec<usize> {
    let gt = store::load(file).unwrap().ground_truth;
    let mut f: Vec<usize> = gt
        .objects
        .iter()
        .flat_map(|o| o.boxes.iter().map(|b| b.frame))
        .collect();
    f.sort();
    f
}

#[test]
fn two_clips_of_one_name_in_folders_the_app_cannot_write_keep_their_own_labels() {
    let root = tempfile::tempdir().unwrap();
    let data = root.path().join("data");
    let a = clip_in_readonly(&root.path().join("a"));
    let b = clip_in_readonly(&root.path().join("b"));
    let mut h = app_harness(
        (1100.0, 720.0),
        StartOptions {
            source: Some(a.clone()),
            project_dir: Some(data.join("projects")),
            ..Default::default()
        },
    );
    opened(&mut h, &a);
    draw(&mut h, 5);
    let file_a = saved_to(&mut h);
    assert!(
        file_a.starts_with(data.join("labels")),
        "{}",
        file_a.display()
    );

    // The other clip of the same name: none of the first one's labels, and its own file.
    h.state_mut().command(Command::Open(b.clone()));
    opened(&mut h, &b);
    h.run_steps(2);
    let boxes = |h: &Harness<'static, TrafficscopeApp>| {
        clip(h).ground_truth.as_ref().map_or(0, |g| {
            g.objects.iter().map(|o| o.boxes.len()).sum::<usize>()
        })
    };
    assert_eq!(boxes(&h), 0, "the first clip's labels are not shown");
    draw(&mut h, 7);
    let file_b = saved_to(&mut h);
    assert_ne!(file_a, file_b, "two clips, two label files");
    assert!(file_b.starts_with(data.join("labels")));
    assert_eq!(frames_labelled(&file_a), vec![5]);
    assert_eq!(frames_labelled(&file_b), vec![7]);

    // Back to the first: its own labels only.
    h.state_mut().command(Command::Open(a.clone()));
    opened(&mut h, &a);
    h.run_steps(2);
    let l = clip(&h).labels.as_ref().expect("the first clip's labels");
    assert_eq!(l.file.path(), file_a);
    assert_eq!(boxes(&h), 1);
}

#[test]
fn a_label_file_saved_by_the_app_in_another_window_is_not_blamed_on_another_program() {
    use egui_kittest::kittest::Queryable;
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("labels.json");
    let start = || StartOptions {
        source: Some(bundled()),
        label_file: Some(file.clone()),
        ..Default::default()
    };
    let mut one = app_harness((1100.0, 720.0), start());
    draw(&mut one, 5);
    saved_to(&mut one);
    // A second window on the same clip and label file; the first saves again after it loaded.
    let mut two = app_harness((1100.0, 720.0), start());
    two.run_steps(2);
    draw(&mut one, 6);
    saved_to(&mut one);
    // (what the app saved is remembered in the settings both windows share)
    two.state_mut().settings.label_stamps = one.state().settings.label_stamps.clone();
    draw(&mut two, 9);
    step_until(&mut two, "the question", |a| a.labelling.question.is_some());
    assert!(matches!(
        two.state().labelling.question,
        Some(Question::ChangedWhileOpen { by_app: true, .. })
    ));
    two.run_steps(2);
    two.get_by_label_contains("saved by Trafficscope itself");
    assert!(two.query_by_label_contains("another program").is_none());
}

#[test]
fn every_clip_opens_with_its_own_parameters_or_the_default_ones_and_says_which() {
    let root = tempfile::tempdir().unwrap();
    let projects = root.path().join("projects");
    let copy = |name: &str| {
        let p = root.path().join(name).join("highway.mp4");
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::copy(bundled(), &p).unwrap();
        p
    };
    let (a, b) = (copy("a"), copy("b"));
    // As a user starts it: no parameters given.
    let mut h = Harness::builder()
        .with_size(egui::Vec2::new(1100.0, 720.0))
        .build_eframe({
            let (a, projects) = (a.clone(), projects.clone());
            move |cc| {
                TrafficscopeApp::new(
                    cc,
                    StartOptions {
                        source: Some(a),
                        fresh_settings: true,
                        builtin_file_dialog: true,
                        project_dir: Some(projects),
                        show_params_panel: true,
                        ..Default::default()
                    },
                )
            }
        });
    opened(&mut h, &a);
    let default = trafficscope::Params::recommended();
    assert_eq!(clip(&h).params, default);
    assert!(clip(&h).params_origin.contains("default preset"));
    let mut tuned = default.clone();
    tuned.set("min_area", 500.0).unwrap();
    h.state_mut().command(Command::SetParams(tuned.clone()));
    h.run_steps(3);
    assert_eq!(clip(&h).params, tuned);

    // A clip with no parameters of its own: the default preset, not the last clip's, and the
    // window says so.
    h.state_mut().command(Command::Open(b.clone()));
    opened(&mut h, &b);
    assert_eq!(
        clip(&h).params,
        default,
        "the last clip's parameters carried over"
    );
    assert!(clip(&h).params_origin.contains("default preset"));
    let notice = h.state().notice_text().unwrap_or_default();
    assert!(notice.contains("default preset"), "{notice}");
    h.run_steps(2);
    {
        use egui_kittest::kittest::Queryable;
        h.get_by_label_contains("In use: the default preset");
    }

    // The first clip again: its own parameters, from its project.
    h.state_mut().command(Command::Open(a.clone()));
    opened(&mut h, &a);
    assert_eq!(clip(&h).params, tuned);
    assert!(clip(&h).params_origin.contains("the clip's own"));
}

/// `path` relative to the working folder (`../../tmp/…`).
fn relative_to_cwd(path: &Path) -> PathBuf {
    let cwd = std::env::current_dir().unwrap();
    let ups = cwd.components().count() - 1;
    let mut rel = PathBuf::new();
    for _ in 0..ups {
        rel.push("..");
    }
    rel.join(path.strip_prefix("/").unwrap())
}

#[test]
fn projects_and_recent_keep_absolute_paths_and_recent_has_no_duplicates() {
    let root = tempfile::tempdir().unwrap();
    let projects = root.path().join("projects");
    let clip_abs = root.path().join("highway.mp4");
    std::fs::copy(bundled(), &clip_abs).unwrap();
    let gt = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json");
    std::fs::copy(&gt, root.path().join("truth.json")).unwrap();
    let labels_abs = root.path().join("mine.json");
    // Everything given relative to the folder the app was started from.
    let (clip_rel, gt_rel, labels_rel) = (
        relative_to_cwd(&clip_abs),
        relative_to_cwd(&root.path().join("truth.json")),
        relative_to_cwd(&labels_abs),
    );
    let mut h = app_harness(
        (1100.0, 720.0),
        StartOptions {
            source: Some(clip_rel.clone()),
            ground_truth: Some(gt_rel),
            label_file: Some(labels_rel),
            project_dir: Some(projects.clone()),
            ..Default::default()
        },
    );
    opened(&mut h, &clip_abs);
    draw(&mut h, 5);
    saved_to(&mut h);
    h.state_mut()
        .command(Command::Lines(crate::app::lines::LineCmd::Add {
            a: (0.0, 120.0),
            b: (320.0, 120.0),
        }));
    h.run_steps(3);
    let kept = trafficscope::labelling::project::load(&projects, &clip_abs)
        .unwrap()
        .expect("the project written");
    assert!(kept.clip.is_absolute(), "{}", kept.clip.display());
    assert_eq!(kept.label_file.as_deref(), Some(labels_abs.as_path()));
    // The same clip opened by its absolute path: one entry in Recent, absolute.
    h.state_mut().command(Command::Open(clip_abs.clone()));
    opened(&mut h, &clip_abs);
    let recent = h.state().settings.recent.clone();
    assert_eq!(recent, vec![clip_abs.clone()], "{recent:?}");
    assert_eq!(
        clip(&h)
            .labels
            .as_ref()
            .map(|l| l.file.path().to_path_buf()),
        Some(labels_abs)
    );
}
